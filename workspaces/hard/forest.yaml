# Hard world "forest": dense random circles everywhere, the gaps between neighbours mostly
# 0.5-1.5 m: many narrow ways, none forced.
#
# Circles of radius 0.2-0.8 m by dart throwing close to saturation (about 130 on 20 x 20 m),
# each at least 0.5 m from every other circle and from the bounds edges and 1 m clear of the
# start and the goal, so free space at least 0.5 m wide always joins them.
#
# A condition selects one instance: condition c draws from
#     numpy.random.default_rng(numpy.random.SeedSequence([seed, c]))      (seed below)
# so `prtv-bench plan workspaces/hard/forest.yaml --condition 3` is the same world
# everywhere. Exact draws and ranges: prtv_bench/workspace/families.py; docs/formats.md §1.
name: forest
bounds: {x: [0, 20], y: [0, 20]}
start: [2, 10]
goal: [18, 10]
generate: {type: family, family: forest, seed: 105}
