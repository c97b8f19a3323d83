"""toolcog.tooluse: the Sec. 4.6 task on the full robot, where perception and motion meet."""
