"""The task coordinator: the Sec. 4.6 sequence run through the stack's services only."""
