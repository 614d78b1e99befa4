"""Peer planners benchmarked beside PRT / PRT-V in the same run matrix.

:mod:`prtv_bench.peers.ompl` plans the centre of a disk robot with OMPL's sampling-based
planners (optional extra ``pip install 'prtv-bench[ompl]'``). Nothing here is imported by
the core; :func:`prtv_bench.planners.run_planner` reaches it lazily for names ``ompl-*``.
"""
