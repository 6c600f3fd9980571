"""Rotor near-wake models at the vane."""
