"""toolcog: first-time tool use for robots."""

__version__ = "0.1.0"
