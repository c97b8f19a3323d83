"""toolcog.planar."""
