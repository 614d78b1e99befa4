# Hard world "pocket_start": the start sits inside a walled rectangular pocket whose only
# exit is one narrow gap; a planner must find the gap before anything else.
#
# Pocket: 2.2-3.4 m across inside (random size and rotation), walls 0.15-0.25 m thick, the
# start at least 1 m from every inner wall face, one exit of width uniform in 0.5-0.9 m on a
# random side at a random position. Outside: 4-8 circles (radius 0.3-1.0 m) 1 m clear of the
# pocket, the start and the goal, 0.5 m from each other. Start and goal are always joined by
# free space at least 0.35 m wide (the exit is the narrowest part).
#
# A condition selects one instance: condition c draws from
#     numpy.random.default_rng(numpy.random.SeedSequence([seed, c]))      (seed below)
# so `prtv-bench plan workspaces/hard/pocket_start.yaml --condition 3` is the same world
# everywhere. Exact draws and ranges: prtv_bench/workspace/families.py; docs/formats.md §1.
name: pocket_start
bounds: {x: [0, 20], y: [0, 20]}
start: [4.5, 10]       # >= 4.4 m from the edges: every pocket fits with 0.6 m to spare
goal: [18, 10]
generate: {type: family, family: pocket_start, seed: 101}
