# yaml-language-server: $schema=config.schema.json
# prtv-bench quick config: the embedded default of `prtv-bench run` (no CONFIG given).
#
# All three planners of Table I on a few conditions of workspace 1 plus workspaces 2 and 3:
# 3 planners x (6 conditions of ws1 + ws2 + ws3) x 2 seeds = 48 runs, well under a minute
# on 2 cores. Only PRT-V's plans are simulated: rolling a 0.2 m PRT plan of ~550 steps takes
# 0.6-1.6 s, ten times as long as planning it (table1.yaml simulates every plan).
#
# The packaged copy prtv_bench/data/quick.yaml must stay byte-identical to this file (a
# test checks it); its ../workspaces/ paths then find the packaged workspaces.
#
# Editors: the first line points the YAML language server at configs/config.schema.json
# (`prtv-bench schema config` prints it) for validation and completion.
name: quick
description: Smoke benchmark of PRT, PRT with stopovers and PRT-V on the paper's workspaces.
workspaces:
  - path: ../workspaces/ws1_random_circles.yaml
    conditions: {count: 6}         # generator seeds 0..5 of the forty random circles
  - ../workspaces/ws2_zigzag.yaml
  - ../workspaces/ws3_two_passages.yaml
planners:
  - prt                            # fixed nominal length 0.2 m, goal only
  - prt-stopover                   # fixed nominal length 0.2 m, Voronoi stopovers
  - prt-v                          # the paper's algorithm
seeds: [0, 1]
root_seed: 0
time_limit_s: 30                   # PRT on workspace 3 may take longer: then a timeout
jobs: auto
simulate: [prt-v]
