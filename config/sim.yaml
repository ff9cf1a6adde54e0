# hbvs_sim defaults (all private parameters, ~name). Units: m, rad/s, deg where named *_deg.
robot: gantry            # gantry: cmd_vel is the camera twist (optical frame); pioneer: base twist (linear.x, angular.z)
width: 640               # image size [px]
height: 480
hfov_deg: 60.0           # horizontal field of view; fx = fy = width / (2 tan(hfov/2)), principal point at the centre
rate: 30.0               # frames per second (simulated time in lockstep) [Hz]
lockstep: true           # publish /clock and advance time one frame per cmd_vel reply (deterministic); needs /use_sim_time
lockstep_timeout: 1.0    # wall time to wait for the reply to a frame before applying zero twist [s]
cmd_timeout: 0.5         # real-time mode: commands older than this are treated as zero [s]
latency_frames: 0        # the robot applies a command this many frames after the image it answers (exposure,
                         # transfer, driver, controller) [0, 30]; 0: over the next frame
velocity_time_constant: 0.0  # ... and its velocity follows the command as a first-order lag of this time constant [s] (0: at once)
encoding: bgr8           # bgr8 | mono8
world_frame: world
base_frame: base_link
camera_frame: camera_optical
initial_pose: [0.0, 0.0, -0.8, 0.0, 0.0, 0.0]    # gantry camera pose in world: x y z [m], rx ry rz [deg] (R = Rx Ry Rz)
# reference_pose: same format, for ~pose_error (default: initial_pose)
initial_base: [0.0, 0.0, 0.0]                    # pioneer: x y [m], yaw [deg]
camera_mount: [0.1, 0.3]                         # pioneer: camera ahead of / above base_link [m], looking forward
max_linear: 0.0          # velocity limits of the simulated robot [m/s], 0: none
max_angular: 0.0         # [rad/s], 0: none
illumination: 1.0        # global illumination gain
illumination_ramp: 0.0   # its change per second [1/s]
noise_sigma: 0.0         # additive Gaussian noise [gray levels]
depth_noise: 0.0         # depth/image_raw (published while subscribed, 32FC1 [m], NaN: no reading): Gaussian noise of
                         # sigma depth_noise Z^2 [m] (a structured-light camera: about 0.003) [0, 1]
depth_holes: 0.0         # ... and the fraction of its 8x8-pixel blocks without a reading [0, 1]
occluder: false          # a box crossing the view, like a pedestrian
occluder_speed: 0.1      # [image widths / s]
seed: 1                  # noise seed
