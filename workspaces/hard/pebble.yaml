# Hard world "pebble": an open world whose only trouble is one small pebble right next to
# the start, under or beside the initial 1.25 m support triangle.
#
# The pebble: radius 0.1-0.25 m, centre 0.5-1.0 m from the start at a random bearing; it is
# the first and the smallest obstacle (drop it to get the pebble-free twin). Plus 3-6 far
# circles (radius 0.5-1.5 m), >= 3 m from the start, 1 m from the goal, 0.5 m from the
# pebble and each other.
#
# A condition selects one instance: condition c draws from
#     numpy.random.default_rng(numpy.random.SeedSequence([seed, c]))      (seed below)
# so `prtv-bench plan workspaces/hard/pebble.yaml --condition 3` is the same world
# everywhere. Exact draws and ranges: prtv_bench/workspace/families.py; docs/formats.md §1.
name: pebble
bounds: {x: [0, 20], y: [0, 20]}
start: [2, 10]
goal: [18, 10]
generate: {type: family, family: pebble, seed: 107}
