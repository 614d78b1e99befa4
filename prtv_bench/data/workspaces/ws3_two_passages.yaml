# Workspace 3 of the paper (Sec. IV): two separate narrow passages.
#
#   "Workspace 3 has two separate narrow passages. With this environment, we can test if
#    PRT-V can handle repeated size changes. Both passages are 1 m wide. They are 20 m
#    away from each other in the x-direction and 10 m away in the y-direction."
#
# Only the description is published; this design matches it as follows.
# - Limits x, y in [0, 40] m, start (2, 1), goal (36, 38), as in the paper.
# - Two walls, each 2 m thick, span the whole width x in [0, 40]:
#       lower wall y in [14, 16] with a 1 m gap x in [9.5, 10.5]   -> passage 1 at (10, 15)
#       upper wall y in [24, 26] with a 1 m gap x in [29.5, 30.5]  -> passage 2 at (30, 25)
#   The passages are 1 m wide and 2 m long, and their centres are 20 m apart in x and
#   10 m apart in y. Each wall with the bounds seals everything but its gap, so both
#   passages must be taken, one after the other (tests/workspace/test_shipped.py proves
#   it with shapely).
# - Sizes this calls for (eq. 5, alpha 0.5, L_max 2.5): in a passage d_min <= 0.5 m, so
#   L_des <= 0.43 m; between the walls (8 m) and outside them the robot grows again, up to
#   2.5 m: two shrink-grow cycles ("repeated size changes").
name: ws3_two_passages
bounds: {x: [0, 40], y: [0, 40]}
start: [2, 1]
goal: [36, 38]
obstacles:
  # lower wall, left and right of passage 1
  - {type: rectangle, min: [0, 14], max: [9.5, 16]}
  - {type: rectangle, min: [10.5, 14], max: [40, 16]}
  # upper wall, left and right of passage 2
  - {type: rectangle, min: [0, 24], max: [29.5, 26]}
  - {type: rectangle, min: [30.5, 24], max: [40, 26]}
