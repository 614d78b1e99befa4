"""prtv-bench: batch benchmarking of PRT / PRT-V path planning for the Variable Topology Truss."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("prtv-bench")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
