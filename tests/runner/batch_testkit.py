"""Small worlds and configs for the batch runner tests (no test functions here).

Configs load the test planners of ``plugin_planners.py`` as a plugin *file*, so that the
batch's worker processes register them too.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import yaml

ROOT = Path(__file__).resolve().parents[2]
PLUGIN = Path(__file__).resolve().with_name("plugin_planners.py")

OPEN_WS = {"name": "open", "bounds": {"x": [0, 12], "y": [0, 12]}, "start": [1.5, 1.5],
           "goal": [10.5, 10.5], "obstacles": [{"type": "circle", "center": [6, 6],
                                                "radius": 1.0}]}
DOTS_WS = {"name": "dots", "bounds": {"x": [0, 16], "y": [0, 16]}, "start": [1.5, 1.5],
           "goal": [14.5, 14.5], "obstacles": [],
           "generate": [{"type": "random_circles", "count": 4, "center_x": [4, 12],
                         "center_y": [4, 12], "radius": [0.5, 1.0], "seed": 3,
                         "keep_out": 1.0}]}


def write_workspaces(folder: Path) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "open.yaml").write_text(yaml.safe_dump(OPEN_WS, sort_keys=False))
    (folder / "dots.yaml").write_text(yaml.safe_dump(DOTS_WS, sort_keys=False))


def config_dict(**fields: Any) -> dict[str, Any]:
    cfg: dict[str, Any] = {
        "name": "tiny",
        "plugins": [str(PLUGIN)],
        "workspaces": ["open.yaml", {"path": "dots.yaml", "conditions": [0, 1]}],
        "planners": ["fake"],
        "seeds": [0, 1, 2],
        "time_limit_s": 5,
        "jobs": 2,
        "simulate": False,
    }
    cfg.update(fields)
    return {k: v for k, v in cfg.items() if v is not None}


def write_config(folder: Path, name: str = "cfg.yaml", **fields: Any) -> Path:
    write_workspaces(folder)
    path = folder / name
    path.write_text(yaml.safe_dump(config_dict(**fields), sort_keys=False))
    return path


def record_lines(out: Path) -> list[dict[str, Any]]:
    """The run records of ``out/runs.jsonl`` (complete lines only)."""
    lines = (out / "runs.jsonl").read_bytes().split(b"\n")[:-1]
    recs = [json.loads(x) for x in lines]
    return [r for r in recs if r.get("kind") == "run"]


def cli_command() -> list[str]:
    return [sys.executable, "-m", "prtv_bench"]


def like_a_terminal() -> None:
    """``preexec_fn`` for a batch that a test stops with SIGINT: the default Ctrl-C
    disposition, as in a terminal. A test process started in the background of a
    non-interactive shell (``cmd &``, as CI scripts and job runners do) inherits SIGINT
    *ignored*, and Python then never raises KeyboardInterrupt: the batch would run on."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)
