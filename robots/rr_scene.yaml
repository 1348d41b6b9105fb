# Scene of the paper's RR validation experiment: one point obstacle at x_obs = (0, 1.3) [m].
#
# wosmanip scene format (version 1), read by wosmanip.scene.load_scene:
#
#   name: <str, optional>          scene name (defaults to the file stem)
#   description: <str, optional>   free text
#   obstacles:                     list (may be empty) of entries, each a mapping with
#     - name: <str>                unique within the scene
#       type: sphere | box | capsule | cylinder
#       # size fields, by type (lengths in [m]):
#       #   sphere:   radius >= 0            (a point is a sphere of radius 0)
#       #   box:      half_extents: [hx, hy, hz] > 0, or size: [sx, sy, sz] > 0 (full sides)
#       #   capsule:  radius >= 0, length > 0 (full length of the axis segment, along local z)
#       #   cylinder: radius > 0, length > 0 (full height, along local z)
#       position: [x, y, z]          [m], in the world frame
#       orientation: [x, y, z, w]    unit quaternion (optional; identity by default; normalized)
#
# Unknown keys are errors, so that a misspelt field is not silently ignored.
name: rr_point_obstacle
description: Point obstacle of the RR validation experiment (paper, Table "RR Environment").
obstacles:
  - name: point
    type: sphere
    radius: 0.0
    position: [0.0, 1.3, 0.0]
