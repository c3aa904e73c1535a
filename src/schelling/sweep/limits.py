"""The limits of a sweep file, in a module of their own so that the command line can state
them without loading the sweep machinery (numpy, the task registry)."""

#: Cap on the number of points whose parameters are checked one by one before a run.
MAX_CHECKED_POINTS = 200_000
#: Most values one range of a grid axis may expand to.
MAX_AXIS_VALUES = 1_000_000
#: A sweep of more tasks than this runs only when confirmed (``--yes``, ``run(yes=True)``).
MAX_TASKS = 100_000
