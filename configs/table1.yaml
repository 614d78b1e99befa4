# yaml-language-server: $schema=config.schema.json
# Table I of the paper (Sec. IV), set up as the paper sets it up:
#
#   "Workspace 1 is used for the reference environment to test 20 different random
#    conditions. [...] We define planning failure as a running time that exceeds 20
#    minutes. Results are listed as the average of 100 simulations."
#
# Workspace 1 (forty random circles), conditions 0..19 of its generator, 5 planner seeds
# each: 100 runs per planner, 20-minute limit. PRT and PRT with stopovers use the paper's
# fixed nominal length 0.2 m; PRT-V starts at 1.25 m. Workspaces 2 and 3 (5 seeds each)
# show the bottleneck worlds of Fig. 6. Every solved plan is rolled by the keyframe gait:
# Table I leads with the executable success ratio (solved and locomotion-feasible).
#
# Two variants beside the paper's planners:
# - "PRT-V (paper steps)": executable_steps off, i.e. the paper's step rules literally
#   (outward distortion, ratio band (0.75, 1.25), L_max 2.5 m, triangle footprint);
# - "PRT-V (prune_narrow off)": the paper's roadmap literally (Voronoi edges narrower than
#   L_min allows are kept), with the executable step rules;
# and prtv-bench's own planner beside them:
# - "PRT-VA (adaptive)": prt-va, the size planned along the whole Voronoi path
#   (docs/planner.md).
#
#   prtv-bench run configs/table1.yaml            # resumable; results/table1/
#   prtv-bench table results/table1 --format latex
name: table1
description: Table I of the paper - PRT vs PRT with stopovers vs PRT-V on workspace 1.
workspaces:
  - path: ../workspaces/ws1_random_circles.yaml
    conditions: {count: 20}        # 20 random conditions
  - ../workspaces/ws2_zigzag.yaml
  - ../workspaces/ws3_two_passages.yaml
planners:
  - name: prt
    label: PRT
  - name: prt-stopover
    label: PRT w/ stopover
  - name: prt-v
    label: PRT-V
  - name: prt-v-paper-steps
    base: prt-v
    label: PRT-V (paper steps)
    parameters: {executable_steps: false}
  - name: prt-v-noprune
    base: prt-v
    label: PRT-V (prune_narrow off)
    parameters: {prune_narrow: false}
  - name: prt-va
    label: PRT-VA (adaptive)
parameters:                        # the paper's values (also the defaults), stated here
  fixed_nominal_length_m: 0.2      # "the fixed nominal length of PRT [...] 0.2 m"
  initial_nominal_length_m: 1.25   # "The initial edge length of VTT is set as 1.25 m"
  mixing_factor: 0.3               # "set as 30% in this study"
  alpha: 0.5
seeds: {count: 5}                  # ws1: 20 conditions x 5 seeds = 100 runs per planner
root_seed: 0
time_limit_s: 1200                 # failure: running time over 20 minutes
jobs: auto
out: results/table1
simulate: true
