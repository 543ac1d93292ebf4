"""CasADi definition of the tsr_rt error model and its export to plain C.

Run ``python -m codegen [OUTDIR]`` to regenerate ``cpp/generated``.
"""
