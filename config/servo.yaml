# hbvs_servo parameters (private, ~name): the one source of their defaults. hbvs_servo has no
# defaults in code; a key missing here (or in a file loaded over it) stops it with a message naming it.
# Units: m, s, rad.
feature: intensity       # a feature of the registry: intensity | hs_synth | hs | hog | photometric (hbvs_study --list-methods)
bins: 0                  # bins per histogram axis; 0: the paper's (32 intensity/hs_synth, 8x8 hs, 10 hog)
grid_rows: 6             # cells along the height (paper: 6 x 6)
grid_cols: 6
cell_overlap: -1.0       # each cell grows by this fraction of its size on every side [0, 0.5] (0: the paper's
                         # disjoint cells); -1: the feature's (0.5 intensity, hs, hog; 0.25 hs_synth; docs/results.md)
blur_sigma: 6.0          # Gaussian pre-smoothing [px] before the central-difference derivatives (6 px suits 640x480)
blur_scale: -1           # the feature smooths with blur_sigma x this; -1: the feature's (4/3 for hog, whose gradients
                         # of an 8-bit image want more smoothing; 1 for the others); or (0, 4]
relight: -1              # below this light gain (the ratio of the images' means) compare with the desired image
                         # under the current light (scaled by the gain, rounded like the current image); 0: off;
                         # -1: the feature's (1/3 for hog, whose dim 8-bit gradients are the rounding's, and for
                         # hs_synth; off for the others); or [0, 1]
pyramid_level: -1        # work on the image reduced 2^level times, intrinsics scaled, the rest of the blur there
                         # (-1: the deepest level leaving >= 1 px of blur, 160x120 for 640x480 at 6 px; 0: full
                         # resolution; 1-4; needs blur_sigma^2 >= (4^level - 1) / 3). -1 is 10-20x faster at
                         # 640x480 with the study's basin within noise (docs/results.md)
parallel_cells: false    # histogram cells on all cores (the same twist to the last bit; one thread: no allocation)
interaction_matrix: current  # histograms: current (the paper's: the derivative at the current image) | esm (the mean
                         # of the current and the desired images' derivatives of sqrt(p)) | desired_bins (per-bin
                         # residuals sqrt(p) - sqrt(p*) with the desired image's matrix: settles fast and precisely
                         # near the goal, smaller basin far from it; docs/results.md)
hellinger: true          # error of a cell: smoothed Hellinger distance sqrt(rho + eps^2) - eps (true) or Matusita rho, eq. (9) (false)
hellinger_epsilon: 0.002 # eps of the smoothed Hellinger distance
hs_saturation_low: 0.05  # hs, hs_synth: hue is weighted by a smoothstep of saturation, 0 below this ...
hs_saturation_high: 0.2  # ... 1 above this
hs_synth_hue_origin: 0.0 # hs_synth: where the hue circle is cut for (H + S) / 2 [deg]; 0: the paper's (HSV's
                         # origin); -1: the desired image's least populated hue (scene-dependent: docs/results.md)
stall_regrid: -1         # after a stall, go on once with a grid one cell finer each way (6x6 -> 7x7) before reporting
                         # it: 1 on, 0 off, -1 the feature's (on for intensity, hog and hs_synth, whose costs have false minima near the goal)
refine_rows: -1          # coarse to fine: once the rule's step says the goal, go on once with a grid of
refine_cols: -1          # refine_rows x refine_cols cells, whose finer cells tell the goal more precisely; 0: off;
                         # -1: the feature's (10 x 10 for hs_synth, hs and hog; off for intensity: docs/results.md)
refine_light: -1         # ... and only while the current image's light is within this of the desired image's (the
                         # ratio of their means, |gain - 1|), [0, 10]; -1: the feature's (any light, 1, for hs_synth,
                         # hs and hog; 0.02: the desired image's own light only)
hs_dark: 0.2             # hs: pixel weights fade out below this x the image's mean value (1 above 3x); 0: the paper's
                         # (0.2 with hs_achromatic, the dark pixels then colourless mass: docs/results.md)
hs_achromatic: true      # hs: a cell's colourless pixels (each pixel's 1 - saturation weight) are one more bin, so
                         # the share of colour in a cell counts (true); false: the paper's, normalised over the
                         # saturated pixels (docs/method.md)
hs_synth_dark: 0.2       # hs_synth: hue and saturation fade out below this x the image's mean value (1 above 3x);
                         # 0: the paper's (H + S) / 2 (0.2: settles near the goal instead of wandering: docs/results.md)
hs_synth_hue_fade: 30.0  # hs_synth: the hue term fades to 0 over this many degrees before the cut, so (H + S) / 2 does
                         # not jump there [deg]; 0: the paper's jump
robust: auto             # robust weights of the cells (an M-estimator, histogram features): none (the paper's), tukey
                         # (cells far above what the others' motion explains get weight 0: an occluder), huber (softer),
                         # auto: the feature's (tukey near the goal for hs_synth, huber far from it for hog, none for
                         # intensity and hs); docs/method.md
robust_c: -1             # the M-estimator's constant in robust scales (-1: the estimator's usual, 4.685 Tukey's, 1.345 Huber's)
robust_engage: -1       # the weights apply once the weighted cost is below this x the first frame's (1: from the start,
                         # as an occluder needs; -1: the feature's, 1e-3 for hs_synth)
robust_release: -1       # ... and stop once it is below this x the first frame's, and after a stall's regrid (0: never,
                         # as an occluder needs; -1: the feature's with robust auto, 0.01 for hog, else 0)
hog_min_gradient: 0.05   # hog: ignore pixels with |grad I| below max(this [gray levels/px], ...
hog_relative_gradient: 0.1 # ... this x the image's mean |grad I|)
law: hbvs                # hbvs: the parameters as set here; paper: the paper's literal law for reproductions
                         # (disjoint cells, HSV's hue, e = rho, the current image's matrix, mu fixed, no trust region, no near switch)
depth: 0.8               # constant scene depth Z of eq. (22) [m]  (dynamic_reconfigure)
gain: 5.0                # lambda of eq. (15) [1/s]                (dynamic_reconfigure)
mu: 0.1                  # Levenberg-Marquardt damping of eq. (15) (paper: 1e-3; 0.1 widens the convergence domain) (dynamic_reconfigure)
damping: adaptive        # fixed: mu stays as set (the paper's law); adaptive (default): once the residual is below
                         # damping_engage x its first value, mu follows the cost reached at the next frame
                         # (x mu_decrease when it fell, x mu_increase when it rose, within [mu_min, mu]);
                         # near the goal the weak directions of H then get Gauss-Newton steps
damping_engage: 0.01     # (0, 1]; 1: adapt from the start (then within [mu_min, mu_max])
damping_rise: false      # once engaged, a frame whose cost rose may raise mu above `mu` up to mu_max (true), or not;
                         # true calms hog under dim light but lets noisy runs settle where the rule cannot tell the goal
                         # (docs/results.md "the damping's rise near the goal")
near_switch: 0.001       # [0, 1]: once the cost is below this x its first value, the twist comes from the per-bin
                         # residual with the desired image's matrix (settles near the goal instead of jittering,
                         # leaves the false minima of the cell cost; not hs_synth, which has no such terms:
                         # docs/results.md); 0: the paper's law throughout
near_release: 10.0       # [1, 1e6]: ... and the per-bin terms stay until the cost exceeds this x near_switch x its first
                         # value (a hysteresis: under dim light the cost's floor can sit at near_switch's level, and
                         # the law would flip between the two terms); 1: back as soon as it is above near_switch's
near_linear: 0.002       # ... or from a start where that residual's own Gauss-Newton step says at most this translation [m] ...
near_angular: 0.0087     # ... and rotation [rad] (0.5 deg) are left: a start near the goal, whose cost cannot fall
                         # by near_switch (there the cell terms, flat at the goal, jitter), until its cost doubles;
                         # 0: near_switch alone
near_step_switch: 0.01   # [0, 1]: ... or once the cost, below this x its first value, has stopped falling (10 frames
                         # without falling by a tenth) where that step says at most near_linear / near_angular: under
                         # dim light the 8-bit camera's floor of the cost lies above near_switch, and the cell terms
                         # jitter about the goal (docs/results.md "the near switch where the cost stopped falling"); 0: off
mu_min: 0.0001
mu_max: 1.0
mu_decrease: 0.7
mu_increase: 4.0
max_linear: 0.1          # saturation of the camera twist's linear part [m/s]
max_angular: 0.3         # ... and angular part [rad/s]
trust_angular: -1.0      # > 0: the law's step (before the gain) is scaled, its direction kept, to turn at most this
                         # [rad] (0.5236: 30 deg); far from the goal a histogram cost's step can ask for tens of degrees
                         # that the interaction matrix cannot vouch for. 0: none. -1 (default): the feature's, 30 deg
                         # for hs (its far first steps leave the scene), none for the others (their first large turns
                         # also bring starts home on the held-out textures; docs/results.md "a trust region on the step")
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
verdict_frames: 10        # frames judged together [2, 64]
settled_linear: 0.00005   # settled: the window's mean twist <= this [m/s] (or within twice its standard error) ...
settled_angular: 0.0001   # ... and <= this [rad/s]
min_valid_fraction: 0.5   # fewer cells with a defined histogram than this fraction of the grid is a fault [0, 1]
hold: true                # after converged / at_goal, a view that leaves the goal is servoed back (false: left_goal, zero twist)
autostart: false         # start servoing without a ~start call
desired_image: ""        # a file to load the desired image from at start ("" : none)
desired_frames: 8        # a desired image taken from the camera (~set_desired_image with an empty image) is the
                         # mean of this many frames of the still camera: its noise / sqrt(N), which moves the goal
# Path mode (key-frame navigation, robot: pioneer): ~keyframes or the ~load_keyframes service
keyframes: ""            # keyframes.yaml written by scripts/hbvs_keyframes.py ("" : no path mode at start)
keyframe_switch_ratio: 0.9   # move on to key-frame k+1 when cost(k+1) < this x cost(k) ...
# The pacing follows the images' stamps [s], whatever the frame rate or the frames dropped.
keyframe_min_time: 0.3   # ... but not before this long on key-frame k (no skipping ahead) [s] ...
keyframe_max_time: 1.0   # ... and after this long in any case (0: never) [s]; ~1.5 x the recorded key-frame interval
keyframe_end_time: 0.3   # last key-frame: finished when its cost has not decreased for this long (or after keyframe_max_time) [s]
keyframe_decision_cells: 0.75  # switch/end decisions on the best-matching fraction of the cells (occluders)
keyframe_lookahead: 1.0  # yaw law on cost(k) + this x cost(k+1) (0: the current key-frame only)
keyframe_feedforward: true   # add the key-frames' own yaw change / stamp interval (needs 'stamp' per key-frame)
keyframe_min_yaw_confidence: 0.5  # an interval's yaw feeds forward only with this confidence [0, 1] (a moving
                         # foreground, a textureless or repetitive view score low; those intervals get feedback only)
keyframe_compensate_forward: true  # solve the yaw for the image change the forward motion does not explain
recording_speed: 0.0     # forward speed of the recording [m/s] (0: forward_speed); scales the feed-forward
