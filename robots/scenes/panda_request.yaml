# A joint-space motion-plan request for the Panda in table.yaml (moveit_msgs/MotionPlanRequest as
# YAML), read by wosmanip.scene.load_motion_request.
#
# Start: the hand points down 13 cm above the table top, front left (x 0.40, y 0.21 m); goal: the
# hand 10 cm above the table, front right (x 0.61, y -0.42 m). Both are free of the table (exact
# Coal clearances 0.101 m and 0.080 m with the fingers open 4 cm; 0.113 m and 0.090 m closed), but
# the straight joint-space line between them is not: the hand dips up to 8.2 cm into the table
# top, over about 20 % to 89 % of the way. A planner must go around.
#
# MoveIt start states list the fingers too; they are locked in wosmanip's Panda, so read the
# vectors with request.to_vectors(robot.planning_joints, ignore=robot.locked).
group_name: panda_arm
planner_id: RRTConnect
num_planning_attempts: 1
allowed_planning_time: 5.0
start_state:
  joint_state:
    header:
      frame_id: panda_link0
    name: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6,
           panda_joint7, panda_finger_joint1, panda_finger_joint2]
    position: [-0.98, 1.15, 1.42, -2.25, -0.88, 1.85, -0.31, 0.04, 0.04]
goal_constraints:
  - name: front_right
    joint_constraints:
      - {joint_name: panda_joint1, position: -0.45, tolerance_above: 0.001, tolerance_below: 0.001, weight: 1.0}
      - {joint_name: panda_joint2, position: 0.89, tolerance_above: 0.001, tolerance_below: 0.001, weight: 1.0}
      - {joint_name: panda_joint3, position: -0.28, tolerance_above: 0.001, tolerance_below: 0.001, weight: 1.0}
      - {joint_name: panda_joint4, position: -1.34, tolerance_above: 0.001, tolerance_below: 0.001, weight: 1.0}
      - {joint_name: panda_joint5, position: 0.61, tolerance_above: 0.001, tolerance_below: 0.001, weight: 1.0}
      - {joint_name: panda_joint6, position: 2.16, tolerance_above: 0.001, tolerance_below: 0.001, weight: 1.0}
      - {joint_name: panda_joint7, position: 0.11, tolerance_above: 0.001, tolerance_below: 0.001, weight: 1.0}
