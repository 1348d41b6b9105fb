# Scene of the paper's RR validation experiment: one point obstacle at x_obs = (0, 1.3) [m].
#
# wosmanip scene format (version 1), read by wosmanip.scene.load_scene:
#
#   name: <str, optional>          scene name (defaults to the file stem)
#   description: <str, optional>   free text
#   obstacles:                     list (may be empty) of entries, each a mapping with
#     - name: <str>                unique within the scene
#       type: sphere | box | capsule | cylinder | cone | halfspace | mesh | points
#       # size fields, by type (lengths in [m], in the obstacle's own frame):
#       #   sphere:    radius >= 0            (a point is a sphere of radius 0)
#       #   box:       half_extents: [hx, hy, hz] > 0, or size: [sx, sy, sz] > 0 (full sides)
#       #   capsule:   radius >= 0, length > 0 (full length of the axis segment, along local z)
#       #   cylinder:  radius > 0, length > 0 (full height, along local z)
#       #   cone:      radius > 0 (base), length > 0 (full height, along local z; base disk at
#       #              z = -length/2, apex at z = +length/2)
#       #   halfspace: normal: [nx, ny, nz] (nonzero), offset: d (optional, 0): the points x with
#       #              n·x <= d are INSIDE the obstacle (e.g. a floor: normal [0, 0, 1])
#       #   mesh:      file: <STL/OBJ/DAE path, relative to this YAML file>,
#       #              scale: [sx, sy, sz] > 0 (optional, [1, 1, 1]),
#       #              convex: true | false (optional, false: measured as triangles; true: as the
#       #              solid convex hull of its vertices)
#       #   points:    file: <.npy (N x 3), .ply (ASCII or binary little-endian) or .pcd (ASCII or
#       #              binary) path, relative to this YAML file>, or points: [[x, y, z], ...];
#       #              point_radius: r >= 0 (optional, 0): the union of the balls B(p, r);
#       #              position optional (the identity: points in the world frame)
#       position: [x, y, z]          [m], in the world frame
#       orientation: [x, y, z, w]    unit quaternion (optional; identity by default; a norm within
#                                    0.01 of 1 is normalized, any other is an error)
#
# Unknown keys are errors, so that a misspelt field is not silently ignored. load_scene also reads
# MoveIt planning-scene YAML files (top-level `world` or `collision_objects`); see
# wosmanip/scene/moveit.py and robots/scenes/table_moveit.yaml.
name: rr_point_obstacle
description: Point obstacle of the RR validation experiment (paper, Table "RR Environment").
obstacles:
  - name: point
    type: sphere
    radius: 0.0
    position: [0.0, 1.3, 0.0]
