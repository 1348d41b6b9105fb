# A shelf in front of the Panda (wosmanip scene format, see robots/rr_scene.yaml).
#
# The Panda stands at the world origin, facing +x. The shelf is 80 cm wide (inner y from -0.4 to
# 0.4 m), 30 cm deep (x from 0.6 to 0.9 m) and 92 cm high, open towards the robot: two vertical side
# boards, a back board, and four horizontal boards (bottom, two shelves, top) 2 cm thick, with
# compartments about 28 cm high.
name: panda_shelf
description: Open shelf (0.84 x 0.3 x 0.92 m, three compartments) 0.6-0.9 m in front of the Panda.
obstacles:
  - {name: side_left, type: box, size: [0.3, 0.02, 0.92], position: [0.75, 0.41, 0.46]}
  - {name: side_right, type: box, size: [0.3, 0.02, 0.92], position: [0.75, -0.41, 0.46]}
  - {name: back, type: box, size: [0.02, 0.84, 0.92], position: [0.91, 0.0, 0.46]}
  - {name: board_bottom, type: box, size: [0.3, 0.8, 0.02], position: [0.75, 0.0, 0.01]}
  - {name: board_lower, type: box, size: [0.3, 0.8, 0.02], position: [0.75, 0.0, 0.31]}
  - {name: board_upper, type: box, size: [0.3, 0.8, 0.02], position: [0.75, 0.0, 0.61]}
  - {name: board_top, type: box, size: [0.3, 0.8, 0.02], position: [0.75, 0.0, 0.91]}
