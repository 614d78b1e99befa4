# yaml-language-server: $schema=config.schema.json
# Sweep of PRT-V over eq. (5)'s alpha and the mixing factor (Sec. III: 0.5 and 0.3 in the
# paper) on workspace 1: 5 x 5 grid points x 10 conditions x 2 seeds = 500 runs.
#
#   prtv-bench sweep configs/sweep_alpha_mixing.yaml
#
# table1.md has one row per grid point; figures/sweep_prt-v.png holds the heat maps of
# success ratio, mean running time and mean total steps over the grid.
name: sweep_alpha_mixing
description: PRT-V over alpha x mixing factor on workspace 1.
workspaces:
  - path: ../workspaces/ws1_random_circles.yaml
    conditions: {count: 10}
planners:
  - prt-v
seeds: {count: 2}
root_seed: 0
time_limit_s: 120
jobs: auto
simulate: false                    # the sweep is about planning
sweep:
  grid:
    alpha: [0.3, 0.4, 0.5, 0.6, 0.7]
    mixing_factor: [0.1, 0.2, 0.3, 0.5, 0.7]
