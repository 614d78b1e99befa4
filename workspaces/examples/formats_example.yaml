# The example of docs/formats.md §1, verbatim: every form a workspace file in the wild uses.
name: zigzag                      # optional; defaults to the file stem
bounds: {x: [0, 40], y: [0, 40]}  # axis-aligned limits of the ground
start: [2, 1]                     # centre of the initial support polygon
goal: [36, 38]
obstacles:                        # any mix, in any order; may be empty
  - {type: circle, center: [10, 20], radius: 1.5}
  - {type: rectangle, min: [4, 4], max: [6, 9]}
  - {type: polygon, points: [[10, 10], [22, 10], [22, 22], [10, 22]]}   # simple, may be non-convex
