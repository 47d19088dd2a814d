"""The budgets every run is held to, shared by the case files (checked before a run) and the
runner (checked while it runs); see docs/limits.md."""

MAX_EVALUATIONS = 5_000_000
"""Right-hand-side evaluations one case may take before the runner gives up on it."""
MAX_STEPS = MAX_EVALUATIONS // 6
"""Steps one case may take (six evaluations a step of the Dormand-Prince pair)."""
MAX_WALL_TIME_S = 300.0
"""Default wall-clock limit of one case (a case's ``simulation.max_wall_time_s``)."""
