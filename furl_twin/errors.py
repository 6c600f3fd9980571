"""One root exception for every error a user can cause; the CLI turns it into one line and exit code 2."""


class FurlTwinError(Exception):
    """Root of all furl_twin errors caused by bad input (config, wind, bag, parameter, argument)."""


class ConfigError(FurlTwinError, ValueError):
    """A configuration value is missing, unknown, of the wrong type, non-finite or out of range."""


class WindError(FurlTwinError, ValueError):
    """A wind spec or wind log cannot be used."""


class BagError(FurlTwinError):
    """A bag cannot be read or written, or lacks a needed topic."""


class ParameterError(ConfigError):
    """A live parameter change was refused."""


class ModelError(FurlTwinError):
    """The model cannot be built or stepped with these inputs (e.g. a broken geometry)."""


class OutputError(FurlTwinError):
    """An output cannot be written: a full or read-only disk, a file-size limit, no permission."""
