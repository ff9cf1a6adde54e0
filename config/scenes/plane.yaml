# One textured plane (coffee.png, 1.0 m x 0.667 m) in the world plane z = 0: the single-plane
# scene of the paper's simulations. The desired camera sits 80 cm in front of its centre.
background: [40, 40, 40]
pixels_per_metre: 600
texture_blur: 1.0
planes:
  - {texture: textures/coffee.png, width: 1.0, position: [0.0, 0.0, 0.0]}
