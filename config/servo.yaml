# hbvs_servo: the parameters a user sets (private, ~name), each with its unit and range. hbvs_servo has
# no defaults in code: this file and the measured defaults in config/tuning/ (loaded beside it by every
# launch file) hold every key, and a key missing from them stops the node with a message naming it.
# Units: m, s, rad.
feature: intensity       # a feature of the registry: intensity | hs_synth | hs | hog | photometric (hbvs_study --list-methods)
grid_rows: 6             # cells along the height (paper: 6 x 6)
grid_cols: 6
blur_sigma: 6.0          # Gaussian pre-smoothing [px] before the central-difference derivatives (6 px suits 640x480)
law: hbvs                # hbvs: the parameters as set here; paper: the paper's literal law for reproductions
                         # (disjoint cells, HSV's hue, e = rho, the current image's matrix, mu fixed, no trust region, no near switch)
depth: 0.8               # constant scene depth Z of eq. (22) [m]  (dynamic_reconfigure)
interaction_depth: constant  # the depth in the interaction matrix: constant (`depth` everywhere, the paper's);
                         # desired (the registered depth image taken with the desired image, per pixel) or
                         # current (every frame's): both subscribe to depth/image_raw + depth/camera_info (an
                         # RGB-D camera's registered depth, 32FC1 [m] or 16UC1 [mm]); positioning mode only
gain: 5.0                # lambda of eq. (15) [1/s]                (dynamic_reconfigure)
mu: 0.1                  # Levenberg-Marquardt damping of eq. (15) (paper: 1e-3; 0.1 widens the convergence domain) (dynamic_reconfigure)
max_linear: 0.1          # saturation of the camera twist's linear part [m/s]
max_angular: 0.3         # ... and angular part [rad/s]
max_linear_acceleration: 0.0   # the command's linear part changes by at most this [m/s^2], from the images' stamps (0: no limit)
max_angular_acceleration: 0.0  # ... and its angular part [rad/s^2] (0: no limit). A zero command (stop, fault, verdict) is immediate
ramp_time: 0.0           # after a start or any zero command the command ramps in smoothly over this time [s] (0: no ramp)
robot: gantry            # gantry: 6-DoF camera twist; pioneer: angular.z from the camera's rotation about its y axis
output_frame: ""         # gantry: "" publishes the camera twist; a frame name (e.g. base_link) expresses it there via tf2
base_frame: base_link    # pioneer: the robot's base frame (tf2 camera -> base)
forward_speed: 0.2       # pioneer: constant linear.x while servoing [m/s]
image_timeout: 1.0       # watchdog: no image for this long -> zero twist, fault [s]
# The verdict (docs/method.md "The verdict"): converged when the twist has settled and, in every one of the
# last verdict_frames frames, the witness (a direct alignment of the image to the desired one) puts the
# camera within the tolerance; stalled when it puts it beyond in every one; at_goal (within delta) between.
tolerance_linear: 0.001   # the goal's tolerance on translation [m] (0, 1]
tolerance_angular: 0.00175 # ... and on rotation [rad] (0.1 deg) (0, pi]
hold: true                # after converged / at_goal, a view that leaves the goal is servoed back (false: left_goal, zero twist)
autostart: false         # start servoing without a ~start call
desired_image: ""        # a file to load the desired image from at start ("" : none)
keyframes: ""            # keyframes.yaml written by scripts/hbvs_keyframes.py ("" : no path mode at start)
