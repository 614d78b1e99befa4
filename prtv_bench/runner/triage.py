"""Which runs of a batch are recorded and still valid, which are stale, and which run now.

A results folder grows: runs are keyed by their identity, not by the config that first
wrote the folder. Adding seeds, conditions, planners, workspaces or grid points runs only
the new runs; a recorded run stays valid as long as what decides its result is unchanged.

Identity of a run (:func:`run_identity`, recorded in every row as ``run_identity``)
    Four short digests, so that a stale run can say what changed:

    - ``p`` the planner: its base algorithm and every planner parameter (OMPL parameters
      for the OMPL peers);
    - ``w`` the workspace: the digest of the world as loaded, and the condition;
    - ``s`` the random stream: root seed, spawn key, seed and the grid point's values;
    - ``r`` the robot: whether the plan is rolled and the ``locomotion:`` overrides.

    Not part of it: the planner's display label and the run's position in the config
    (shown from the current config), the backend and ``jobs`` (results never depend on
    them), and the prtv-bench version (a new version would make every run stale; compare
    two folders with ``prtv-bench compare`` instead).

The time limit
    is not part of the identity either, because a run that ended on its own is the same
    run under any limit it ended within: a recorded ``solved`` or ``failed`` run stays valid
    when the new limit is at least its plan time, an ``error`` stays valid; a ``timeout`` is
    stale whenever the limit changed (raising it is how a user asks for those runs again).

A solved run whose plan file is missing from the folder (it could not be written, or was
deleted) is run again, which writes it.

Rows recorded by an older prtv-bench carry no identity: they are valid when the folder's
header has this config's fingerprint (the rule of that version) and stale otherwise.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from prtv_bench.errors import ConfigError
from prtv_bench.plan import ERROR, FAILED, SOLVED, TIMEOUT
from prtv_bench.runner.runs import IDENTITY_KEY, RunSpec, run_identity

#: what each part of an identity stands for, in the words of a stale-run message
PARTS = {"p": "planner parameters", "w": "workspace", "s": "seed", "r": "robot"}
TIME_LIMIT = "time limit"
LEGACY = "recorded by an older prtv-bench for another config"
#: what ``--rerun`` accepts: recorded statuses, and ``stale``
RERUN_CHOICES = ("failed", "timeout", "error", "stale")
#: what ``--only`` filters on
ONLY_KEYS = ("planner", "workspace")


def _parts(identity: str) -> dict[str, str]:
    return dict(item.split(":", 1) for item in identity.split() if ":" in item)


def stale_reasons(row: Mapping[str, Any], spec: RunSpec, *, legacy_valid: bool) -> list[str]:
    """Why the recorded ``row`` is not a valid result of ``spec`` (empty: it is)."""
    recorded = row.get(IDENTITY_KEY)
    if not isinstance(recorded, str) or not recorded:
        return [] if legacy_valid else [LEGACY]
    old, new = _parts(recorded), _parts(run_identity(spec))
    reasons = [PARTS[k] for k in PARTS if old.get(k) != new.get(k)]
    if not _within_limit(row, spec.time_limit_s):
        reasons.append(TIME_LIMIT)
    return reasons


def _within_limit(row: Mapping[str, Any], limit_s: float) -> bool:
    old = row.get("time_limit_s")
    if isinstance(old, (int, float)) and float(old) == float(limit_s):
        return True
    status = row.get("status")
    if status == ERROR:
        return True
    if status in (SOLVED, FAILED):
        t = row.get("plan_time_s")
        return isinstance(t, (int, float)) and float(t) <= limit_s
    return False        # a timeout under another limit


@dataclass
class Triage:
    """The runs of a batch sorted by what happens to them (each spec in one list)."""

    valid: list[RunSpec] = field(default_factory=list)      # recorded, kept
    new: list[RunSpec] = field(default_factory=list)        # not recorded: run
    stale: list[tuple[RunSpec, list[str]]] = field(default_factory=list)
    rerun: list[RunSpec] = field(default_factory=list)      # recorded, asked to run again
    excluded: list[RunSpec] = field(default_factory=list)   # not selected by --only
    #: run ids among ``excluded`` whose record is stale (not a result of this config)
    stale_unselected: set[str] = field(default_factory=set)
    rerun_stale: bool = False

    @property
    def pending(self) -> list[RunSpec]:
        """What runs now, in canonical order."""
        stale = [s for s, _ in self.stale] if self.rerun_stale else []
        return sorted(self.new + self.rerun + stale, key=lambda s: s.index)

    @property
    def replacing(self) -> set[str]:
        """Run ids whose recorded row the new one supersedes."""
        ids = {s.run_id for s in self.rerun}
        if self.rerun_stale:
            ids |= {s.run_id for s, _ in self.stale}
        return ids

    def stale_summary(self) -> str:
        """``"12 recorded runs are stale (planner parameters: 10, time limit: 2)"``."""
        counts = Counter(r for _, reasons in self.stale for r in reasons)
        what = ", ".join(f"{k}: {v}" for k, v in counts.most_common())
        n = len(self.stale)
        return f"{n} recorded run{'s are' if n != 1 else ' is'} stale ({what})"

    def stale_examples(self, limit: int = 3) -> str:
        shown = ", ".join(s.run_id for s, _ in self.stale[:limit])
        more = len(self.stale) - limit
        return shown + (f" and {more} more" if more > 0 else "")


def triage(specs: Iterable[RunSpec], records: Mapping[str, Mapping[str, Any]], *,
           legacy_valid: bool, rerun: Iterable[str] = (),
           only: Mapping[str, set[str]] | None = None) -> Triage:
    """Sort ``specs`` against the recorded ``records`` (run id → row).

    ``rerun``: recorded statuses to run again (``failed``, ``timeout``, ``error``) and
    ``stale`` (run the stale ones again instead of refusing). ``only``: run only the specs
    whose planner / workspace is in the given sets (the others are neither run nor
    re-run; their valid records still count)."""
    wanted = set(rerun)
    statuses = {FAILED: "failed", TIMEOUT: "timeout", ERROR: "error"}
    out = Triage(rerun_stale="stale" in wanted)
    for spec in specs:
        selected = not only or all(
            getattr(spec, key) in names for key, names in only.items() if names)
        row = records.get(spec.run_id)
        if row is None:
            (out.new if selected else out.excluded).append(spec)
            continue
        reasons = stale_reasons(row, spec, legacy_valid=legacy_valid)
        if reasons:
            if selected:
                out.stale.append((spec, reasons))
            else:
                out.excluded.append(spec)
                out.stale_unselected.add(spec.run_id)
        elif selected and (statuses.get(str(row.get("status"))) in wanted
                           or _plan_file_missing(row, spec)):
            out.rerun.append(spec)
        else:
            out.valid.append(spec)
    return out


def _plan_file_missing(row: Mapping[str, Any], spec: RunSpec) -> bool:
    """A solved run whose plan file should be in the folder and is not (it could not be
    written, e.g. on a full disk, or was deleted): run again, which writes it (the run is
    deterministic, so its row comes back the same)."""
    return bool(spec.plan_path) and row.get("status") == SOLVED \
        and not Path(str(spec.plan_path)).is_file()


def parse_only(text: str | None, specs: Iterable[RunSpec]) -> dict[str, set[str]]:
    """``--only planner=prt-v,workspace=ws1`` (a key may repeat: the union) → the sets to
    select. Unknown keys or names are a one-line :class:`ConfigError` with the known ones
    (and a close match)."""
    if not text:
        return {}
    import difflib

    specs = list(specs)
    known = {key: sorted({getattr(s, key) for s in specs}) for key in ONLY_KEYS}
    out: dict[str, set[str]] = {}
    for item in text.split(","):
        key, sep, value = (x.strip() for x in item.partition("="))
        if not sep or not key or not value:
            raise ConfigError(f"expected KEY=NAME[,KEY=NAME...], got {item.strip()!r}",
                              field="--only")
        if key not in known:
            raise ConfigError(f"unknown key {key!r} (known: {', '.join(ONLY_KEYS)})",
                              field="--only")
        if value not in known[key]:
            close = difflib.get_close_matches(value, known[key], n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ConfigError(f"no {key} {value!r} in this config (known: "
                              f"{', '.join(known[key])}){hint}", field="--only")
        out.setdefault(key, set()).add(value)
    return out


def parse_rerun(values: Iterable[str]) -> set[str]:
    """``--rerun failed,timeout`` (repeatable) → the set; unknown words are a ConfigError."""
    import difflib

    out: set[str] = set()
    for value in values:
        for word in (w.strip() for w in value.split(",")):
            if not word:
                continue
            if word not in RERUN_CHOICES:
                close = difflib.get_close_matches(word, RERUN_CHOICES, n=1)
                hint = f"; did you mean {close[0]!r}?" if close else ""
                raise ConfigError(f"unknown value {word!r} (choose from "
                                  f"{', '.join(RERUN_CHOICES)}){hint}", field="--rerun")
            out.add(word)
    return out


__all__ = ["IDENTITY_KEY", "ONLY_KEYS", "RERUN_CHOICES", "Triage", "parse_only",
           "parse_rerun", "run_identity", "stale_reasons", "triage"]
