"""toolcog.perception."""
