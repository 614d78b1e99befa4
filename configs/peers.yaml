# yaml-language-server: $schema=config.schema.json
# Table I with OMPL peers beside PRT / PRT-V (prtv_bench/peers).
#
# The paper's study (configs/table1.yaml: workspace 1, 20 random conditions x 5 planner
# seeds = 100 runs per planner, failure = over 20 minutes) plus OMPL's sampling-based
# planners, which plan the centre of a disk robot through the same worlds with the same
# conditions, seeds and time limit, into the same results folder: Table I, the figures,
# `prtv-bench report` and `prtv-bench export --ompl-log` show the OMPL rows beside
# PRT / PRT-V. Needs the optional extra: pip install 'prtv-bench[ompl]'.
#
#   prtv-bench run configs/peers.yaml                 # resumable; results/peers/
#   prtv-bench report results/peers --out results/peers/report.html
#   prtv-bench export results/peers --ompl-log results/peers/arena.log
#   ompl_benchmark_statistics -d results/peers/arena.db results/peers/arena-*.log
#
# The disk robot (prtv_bench/peers/ompl/): its radius is the circumradius of the smallest
# support polygon, edge L_min = min_nominal_length_m (0.2 m), plus its clearance margin
# clearance_margin_ratio x L_min: 0.2/sqrt(3) + 0.02 = 0.1355 m. steps = waypoints of the
# simplified path, path_length_m its length; no locomotion simulation (a disk-robot plan
# has no support polygons; simulate: lists the truss planners). OMPL's own parameters
# (disk_radius_m, range_m, check_resolution_m, simplify, max_time_s, checker, field_cell_m:
# prtv_bench.peers.ompl.OmplParams) keep their documented defaults here; an ompl-* planner's
# `parameters:` takes them beside the PlannerParams names, e.g.
#   - {name: rrtc-r03, base: ompl-rrtconnect, parameters: {disk_radius_m: 0.3}}
# and a sweep may grid over them (prtv-bench sweep configs/peers.yaml --grid
# disk_radius_m=0.15,0.3); they appear in runs.csv as param_disk_radius_m and param_ompl_*.
#
# On a Dask cluster (pip install 'prtv-bench[dask]' here and on the workers):
#   prtv-bench run configs/peers.yaml --scheduler tcp://HOST:8786
#
# Seeded OMPL runs are reproducible: the run's stream seeds OMPL's global generator before
# each run and every OMPL object is made afresh (ompl-prm excepted: its roadmap grows in a
# second thread).
name: peers
description: Table I with OMPL peers (disk robot) beside PRT, PRT with stopovers and PRT-V.
workspaces:
  - path: ../workspaces/ws1_random_circles.yaml
    conditions: {count: 20}        # 20 random conditions, as Table I
planners:
  - name: prt
    label: PRT
  - name: prt-stopover
    label: PRT w/ stopover
  - name: prt-v
    label: PRT-V
  - name: ompl-rrtconnect
    label: OMPL RRT-Connect
  - name: ompl-rrt
    label: OMPL RRT
  - name: ompl-prm
    label: OMPL PRM
  - name: ompl-kpiece1
    label: OMPL KPIECE1
parameters:                        # the paper's values (also the defaults), stated here
  fixed_nominal_length_m: 0.2
  initial_nominal_length_m: 1.25
  mixing_factor: 0.3
  alpha: 0.5
  min_nominal_length_m: 0.2        # also sizes the OMPL disk robot (see above)
  clearance_margin_ratio: 0.1
seeds: {count: 5}                  # 20 conditions x 5 seeds = 100 runs per planner
root_seed: 0
time_limit_s: 1200                 # failure: running time over 20 minutes, for every planner
jobs: auto
out: results/peers
simulate: [prt, prt-stopover, prt-v]
