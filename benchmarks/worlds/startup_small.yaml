# A small world that PRT-V plans in ~0.04 s: the `plan` run of benchmarks/startup.py and of
# tests/cli/test_startup_imports.py
name: startup_small
bounds: {x: [0, 12], y: [0, 12]}
start: [1.5, 1.5]
goal: [10.5, 10.5]
obstacles:
  - {type: circle, center: [4, 5], radius: 0.8}
  - {type: circle, center: [8, 7], radius: 0.8}
  - {type: rectangle, min: [5.5, 2], max: [6.5, 4]}
