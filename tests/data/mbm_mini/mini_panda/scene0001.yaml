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
          dimensions: [0.3, 0.02, 0.35]
      primitive_poses:
        - position: [0.5, -0.45, 0.15]
          orientation: [0, 0, 0.099833, 0.995004]
    - id: post
      primitives:
        - type: cylinder
          dimensions: [0.5, 0.03]
      primitive_poses:
        - position: [0.45, 0.42, 0.2]
          orientation: [0, 0, 0.0, 1.0]
