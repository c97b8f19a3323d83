"""The executor service: the task's actions planned, timed and checked, run by the sim's
robot over the bus (:mod:`toolcog_services.executor.service`)."""
