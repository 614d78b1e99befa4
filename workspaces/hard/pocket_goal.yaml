# Hard world "pocket_goal": the goal sits inside a walled rectangular pocket whose only
# entrance is one narrow gap; a planner must find the gap at the very end.
#
# Pocket: 2.2-3.4 m across inside (random size and rotation), walls 0.15-0.25 m thick, the
# goal at least 1 m from every inner wall face, one entrance of width uniform in 0.5-0.9 m
# on a random side at a random position. Outside: 4-8 circles (radius 0.3-1.0 m) 1 m clear
# of the pocket, the start and the goal, 0.5 m from each other. Start and goal are always
# joined by free space at least 0.35 m wide (the entrance is the narrowest part).
#
# A condition selects one instance: condition c draws from
#     numpy.random.default_rng(numpy.random.SeedSequence([seed, c]))      (seed below)
# so `prtv-bench plan workspaces/hard/pocket_goal.yaml --condition 3` is the same world
# everywhere. Exact draws and ranges: prtv_bench/workspace/families.py; docs/formats.md §1.
name: pocket_goal
bounds: {x: [0, 20], y: [0, 20]}
start: [2, 10]
goal: [15.5, 10]       # >= 4.4 m from the edges: every pocket fits with 0.6 m to spare
generate: {type: family, family: pocket_goal, seed: 102}
