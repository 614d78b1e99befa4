# yaml-language-server: $schema=config.schema.json
# Table I of the paper (Sec. IV), set up as the paper sets it up:
#
#   "Workspace 1 is used for the reference environment to test 20 different random
#    conditions. [...] We define planning failure as a running time that exceeds 20
#    minutes. Results are listed as the average of 100 simulations."
#
# Workspace 1 (forty random circles), conditions 0..19 of its generator, 5 planner seeds
# each: 100 runs per planner, 20-minute limit. PRT and PRT with stopovers use the paper's
# fixed nominal length 0.2 m; PRT-V starts at 1.25 m. The fourth row is PRT-V with
# prune_narrow off, i.e. the paper's roadmap taken literally (PLANNER_NOTES: Voronoi edges
# narrower than L_min allows are kept); report both.
#
#   prtv-bench run configs/table1.yaml            # resumable; results/table1/
#   prtv-bench table results/table1 --format latex
name: table1
description: Table I of the paper - PRT vs PRT with stopovers vs PRT-V on workspace 1.
workspaces:
  - path: ../workspaces/ws1_random_circles.yaml
    conditions: {count: 20}        # 20 random conditions
planners:
  - name: prt
    label: PRT
  - name: prt-stopover
    label: PRT w/ stopover
  - name: prt-v
    label: PRT-V
  - name: prt-v-noprune
    base: prt-v
    label: PRT-V (prune_narrow off)
    parameters: {prune_narrow: false}
parameters:                        # the paper's values (also the defaults), stated here
  fixed_nominal_length_m: 0.2      # "the fixed nominal length of PRT [...] 0.2 m"
  initial_nominal_length_m: 1.25   # "The initial edge length of VTT is set as 1.25 m"
  mixing_factor: 0.3               # "set as 30% in this study"
  alpha: 0.5
seeds: {count: 5}                  # 20 conditions x 5 seeds = 100 runs per planner
root_seed: 0
time_limit_s: 1200                 # failure: running time over 20 minutes
jobs: auto
out: results/table1
simulate: true
