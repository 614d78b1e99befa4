# Explicit and generated obstacles together (no name: it defaults to the file stem).
#
# `generate` is a list (or a single mapping) of generator entries. Condition c of entry
# with `seed: s` draws from numpy.random.default_rng(numpy.random.SeedSequence([s, c])),
# so `--condition 3` is the same world on every machine. Give each entry its own seed.
# A circle that would come within `keep_out` metres (default 1.0) of the start or the goal
# is re-drawn, so every condition is a valid world.
bounds: {x: [0, 30], y: [0, 20]}
start: [1.5, 1.5]
goal: [28, 18]
obstacles:
  - {type: rectangle, min: [12, 0], max: [14, 12]}     # a wall from the bottom edge
generate:
  - {type: random_circles, count: 15, center_x: [0, 30], center_y: [0, 20],
     radius: [0.3, 1.0], seed: 11, keep_out: 1.5}
  - {type: random_circles, count: 3, center_x: [20, 28], center_y: [4, 16],
     radius: [1.5, 2.5], seed: 12}
