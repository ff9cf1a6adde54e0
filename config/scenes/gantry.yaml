# Gantry positioning scene: a textured wall of 3 x 3 tiles (3 m x 3 m) in the world plane z = 0.
# The camera's desired pose is 80 cm in front of its centre, optical axis along world +z
# (world frame = scene frame). Textures are relative to the package's data/ folder.
background: [40, 40, 40]
pixels_per_metre: 600     # texture resampling [texels/m]; a 640x480, 60 deg camera samples ~690 px/m at 0.8 m
texture_blur: 1.0         # [texels], smooths bilinear kinks (see hbvs::makePlane)
planes:
  - {texture: textures/chelsea.png,   width: 1.0, height: 1.0, position: [0.0, 0.0, 0.0]}
  - {texture: textures/coffee.png,    width: 1.0, height: 1.0, position: [-1.0, 0.0, 0.0]}
  - {texture: textures/hubble_deep_field.jpg, width: 1.0, height: 1.0, position: [1.0, 0.0, 0.0]}
  - {texture: textures/astronaut.png, width: 1.0, height: 1.0, position: [0.0, -1.0, 0.0]}
  - {texture: textures/retina.jpg,    width: 1.0, height: 1.0, position: [0.0, 1.0, 0.0]}
  - {texture: textures/coffee.png,    width: 1.0, height: 1.0, position: [-1.0, -1.0, 0.0], rpy_deg: [0, 0, 90]}
  - {texture: textures/hubble_deep_field.jpg, width: 1.0, height: 1.0, position: [1.0, 1.0, 0.0], rpy_deg: [0, 0, 90]}
  - {texture: textures/astronaut.png, width: 1.0, height: 1.0, position: [1.0, -1.0, 0.0], rpy_deg: [0, 0, 90]}
  - {texture: textures/chelsea.png,   width: 1.0, height: 1.0, position: [-1.0, 1.0, 0.0], rpy_deg: [0, 0, -90]}
