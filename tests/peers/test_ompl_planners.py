"""The OMPL peers with OMPL: they plan, fill the result fields, respect the time limit, and a
seeded run is reproducible in a reused process and in a fresh one."""

from __future__ import annotations

import json
import os
import pickle
import subprocess
import sys
import textwrap

import numpy as np
import pytest

if os.environ.get("PRTV_BENCH_REQUIRE_OMPL") == "1":  # CI: the extra must be there
    import ompl  # noqa: F401
else:
    pytest.importorskip("ompl")

from prtv_bench.errors import ConfigError  # noqa: E402
from prtv_bench.params import PlannerParams  # noqa: E402
from prtv_bench.peers.ompl import (  # noqa: E402
    OMPL_PLANNERS,
    DiskValidity,
    OmplParams,
    OmplPlannerFunc,
    plan_ompl,
    register_ompl_planners,
    resample_polyline,
)
from prtv_bench.plan import SOLVED, TIMEOUT  # noqa: E402
from prtv_bench.workspace import Bounds, Circle, Rectangle, Workspace  # noqa: E402

PARAMS = PlannerParams()


def walls() -> Workspace:
    """20 x 20 m with two staggered walls: a path must wind between them."""
    return Workspace(name="walls", bounds=Bounds(0, 20, 0, 20), start=(2.0, 2.0),
                     goal=(18.0, 18.0),
                     obstacles=(Rectangle((0.0, 6.0), (14.0, 7.0)),
                                Rectangle((6.0, 13.0), (20.0, 14.0)),
                                Circle((10.0, 10.0), 1.5)))


def plan(name: str, seed: int = 0, ws: Workspace | None = None, **kw):
    kw.setdefault("time_limit_s", 10.0)
    return plan_ompl(ws or walls(), name, PARAMS, np.random.default_rng([seed, 0]), seed=seed,
                     **kw)


@pytest.mark.parametrize("name", list(OMPL_PLANNERS))
def test_every_peer_plans_a_clear_path(name):
    p = plan(name)
    assert p.status == SOLVED and p.success, p.reason
    ws = walls()
    assert np.allclose(p.waypoints[0], ws.start) and np.allclose(p.waypoints[-1], ws.goal)
    assert p.steps == len(p.waypoints) >= 2
    length = np.linalg.norm(np.diff(p.waypoints, axis=0), axis=1).sum()
    assert p.path_length_m == pytest.approx(length)
    # the continuous path of the disk centre keeps more than the radius everywhere
    r = p.disk_radius_m
    assert r == pytest.approx(OmplParams().resolve_disk_radius(PARAMS))
    dense = resample_polyline(p.waypoints, 0.005)
    assert ws.distance_to_obstacles(dense).min() > r
    assert DiskValidity(ws, r, 0.0).inside_bounds(dense).all()
    assert p.min_clearance_m > r
    assert p.tree_size > 0 and p.iterations > 0 and 0 < p.plan_time_s < 10
    row = json.loads(json.dumps(p.to_dict()))
    assert row["steps"] == p.steps and row["parameters"]["ompl_planner"]
    assert row["parameters"]["disk_radius_m"] == pytest.approx(r)


def test_seeded_runs_are_reproducible_in_a_reused_process():
    reproducible = [n for n, info in OMPL_PLANNERS.items() if info.reproducible]
    raw = OmplParams(simplify="none")
    first = {n: plan(n, seed=5, ompl_params=raw).waypoints for n in reproducible}
    # other runs in between draw from OMPL's global generator
    plan("ompl-prm", seed=9)
    plan("ompl-rrt", seed=11, ws=walls())
    for n in reproducible:
        again = plan(n, seed=5, ompl_params=raw)
        assert np.array_equal(again.waypoints, first[n]), n
    # and the default (shortcut) simplification is deterministic too
    a, b = plan("ompl-rrtconnect", seed=5), plan("ompl-rrtconnect", seed=5)
    assert np.array_equal(a.waypoints, b.waypoints) and a.ompl_seed == b.ompl_seed


def test_different_seeds_give_different_raw_paths():
    raw = OmplParams(simplify="none")
    paths = {plan("ompl-rrt", seed=s, ompl_params=raw).waypoints.tobytes() for s in range(4)}
    assert len(paths) > 1


def test_a_fresh_process_plans_the_same_path():
    here = plan("ompl-rrtconnect", seed=3, ompl_params=OmplParams(simplify="none"))
    code = textwrap.dedent("""
        import json, sys
        import numpy as np
        sys.path.insert(0, sys.argv[1])
        from test_ompl_planners import plan
        from prtv_bench.peers.ompl import OmplParams
        p = plan("ompl-rrtconnect", seed=3, ompl_params=OmplParams(simplify="none"))
        print(json.dumps(p.waypoints.tolist()))
    """)
    import pathlib
    out = subprocess.run([sys.executable, "-c", code, str(pathlib.Path(__file__).parent)],
                         capture_output=True, text=True, timeout=60, check=True)
    assert np.array_equal(np.array(json.loads(out.stdout.strip().splitlines()[-1])),
                          here.waypoints)


def test_a_reused_worker_process_gives_the_same_paths():
    """One worker process (as a joblib worker is reused) plans seeds 3, 4, 3, 4, 3 in turn."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    func = OmplPlannerFunc("ompl-rrtconnect", OmplParams(simplify="none"))
    ws = walls()  # only prtv_bench objects cross to the worker (picklable by reference)
    jobs = [3, 4, 3, 4, 3]
    with ProcessPoolExecutor(max_workers=1,
                             mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = [pool.submit(func, ws, PARAMS, np.random.default_rng([s, 0]), seed=s,
                               time_limit_s=10) for s in jobs]
        remote = [f.result(timeout=60) for f in futures]
    assert len({p.waypoints.tobytes() for p in remote}) == 2
    for seed, got in zip(jobs, remote, strict=True):
        here = func(ws, PARAMS, np.random.default_rng([seed, 0]), seed=seed, time_limit_s=10)
        assert np.array_equal(got.waypoints, here.waypoints)


def test_time_limit_goes_to_solve_and_gives_timeout():
    # the goal sits in a closed box: no planner can reach it
    boxed = Workspace(name="boxed", bounds=Bounds(0, 20, 0, 20), start=(2.0, 2.0),
                      goal=(15.0, 15.0),
                      obstacles=(Rectangle((12.0, 12.0), (18.0, 13.0)),
                                 Rectangle((12.0, 17.0), (18.0, 18.0)),
                                 Rectangle((12.0, 12.0), (13.0, 18.0)),
                                 Rectangle((17.0, 12.0), (18.0, 18.0))))
    p = plan("ompl-rrtconnect", ws=boxed, time_limit_s=0.3)
    assert p.status == TIMEOUT and not p.success and p.steps == 0
    assert "time limit" in p.reason
    assert 0.25 < p.plan_time_s < 2.0


def test_start_that_does_not_fit_the_disk_fails_with_a_reason():
    p = plan("ompl-rrt", ompl_params=OmplParams(disk_radius_m=2.5))
    assert p.status == "failed" and "start [2.0, 2.0] is not free" in p.reason


def test_registered_peers_run_through_run_planner_and_pickle():
    from prtv_bench.planners import planner_names, run_planner

    assert register_ompl_planners() == list(OMPL_PLANNERS)
    assert set(OMPL_PLANNERS) <= set(planner_names())
    p = run_planner(walls(), "ompl-rrtconnect", PARAMS, np.random.default_rng([1, 0]),
                    seed=1, time_limit_s=10)
    assert p.status == SOLVED and p.steps >= 2
    func = pickle.loads(pickle.dumps(OmplPlannerFunc("ompl-rrt", OmplParams(range_m=3.0))))
    assert func(walls(), PARAMS, np.random.default_rng(0), seed=0,
                time_limit_s=10).status == SOLVED
    with pytest.raises(ConfigError):
        plan_ompl(walls(), "ompl-foo", PARAMS, np.random.default_rng(0))


def test_status_enum_of_the_export_is_ompls_own():
    from ompl import base as ob

    from prtv_bench.export.ompl_log import OMPL_STATUS_ENUM

    kind = ob.PlannerStatus.PlannerStatusType
    names = [ob.PlannerStatus(kind(i)).asString() for i in range(kind.TYPE_COUNT.value)]
    assert tuple(names) == OMPL_STATUS_ENUM
