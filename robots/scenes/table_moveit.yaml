# The table top of table.yaml as a MoveIt planning scene (moveit_msgs/PlanningScene as YAML, the
# layout `ros2 topic echo /monitored_planning_scene` prints), read by wosmanip.scene.load_scene
# (or load_moveit_scene).
#
# The object pose places the table; its one primitive sits at the object's origin. The primitive
# type is the shape_msgs/SolidPrimitive code 1 (BOX; the name BOX is accepted too) and its
# dimensions are the full sides [x, y, z] in m. Quaternions are x, y, z, w.
name: panda_table_moveit
robot_model_name: panda
robot_state:
  joint_state:
    name: []
    position: []
  attached_collision_objects: []
  is_diff: true
world:
  collision_objects:
    - header:
        frame_id: panda_link0
      id: table_top
      pose:
        position: {x: 0.6, y: 0.0, z: -0.02}
        orientation: {x: 0.0, y: 0.0, z: 0.0, w: 1.0}
      primitives:
        - type: 1
          dimensions: [0.6, 1.2, 0.04]
      primitive_poses:
        - position: {x: 0.0, y: 0.0, z: 0.0}
          orientation: {x: 0.0, y: 0.0, z: 0.0, w: 1.0}
      meshes: []
      mesh_poses: []
      planes: []
      plane_poses: []
      subframe_names: []
      subframe_poses: []
      operation: 0
  octomap:
    header:
      frame_id: ''
    origin:
      position: {x: 0.0, y: 0.0, z: 0.0}
      orientation: {x: 0.0, y: 0.0, z: 0.0, w: 1.0}
    octomap:
      binary: false
      id: ''
      resolution: 0.0
      data: []
is_diff: true
