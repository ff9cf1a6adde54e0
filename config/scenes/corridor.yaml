# Corridor for the Pioneer (world z up, REP 103): 2 m wide, walls 1.2 m high, an L-shape.
# Leg A runs along +x from x = -1 to x = 11 between y = -1 and y = 1; at x in [9, 11] it turns
# left into leg B, which runs along +y up to y = 11 between x = 9 and x = 11. The robot starts
# at the origin facing +x. Walls are textured planes seen from inside (planes render both sides).
background: [30, 30, 30]
pixels_per_metre: 300
texture_blur: 1.0
planes:
  # leg A, right wall (y = -1), x in [-1, 11]
  - {texture: textures/brick.png, width: 12.0, height: 1.2, position: [5.0, -1.0, 0.6], rpy_deg: [-90, 0, 0], repeat: [10, 1]}
  # leg A, left wall (y = 1), x in [-1, 9]
  - {texture: textures/coffee.png, width: 10.0, height: 1.2, position: [4.0, 1.0, 0.6], rpy_deg: [-90, 0, 0], repeat: [8, 1]}
  # back wall behind the start (x = -1)
  - {texture: textures/gravel.png, width: 2.0, height: 1.2, position: [-1.0, 0.0, 0.6], rpy_deg: [-180, 90, 90], repeat: [2, 1]}
  # leg B, right wall (x = 11), y in [-1, 11]
  - {texture: textures/astronaut.png, width: 12.0, height: 1.2, position: [11.0, 5.0, 0.6], rpy_deg: [-180, -90, -90], repeat: [10, 1]}
  # leg B, left wall (x = 9), y in [1, 11]
  - {texture: textures/brick.png, width: 10.0, height: 1.2, position: [9.0, 6.0, 0.6], rpy_deg: [-180, -90, -90], repeat: [8, 1]}
  # leg B, end wall (y = 11)
  - {texture: textures/coffee.png, width: 2.0, height: 1.2, position: [10.0, 11.0, 0.6], rpy_deg: [-90, 0, 0], repeat: [2, 1]}
  # floor
  - {texture: textures/gravel.png, width: 12.0, height: 12.0, position: [5.0, 5.0, 0.0], repeat: [12, 12]}
# Scripted drives through the corridor, for the visual-path demo, study and tests: where the base
# starts, [x, y, yaw_deg], then [length m, curvature 1/m] stretches (positive curvature: turning left).
paths:
  full: {origin: [0.0, 0.0, 0.0], segments: [[9.0, 0.0], [1.5707963267948966, 1.0], [8.0, 0.0]]}  # the whole L
  turn: {origin: [5.0, 0.0, 0.0], segments: [[4.0, 0.0], [1.5707963267948966, 1.0], [3.0, 0.0]]}  # its turn
  back: {origin: [10.0, 10.0, -90.0], segments: [[9.0, 0.0], [1.5707963267948966, -1.0], [9.0, 0.0]]}  # the L the other way, from leg B's end
