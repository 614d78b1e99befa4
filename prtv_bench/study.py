"""A study: a batch of runs (:mod:`prtv_bench.runner`) followed by its results folder
(:mod:`prtv_bench.results`): tables, ``runs.parquet``/``runs.csv`` and figures.

The runner only runs and records; this layer turns what it recorded into the folder a
user reads, from the durable records and the saved plan files (the pictures of the plans
are drawn here from ``plans/*.json``, not by the workers). The command line's ``run`` and
``sweep`` call :func:`run_study`; a library user may call
:func:`prtv_bench.runner.batch.execute_batch` and :func:`write_study_folder` separately.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping
from pathlib import Path

from prtv_bench.runner.batch import BatchResult, execute_batch, io_reason
from prtv_bench.runner.config import RunConfig
from prtv_bench.runner.events import ProgressSink


def run_study(config: RunConfig, *, out: str | os.PathLike[str] | None = None,
              jobs: int | None = None, force: bool = False,
              progress: ProgressSink | None = None, figures: bool = True,
              rerun: Iterable[str] = (),
              only: Mapping[str, set[str]] | None = None) -> BatchResult:
    """Run (resume, grow) ``config`` into ``out`` (:func:`execute_batch`, which says what
    ``rerun`` and ``only`` do), then write its results folder, also after an interruption
    (what was recorded is shown)."""
    def finish(result: BatchResult) -> None:
        # inside the batch's lock: no other batch writes the folder while this one draws
        try:
            write_study_folder(result, figures=figures)
        except KeyboardInterrupt:
            result.interrupted = True
        except OSError as err:
            # a full disk: the runs are recorded (runs.jsonl); the derived files are
            # written again by the next run of the command, or by `prtv-bench table`
            result.unwritten = io_reason(err, Path(result.out_dir))

    return execute_batch(config, out=out, jobs=jobs, force=force, progress=progress,
                         rerun=rerun, only=only, finish=finish)


def write_study_folder(result: BatchResult, *, figures: bool = True) -> None:
    """The results folder of a finished (or interrupted) batch: runs.parquet, runs.csv,
    table1.csv, table1.md, meta.json and, with ``figures``, figures/ (drawn from the
    records and the saved plan files)."""
    from prtv_bench.results.folder import write_results_folder

    write_results_folder(Path(result.out_dir), result.rows, result.meta, figures=figures)


__all__ = ["run_study", "write_study_folder"]
