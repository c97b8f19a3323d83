"""The sim service: the SAPIEN world of a tool-use scene (``python -m toolcog_services.sim``)."""
