"""The flight targets (docs/flight-targets.md): the host side that builds the controller
with cmake/toolchains/, runs the processor-in-the-loop programs under qemu, counts their
instructions and bounds their stack. Used by tests/test_targets.py and `python -m bench
targets`."""
