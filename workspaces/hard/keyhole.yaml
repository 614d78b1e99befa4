# Hard world "keyhole": one wall across the whole world between start and goal with a
# single gap of 0.35-0.7 m, barely wider than the robot's smallest support triangle needs.
#
# The wall is perpendicular to the start->goal direction (here x), within ±1 m of the
# middle, 0.2-0.3 m thick; the gap at a random position across (>= 0.5 m of wall on either
# side). Plus 3-6 circles (radius 0.3-1.0 m), 0.5 m from the wall and each other, 1.5 m from
# the gap's centre and 1 m from start and goal.
#
# A condition selects one instance: condition c draws from
#     numpy.random.default_rng(numpy.random.SeedSequence([seed, c]))      (seed below)
# so `prtv-bench plan workspaces/hard/keyhole.yaml --condition 3` is the same world
# everywhere. Exact draws and ranges: prtv_bench/workspace/families.py; docs/formats.md §1.
name: keyhole
bounds: {x: [0, 20], y: [0, 20]}
start: [2, 10]
goal: [18, 10]
generate: {type: family, family: keyhole, seed: 106}
