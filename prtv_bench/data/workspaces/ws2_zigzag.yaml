# Workspace 2 of the paper (Sec. IV): one zigzag-shaped narrow passage between two large
# obstacles.
#
#   "Workspace 2 has one zigzag-shaped narrow passage between two large obstacles. This
#    tests PRT-V against long narrow passages. The width of the passage is 2 m."
#
# Only the description is published; this design matches it as follows.
# - Limits x, y in [0, 40] m, start (2, 1), goal (36, 38), as in the paper.
# - A wall band y in [10, 30] spans the whole width x in [0, 40]. A zigzag passage cuts it
#   into the two large obstacles: "west" (touching x = 0) and "east" (touching x = 40).
#   Together with the bounds they seal every other route, so the passage must be taken
#   (tests/workspace/test_shipped.py proves it with shapely).
# - Passage centreline, three straight legs (up-right, up-left, up-right):
#       (15.5, 10) -> (20, 16) -> (14, 24) -> (18.5, 30)
#   legs of 7.5 m, 10 m and 7.5 m (25 m in all: a long passage), directions (3, 4),
#   (-3, 4), (3, 4). Each wall is the centreline offset by 1 m, so the passage is 2 m wide
#   measured across every leg; corners are mitred (inner corner 106 deg), and the width
#   never drops below 2 m there either. Offsets of a (3, 4) line by 1 m shift it by 5 in
#   4x -+ 3y, so every vertex below is exact in decimal:
#       west wall: 4x - 3y = 27,  4x + 3y = 123,  4x - 3y = -21
#       east wall: 4x - 3y = 37,  4x + 3y = 133,  4x - 3y = -11
# - Sizes this calls for (eq. 5, alpha 0.5, L_max 2.5): in the passage d_min <= 1 m, so
#   L_des <= 0.87 m; below and above the band (10 m of open ground) L_des reaches 2.5 m.
name: ws2_zigzag
bounds: {x: [0, 40], y: [0, 40]}
start: [2, 1]
goal: [36, 38]
obstacles:
  # west obstacle: from the left bound to the west wall of the passage
  - type: polygon
    points: [[0, 10], [14.25, 10], [18.75, 16], [12.75, 24], [17.25, 30], [0, 30]]
  # east obstacle: from the east wall of the passage to the right bound
  - type: polygon
    points: [[16.75, 10], [40, 10], [40, 30], [19.75, 30], [15.25, 24], [21.25, 16]]
