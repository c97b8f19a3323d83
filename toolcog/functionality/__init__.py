"""toolcog.functionality."""
