# A pose-goal motion-plan request for the Panda in MotionBenchMaker's bookshelf_small scene 1
# (robots/mbm/panda/bookshelf_small/scene0001.yaml), read by wosmanip.scene.load_motion_request.
#
# Start: the start state of request0001.yaml. Goal: the pose of panda_hand_tcp at the goal
# configuration of request0001.yaml, by forward kinematics (a grasp inside a shelf, 8.6 mm from
# a board): a position constraint (a sphere of radius 0.1 mm) and an orientation constraint
# (1 mrad per axis, rotation vector) on the same link. `wosmanip plan --request` solves it by IK
# into a goal set of collision-free configurations and plans to one of them.
group_name: panda_arm
allowed_planning_time: 60
start_state:
  joint_state:
    name: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6,
           panda_joint7, panda_finger_joint1, panda_finger_joint2]
    position: [0, -0.785, 0, -2.356, 0, 1.571, 0.785, 0.04, 0.04]
goal_constraints:
  - position_constraints:
      - header: {frame_id: panda_link0}
        link_name: panda_hand_tcp
        target_point_offset: {x: 0, y: 0, z: 0}
        constraint_region:
          primitives: [{type: 2, dimensions: [0.0001]}]
          primitive_poses:
            - position: {x: 0.15064759934559546, y: -0.6568770367137783, z: 0.3507471897422945}
              orientation: {x: 0, y: 0, z: 0, w: 1}
        weight: 1.0
    orientation_constraints:
      - header: {frame_id: panda_link0}
        link_name: panda_hand_tcp
        orientation: {x: 0.36756970088993257, y: 0.6016191101365134, z: -0.36999666779490287,
                      w: 0.6050201873713831}
        absolute_x_axis_tolerance: 0.001
        absolute_y_axis_tolerance: 0.001
        absolute_z_axis_tolerance: 0.001
        parameterization: 1
        weight: 1.0
