# Visual-path navigation (paper, V-C) in the simulated corridor: hbvs_servo settings shared by
# launch/visual_path_demo.launch and the visual_path rostest, loaded after config/servo.yaml.
robot: pioneer
feature: hog             # the paper's choice for navigation: invariant to global illumination
forward_speed: 0.3       # [m/s], fixed; the recording speed
depth: 2.0               # corridor depth scale [m] of eq. (22)
blur_sigma: 2.0          # [px] at 320x240
gain: 5.0
mu: 0.1
max_angular: 1.0         # [rad/s]
keyframe_switch_ratio: 0.9
keyframe_min_frames: 3
keyframe_max_frames: 10  # key-frames at 1.5 Hz come every 6.7 frames at 10 Hz
keyframe_end_frames: 3
keyframe_lookahead: 1.0
keyframe_decision_cells: 0.75
keyframe_feedforward: true
keyframe_compensate_forward: true
