"""Studies built on the simulator: ``compare`` (presets on the same initial conditions),
``montecarlo`` (randomised robustness campaigns) and ``adaptive`` (the adaptive option on
plants off in J and C)."""
