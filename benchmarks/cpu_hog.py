"""Run a command on an oversubscribed machine: N busy processes beside it.

    python benchmarks/cpu_hog.py [--procs N] [--warmup S] -- COMMAND [ARGS...]
    python benchmarks/cpu_hog.py --procs 8 -- python -m pytest -q -x tests/hostile tests/runner

Starts N processes that spin on the CPU (default: 2 x the cores), runs COMMAND beside them,
stops them afterwards (also on Ctrl-C or when COMMAND fails), and prints the load average
before and after and COMMAND's exit code, which is also this script's exit code. The suite's
wall-clock bounds must hold at 4x oversubscription (2 cores, 8 busy processes; see
tests/README.md). ``--warmup`` waits that long after starting the hogs before COMMAND starts
(the 1-minute load average needs about a minute to show them; the default 0 is the harder
case for bounds that scale with it).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import shlex
import signal
import subprocess
import sys
import time

SPIN = "while True:\n    pass\n"


def _load() -> str:
    one, five, fifteen = os.getloadavg()
    return f"{one:.2f} {five:.2f} {fifteen:.2f}"


def _running() -> int:
    """Processes runnable right now (/proc/stat procs_running), or -1 where unknown."""
    try:
        with open("/proc/stat", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("procs_running"):
                    return int(line.split()[1])
    except OSError:
        pass
    return -1


def main() -> int:
    argv = sys.argv[1:]
    if "--" in argv:
        cut = argv.index("--")
        ours, command = argv[:cut], argv[cut + 1:]
    else:
        ours, command = argv, []
    cores = os.cpu_count() or 1
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                 usage="%(prog)s [--procs N] [--warmup S] -- COMMAND ...")
    ap.add_argument("--procs", type=int, default=2 * cores,
                    help=f"busy processes (default 2 x {cores} cores = {2 * cores})")
    ap.add_argument("--warmup", type=float, default=0.0,
                    help="seconds between starting the hogs and starting COMMAND")
    args = ap.parse_args(ours)
    if not command:
        ap.error("give the command to run after --")
    print(f"cpu_hog: {args.procs} busy processes on {cores} cores "
          f"({args.procs / cores:.1f} per core); load average before: {_load()}",
          flush=True)
    hogs: list[subprocess.Popen] = []
    rc = 1
    t0 = time.perf_counter()

    def stop(signum, frame):        # SIGTERM: clean up like Ctrl-C (the finally below)
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, stop)
    try:
        for _ in range(max(0, args.procs)):
            hogs.append(subprocess.Popen([sys.executable, "-c", SPIN],
                                         stdin=subprocess.DEVNULL))
        if args.warmup > 0:
            time.sleep(args.warmup)
        print(f"cpu_hog: running {shlex.join(command)} (runnable now: {_running()})",
              flush=True)
        t0 = time.perf_counter()
        try:
            rc = subprocess.call(command)
        except FileNotFoundError as err:
            print(f"cpu_hog: cannot run the command: {err}", file=sys.stderr)
            rc = 127
        except KeyboardInterrupt:
            rc = 130
        wall = time.perf_counter() - t0
        print(f"cpu_hog: command exit code {rc} after {wall:.1f} s; load average after: "
              f"{_load()} (runnable now: {_running()})", flush=True)
    finally:
        for hog in hogs:
            with contextlib.suppress(ProcessLookupError):
                hog.send_signal(signal.SIGKILL)
        for hog in hogs:
            hog.wait()
    print(f"cpu_hog: stopped {len(hogs)} busy processes", flush=True)
    return rc


if __name__ == "__main__":
    sys.exit(main())
