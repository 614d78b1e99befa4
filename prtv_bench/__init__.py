"""prtv-bench: batch benchmarking of PRT / PRT-V path planning for the Variable Topology Truss."""

import os
from importlib.metadata import PackageNotFoundError, version

# One BLAS/OpenMP thread unless the user says otherwise, set before numpy loads OpenBLAS.
# OpenBLAS started with one thread and with two rounds some small LAPACK calls inside
# SLSQP differently in the last bit, and the keyframe solves of the gait can turn that into
# a different pose: the same plan rolled in `prtv-bench simulate` and in a batch worker
# (whose thread count used to depend on --jobs) could then differ. Every array here is a
# few dozen numbers, so more threads never made anything faster.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

try:
    __version__ = version("prtv-bench")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
