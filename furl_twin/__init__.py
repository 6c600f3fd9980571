"""furl_twin: a digital twin of a small wind turbine's furling system (Audierne et al. 2010)."""

__version__ = "0.1.0"
