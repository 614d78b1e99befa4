# Workspace 1 of the paper (Sec. IV): forty random circular obstacles.
#
#   "Workspace 1 contains forty randomly generated circular obstacles. [...] The obstacle
#    centers are distributed throughout positions (0 m, 15 m) to (40 m, 25 m), and the
#    radii are distributed from 0.8 m to 2 m."
#
# The limits, start and goal are those of all three workspaces of the paper. A "condition"
# is one world of this generator: condition c draws its circles from
#     numpy.random.default_rng(numpy.random.SeedSequence([seed, c]))      (seed below)
# so `prtv-bench plan ws1_random_circles.yaml --condition 7` is the same world everywhere.
# Table I uses conditions 0..19. Circles are uniform in the given ranges; one that would
# come within keep_out (1 m) of the start or the goal is re-drawn. Here no circle can come
# near them (the centre band y 15..25 is far from y 1 and y 38), so this never triggers
# and the circles are exactly uniform, as in the paper. Circles may overlap; whether a
# condition leaves a way through is not forced ("difficult conditions may appear").
name: ws1_random_circles
bounds: {x: [0, 40], y: [0, 40]}
start: [2, 1]
goal: [36, 38]
obstacles: []
generate:
  - {type: random_circles, count: 40, center_x: [0, 40], center_y: [15, 25],
     radius: [0.8, 2.0], seed: 0, keep_out: 1.0}
