"""Stated limits on sizes and numbers, shared by the schemas and the command options."""

#: largest number of steps a run may have
MAX_STEPS = 10_000_000
#: smallest base step, s
MIN_STEP = 1e-6
#: largest time (stop time, delays, windows, starts, budgets), s
MAX_TIME = 1e7
#: largest magnitude of any other number in a scenario or campaign (values, gains, masses)
MAX_VALUE = 1e12
#: make-formation: most followers, and most links of any topology
MAX_FOLLOWERS = 1000
MAX_LINKS = 20_000
