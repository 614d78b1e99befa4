"""prtv-bench: batch benchmarking of PRT / PRT-V path planning for the Variable Topology Truss."""

import os

#: the version, written here only (pyproject.toml reads it; no importlib.metadata lookup at
#: start-up, which cost ~40 ms of every command)
__version__ = "0.1.0"

# One BLAS/OpenMP thread unless the user says otherwise, set before numpy loads OpenBLAS.
# OpenBLAS started with one thread and with two rounds some small LAPACK calls inside
# SLSQP differently in the last bit, and the keyframe solves of the gait can turn that into
# a different pose: the same plan rolled in `prtv-bench simulate` and in a batch worker
# (whose thread count used to depend on --jobs) could then differ. Every array here is a
# few dozen numbers, so more threads never made anything faster.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

__all__ = ["__version__"]
