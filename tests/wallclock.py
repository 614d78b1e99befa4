"""Time bounds that hold on a loaded machine (the rule is in tests/README.md).

- How much *work* something does ("fails quickly", "is cheap") is measured in CPU time,
  :func:`cpu_s` (``time.process_time``: this process, all its threads), which other
  processes competing for the cores do not inflate.
- A bound that is wall-clock by nature (a time limit, a watchdog, a kill, a subprocess that
  must end) is ``promised + wall_slack(idle_s)``: what the code under test promises, plus
  ``SLOWDOWN`` times the worst overrun on an idle machine (``idle_s``), scaled further by
  the load average (:func:`load_factor`, the formula of ``tests/hostile/worlds.py``
  ``grace_s``). The fixed factor is there because the 1-minute load average lags a load
  that has just started: the bound must hold at 4x oversubscription (2 cores, 8 busy
  processes) before the load average shows it.

tests/ is on ``sys.path`` (rootdir conftest), so test modules ``import wallclock``.
"""

from __future__ import annotations

import os
import time

#: every wall-clock bound holds at this oversubscription by itself: 2 cores, 8 busy
#: processes (``python benchmarks/cpu_hog.py --procs 8 -- python -m pytest ...``)
OVERSUBSCRIPTION = 4.0
#: how much slower than idle a test's process runs there: its share of 2 cores among 9
#: runnable processes is 4.5x; measured 5.4x (a planner stage of 1.22 s of CPU took 6.6 s
#: beside 8 busy processes, in a VM); the slack uses 6
SLOWDOWN = 6.0

#: CPU time of this process (all threads): the measure of "how much work"
cpu_s = time.process_time


def load_factor() -> float:
    """How oversubscribed the machine is: the 1-minute load average over the cores, at
    least 1 (as ``tests/hostile/worlds.py`` ``grace_s``)."""
    try:
        load = os.getloadavg()[0] / (os.cpu_count() or 1)
    except OSError:
        load = 1.0
    return max(1.0, load)


def wall_slack(idle_s: float) -> float:
    """The slack of a wall-clock bound whose overrun is at most ``idle_s`` on an idle
    machine: ``idle_s`` x SLOWDOWN x :func:`load_factor`."""
    return idle_s * SLOWDOWN * load_factor()
