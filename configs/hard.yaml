# yaml-language-server: $schema=config.schema.json
# The hard corpus: worlds of prtv-bench's own that the paper does not try (workspaces/hard/,
# one generated family per file, a condition selects an instance). Every planner over
# 12 instances of each family, one planner seed each:
#
#   family         what makes it hard
#   pocket_start   the start in a walled pocket whose only exit is a 0.5-0.9 m gap
#   pocket_goal    the same around the goal
#   slalom         3-5 full-width walls, one 1.0-1.8 m opening each, alternating ends
#   maze           a random perfect maze of 2.5-3.5 m cells
#   forest         ~130 circles of 0.2-0.8 m, typical gaps 0.5-1.5 m
#   keyhole        one wall across the world with a 0.35-0.7 m gap
#   pebble         one 0.1-0.25 m pebble 0.5-1 m from the start of an open world
#   sealed_goal    the goal inside a closed ring of walls (unreachable: a correct planner
#                  fails, at once, with reason "goal unreachable")
#
# 8 families x 12 instances x 4 planners = 384 runs, a 30 s limit each (the fixed-size
# planners time out in slaloms and mazes: a longer limit mostly costs wall time). Plans
# are not rolled here (Table I measures locomotion); add `simulate: true` to roll them.
#
#   prtv-bench run configs/hard.yaml        # results/hard/
name: hard
description: Every planner over the hard corpus (pockets, slaloms, mazes, forests, keyholes, pebbles, sealed goals).
workspaces:
  - {path: ../workspaces/hard/pocket_start.yaml, conditions: {count: 12}}
  - {path: ../workspaces/hard/pocket_goal.yaml, conditions: {count: 12}}
  - {path: ../workspaces/hard/slalom.yaml, conditions: {count: 12}}
  - {path: ../workspaces/hard/maze.yaml, conditions: {count: 12}}
  - {path: ../workspaces/hard/forest.yaml, conditions: {count: 12}}
  - {path: ../workspaces/hard/keyhole.yaml, conditions: {count: 12}}
  - {path: ../workspaces/hard/pebble.yaml, conditions: {count: 12}}
  - {path: ../workspaces/hard/sealed_goal.yaml, conditions: {count: 12}}
planners:
  - {name: prt, label: PRT}
  - {name: prt-stopover, label: PRT w/ stopover}
  - {name: prt-v, label: PRT-V}
  - {name: prt-va, label: PRT-VA (adaptive)}
seeds: [0]
root_seed: 0
time_limit_s: 30
jobs: auto
out: results/hard
simulate: false
