"""Studies built on the simulator: ``compare`` (presets on the same initial conditions) and
``montecarlo`` (randomised robustness campaigns)."""
