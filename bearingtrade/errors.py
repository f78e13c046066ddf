"""The project's error types. The CLI turns each into a short message and exit code 2."""


class BearingtradeError(Exception):
    """Bad input: a config, data file, plug-in or option the user can fix (exit code 2)."""


class ConfigError(BearingtradeError):
    """A joint TOML file is unreadable, malformed, or physically impossible."""


class DataError(BearingtradeError):
    """A measurement CSV is unreadable or malformed."""


class PluginError(BearingtradeError):
    """A user effect file or declaration is broken, or an effect returned bad values."""


class FitError(BearingtradeError):
    """A fit cannot determine what was asked of it."""
