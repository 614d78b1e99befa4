# Hard world "slalom": 3-5 walls across the whole world between start and goal, each with
# one opening, the openings at alternating ends, so the way zigzags from wall to wall.
#
# Walls perpendicular to the start->goal direction (here x), spanning the bounds in y,
# 0.2-0.3 m thick, evenly spaced ±25 % (corridors >= 1 m, >= 1 m from start and goal); each
# opening 1.0-1.8 m wide, 0.5-2.5 m from its end of the wall; the first opening's end is
# random. No other obstacles.
#
# A condition selects one instance: condition c draws from
#     numpy.random.default_rng(numpy.random.SeedSequence([seed, c]))      (seed below)
# so `prtv-bench plan workspaces/hard/slalom.yaml --condition 3` is the same world
# everywhere. Exact draws and ranges: prtv_bench/workspace/families.py; docs/formats.md §1.
name: slalom
bounds: {x: [0, 20], y: [0, 20]}
start: [2, 10]
goal: [18, 10]
generate: {type: family, family: slalom, seed: 103}
