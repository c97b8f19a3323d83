"""toolcog.motion."""
