# The corner of corner.yaml with the sealed textures (kept out of all tuning; data/textures/LICENSES.md).
# A scene with relief: the edge of a box pointing at the camera, two textured walls meeting at 90 deg
# along the vertical line x = 0, z = 0, each turned 45 deg away. From the desired pose (0.8 m in front
# of the edge, optical axis along world +z) the depth runs from 0.8 m at the image's centre to ~1.9 m
# at its left and right edges of a 60 deg view (2.4 : 1), so one constant depth is wrong almost
# everywhere (hbvs_study --scene config/scenes/corner.yaml --depth 0.8 --interaction-depth ...).
background: [40, 40, 40]
pixels_per_metre: 500
texture_blur: 1.0
planes:
  - {texture: textures/rocket.jpg, width: 2.0, height: 2.0, position: [0.7071, 0.0, 0.7071], rpy_deg: [0, -45, 0]}
  - {texture: textures/camera.png,    width: 2.0, height: 2.0, position: [-0.7071, 0.0, 0.7071], rpy_deg: [0, 45, 0]}
