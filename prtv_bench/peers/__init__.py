"""Peer planners benchmarked beside PRT / PRT-V in the same run matrix.

:mod:`prtv_bench.peers.ompl` plans the centre of a disk robot with OMPL's sampling-based
planners (optional extra ``pip install 'prtv-bench[ompl]'``). Nothing here is imported by
the core at import time; the planner registry (:mod:`prtv_bench.planners`) takes the peers'
entries from :func:`prtv_bench.peers.ompl.planner_entries` on its first use.
"""
