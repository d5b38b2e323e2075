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
          dimensions: [0.02, 0.4, 0.3]
      primitive_poses:
        - position: [0.9, 0.1, 0.12]
          orientation: [0, 0, -0.149438, 0.988771]
    - id: post
      primitives:
        - type: cylinder
          dimensions: [0.45, 0.035]
      primitive_poses:
        - position: [0.3, -0.55, 0.18]
          orientation: [0, 0, 0.0, 1.0]
