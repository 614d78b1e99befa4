"""Which OMPL planners are peers, and whether the optional ``ompl`` bindings are there.

Pure Python: nothing here imports the bindings except :func:`import_ompl`, which
:func:`~prtv_bench.peers.ompl.solve.plan_ompl` calls when a peer plans. A missing ``ompl``
package is a :class:`~prtv_bench.errors.ConfigError` with the install hint
(:data:`INSTALL_HINT`).
"""

from __future__ import annotations

import importlib.util
from dataclasses import dataclass

from prtv_bench.errors import ConfigError

INSTALL_HINT = "pip install 'prtv-bench[ompl]'"


@dataclass(frozen=True)
class OmplPlannerInfo:
    """One OMPL planner offered as a peer.

    ``python_motions``: the planner (and OMPL's PathSimplifier) only ever calls
    ``checkMotion(s1, s2)``, the one overload the bindings let Python override, so the
    clearance field's motion validator may replace OMPL's discrete one (one Python call
    per motion). The KPIECE family also calls ``checkMotion(s1, s2, lastValid)``, which a
    Python validator cannot answer; they keep OMPL's discrete validator (one Python call
    per state). tests/peers/test_ompl_field.py checks that the paths are the same.
    """

    name: str
    ompl_class: str
    reproducible: bool
    has_range: bool
    description: str
    python_motions: bool = False


OMPL_PLANNERS: dict[str, OmplPlannerInfo] = {
    info.name: info for info in (
        OmplPlannerInfo("ompl-rrtconnect", "RRTConnect", True, True,
                        "OMPL RRT-Connect (bidirectional RRT)", True),
        OmplPlannerInfo("ompl-rrt", "RRT", True, True, "OMPL RRT", True),
        OmplPlannerInfo("ompl-prm", "PRM", False, False,
                        "OMPL PRM (multi-query roadmap; roadmap grown in a second thread)",
                        True),
        OmplPlannerInfo("ompl-kpiece1", "KPIECE1", True, True,
                        "OMPL KPIECE1 (projection-grid exploration)"),
        OmplPlannerInfo("ompl-bkpiece1", "BKPIECE1", True, True,
                        "OMPL bidirectional KPIECE1"),
        OmplPlannerInfo("ompl-lbkpiece1", "LBKPIECE1", True, True,
                        "OMPL lazy bidirectional KPIECE1"),
        OmplPlannerInfo("ompl-fmt", "FMT", True, False,
                        "OMPL FMT* (batch of 1000 samples; stops at its first solution)", True),
    )
}


def ompl_available() -> bool:
    """True when the ``ompl`` package can be imported (without importing it)."""
    try:
        return importlib.util.find_spec("ompl") is not None
    except (ImportError, ValueError):  # pragma: no cover - broken installs
        return False


def ompl_version() -> str | None:
    try:
        from importlib.metadata import PackageNotFoundError, version
        return version("ompl")
    except PackageNotFoundError:
        return None


def import_ompl():
    """The bindings' ``(base, geometric, util)`` modules; ConfigError with the install hint
    when they cannot be imported."""
    try:
        from ompl import base as ob
        from ompl import geometric as og
        from ompl import util as ou
    except ImportError as err:
        raise ConfigError(f"the OMPL peers need the optional 'ompl' package ({err}); install "
                          f"it with: {INSTALL_HINT}", field="planner") from None
    return ob, og, ou


def ompl_planner_info(name: str) -> OmplPlannerInfo:
    """The peer called ``name``; :class:`ConfigError` for an unknown ``ompl-*`` name."""
    try:
        return OMPL_PLANNERS[name]
    except KeyError:
        raise ConfigError(f"unknown OMPL planner {name!r} (known: {', '.join(OMPL_PLANNERS)})",
                          field="planner") from None
