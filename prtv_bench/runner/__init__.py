"""The batch runner: run configs (:mod:`.config`), runs and their expansion (:mod:`.runs`),
time limits (:mod:`.watchdog`), what a worker runs (:mod:`.worker`), the local process pool
(:mod:`.pool`) and the Dask cluster (:mod:`.dask_backend`), the batch (:mod:`.batch`), and
the events a batch reports (:mod:`.events`). The durable per-run record is
:mod:`prtv_bench.results.store`; the results folder after a batch is written by
:mod:`prtv_bench.study`."""

from prtv_bench.results.store import safe_filename
from prtv_bench.runner.batch import BatchResult, execute_batch
from prtv_bench.runner.config import RunConfig, config_json_schema, load_run_config
from prtv_bench.runner.pool import run_isolated
from prtv_bench.runner.runs import (
    TIMING_COLUMNS,
    RunSpec,
    execution_order,
    expand_runs,
    make_run_id,
)
from prtv_bench.runner.watchdog import HardTimeout
from prtv_bench.runner.worker import FILES_KEY, execute_run, write_returned_files
from prtv_bench.seeding import spawn_key_for

__all__ = ["FILES_KEY", "TIMING_COLUMNS", "BatchResult", "HardTimeout", "RunConfig",
           "RunSpec", "config_json_schema", "execute_batch", "execute_run", "execution_order",
           "expand_runs", "load_run_config", "make_run_id", "run_isolated", "safe_filename",
           "spawn_key_for", "write_returned_files"]
