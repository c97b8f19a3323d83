"""Zenoh processes around the toolcog library."""
