# A MoveIt planning scene as a ROS message dump writes it: primitive types as
# SolidPrimitive numbers (1 box, 3 cylinder) and a mesh obstacle (a 10 cm
# cube of shape_msgs/Mesh vertices and triangles) at a pose.
world:
  collision_objects:
    - id: table
      primitives:
        - type: 1
          dimensions: [0.8, 1.2, 0.04]
      primitive_poses:
        - position: [0.5, 0, -0.02]
    - id: post
      primitives:
        - type: 3
          dimensions: [0.4, 0.03]
      primitive_poses:
        - position: {x: 0.3, y: -0.4, z: 0.2}
    - id: crate
      meshes:
        - vertices:
            - {x: -0.05, y: -0.05, z: -0.05}
            - {x: 0.05, y: -0.05, z: -0.05}
            - {x: -0.05, y: 0.05, z: -0.05}
            - {x: 0.05, y: 0.05, z: -0.05}
            - {x: -0.05, y: -0.05, z: 0.05}
            - {x: 0.05, y: -0.05, z: 0.05}
            - {x: -0.05, y: 0.05, z: 0.05}
            - {x: 0.05, y: 0.05, z: 0.05}
          triangles:
            - vertex_indices: [0, 2, 6]
            - vertex_indices: [0, 6, 4]
            - vertex_indices: [1, 5, 7]
            - vertex_indices: [1, 7, 3]
            - vertex_indices: [0, 4, 5]
            - vertex_indices: [0, 5, 1]
            - vertex_indices: [2, 3, 7]
            - vertex_indices: [2, 7, 6]
            - vertex_indices: [0, 1, 3]
            - vertex_indices: [0, 3, 2]
            - vertex_indices: [4, 6, 7]
            - vertex_indices: [4, 7, 5]
      mesh_poses:
        - position: [0.45, 0.3, 0.05]
          orientation: [0, 0, 0, 1]
