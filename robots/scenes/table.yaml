# A table top in front of the Panda (wosmanip scene format, see robots/rr_scene.yaml).
#
# The Panda stands at the world origin (its panda_link0 frame), facing +x, with its base plate at
# z = 0. The table top is 60 cm deep (x from 0.3 to 0.9 m), 1.2 m wide (y from -0.6 to 0.6 m) and
# 4 cm thick, its upper surface flush with the robot's base at z = 0.
name: panda_table
description: Table top (0.6 x 1.2 x 0.04 m) 0.3-0.9 m in front of the Panda, upper surface at z = 0.
obstacles:
  - name: table_top
    type: box
    size: [0.6, 1.2, 0.04]
    position: [0.6, 0.0, -0.02]
