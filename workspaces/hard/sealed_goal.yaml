# Hard world "sealed_goal": the goal is walled in by a closed ring, so NO path exists; a
# planner should give up (or be told it is unreachable) rather than search to its limit.
#
# The ring: 6-9 straight walls 0.2-0.4 m thick through vertices 1.5-2.5 m from a centre
# within ±0.3 m of the goal (3-5 m across), no gap; every wall >= 1 m from the goal. The
# start side is open: no other obstacles.
#
# A condition selects one instance: condition c draws from
#     numpy.random.default_rng(numpy.random.SeedSequence([seed, c]))      (seed below)
# so `prtv-bench plan workspaces/hard/sealed_goal.yaml --condition 3` is the same world
# everywhere. Exact draws and ranges: prtv_bench/workspace/families.py; docs/formats.md §1.
name: sealed_goal
bounds: {x: [0, 20], y: [0, 20]}
start: [2, 10]
goal: [16, 10]         # >= 3.3 m from the edges: every ring fits
generate: {type: family, family: sealed_goal, seed: 108}
