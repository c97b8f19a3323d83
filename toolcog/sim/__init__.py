"""toolcog.sim."""
