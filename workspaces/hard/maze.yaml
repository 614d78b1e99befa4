# Hard world "maze": a random perfect maze (randomized depth-first search) over the whole
# world; start and goal in cells at opposite corners, joined by exactly one route.
#
# Cells 2.5, 2.86 or 3.33 m (8, 7 or 6 per side, picked at random), walls 0.2-0.3 m thick,
# the bounds as the outer wall; openings and corridors at least 2.2 m wide. Start and goal
# are 1.25 m from the corners, so they stay >= 1 m from every wall for every cell size.
#
# A condition selects one instance: condition c draws from
#     numpy.random.default_rng(numpy.random.SeedSequence([seed, c]))      (seed below)
# so `prtv-bench plan workspaces/hard/maze.yaml --condition 3` is the same world
# everywhere. Exact draws and ranges: prtv_bench/workspace/families.py; docs/formats.md §1.
name: maze
bounds: {x: [0, 20], y: [0, 20]}
start: [1.25, 1.25]
goal: [18.75, 18.75]
generate: {type: family, family: maze, seed: 104}
