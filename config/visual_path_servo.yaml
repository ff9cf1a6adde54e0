# Visual-path navigation (paper, V-C) in the simulated corridor: hbvs_servo settings shared by
# launch/visual_path_demo.launch, launch/visual_path_replay.launch and the visual_path rostest,
# loaded after config/servo.yaml (whose keyframe_* defaults are the ones used here).
robot: pioneer
feature: hog             # the paper's choice for navigation: invariant to global illumination
forward_speed: 0.3       # [m/s], fixed; the recording speed
depth: 2.0               # corridor depth scale [m] of eq. (22)
blur_sigma: 2.0          # [px] at 320x240
blur_scale: 1.0          # hog's 4/3 (config/servo.yaml) doubles the yaw jitter on the straight legs of the
                         # 30 Hz replay (gtest PathFollower.OpenLoopReplay...: 0.144 rad/s against < 0.1)
cell_overlap: 0.0        # the paper's disjoint cells: the path results were measured with them (docs/results.md)
robust: none             # no cell weights (hog's own, Huber's far from a positioning goal, are not a path's)
max_angular: 1.0         # [rad/s]
