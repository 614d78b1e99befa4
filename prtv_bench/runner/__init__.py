"""The batch runner: run configs (:mod:`.config`), expansion and parallel execution
(:mod:`.runner`), the durable per-run record and resume (:mod:`.store`)."""

from prtv_bench.runner.config import RunConfig, config_json_schema, load_run_config
from prtv_bench.runner.runner import BatchResult, RunSpec, expand_runs, run_batch

__all__ = ["BatchResult", "RunConfig", "RunSpec", "config_json_schema", "expand_runs",
           "load_run_config", "run_batch"]
