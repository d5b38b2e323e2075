# natmo's own test scene in MoveIt planning-scene format.
name: mini
robot_model_name: panda
world:
  collision_objects:
    - id: table
      primitives:
        - type: box
          dimensions: [0.8, 1.2, 0.04]
      primitive_poses:
        - position: [0.55, 0.0, -0.05]
          orientation: [0, 0, 0.0, 1.0]
    - id: board
      primitives:
        - type: box
          dimensions: [0.25, 0.25, 0.02]
      primitive_poses:
        - position: [0.55, 0.3, 0.35]
          orientation: [0, 0, 0.247404, 0.968912]
    - id: post
      primitives:
        - type: cylinder
          dimensions: [0.3, 0.04]
      primitive_poses:
        - position: [0.6, -0.2, 0.1]
          orientation: [0, 0, 0.0, 1.0]
