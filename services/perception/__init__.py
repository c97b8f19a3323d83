"""The perception service: camera frames in, the table and the rack as seen out
(``python -m toolcog_services.perception``)."""
