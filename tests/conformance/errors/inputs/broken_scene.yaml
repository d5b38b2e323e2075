# A scene file for fail_scene_file_error.natmo: the flow sequence of the
# first object's position is never closed, so it is not YAML.
world:
  collision_objects:
    - id: crate
      primitives:
        - type: box
          dimensions: [0.2, 0.2, 0.2]
      primitive_poses:
        - position: [0.5, 0.0, 0.1
          orientation: [0, 0, 0, 1]
