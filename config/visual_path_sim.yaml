# Visual-path navigation (paper, V-C) in the simulated corridor: hbvs_sim settings shared by
# launch/visual_path_demo.launch and the visual_path rostest, loaded after config/sim.yaml.
robot: pioneer
width: 320
height: 240
encoding: mono8          # what a HOG follower needs; colour is not used
rate: 10.0               # [Hz], lockstep
occluder_speed: 0.15     # [image widths / s] when the occluder is switched on
