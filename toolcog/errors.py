"""Exceptions for errors a user can fix (a bad file, a bad value).

The CLI prints these as one line and exits 2; anything else is a bug and keeps its traceback.
"""


class ToolcogError(Exception):
    """Base class of every user-facing error in toolcog."""


class ConfigError(ToolcogError):
    """A configuration or input file is malformed; the message names the file and field."""


class GeometryError(ToolcogError):
    """Input geometry is impossible (self-intersecting polygon, object inside an obstacle, NaN)."""
