# hbvs_servo: measured defaults of the control law and the verdict. Change them with docs/method.md in hand (and the
# measurement behind each in docs/results.md); a user sets config/servo.yaml. Loaded beside it by every launch file.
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
saturation_damping: true # a command beyond max_linear / max_angular is fitted into them by raising the damping
                         # (the step the model says goes farthest within the limits), not scaled down (false,
                         # the paper's): far from the goal the long step's direction flips frame to frame
                         # (docs/ablations/command-smoothness.md)
model_memory: 0.75       # [0, 1): while the limits bind (the last frame's step asked for more than them), the law's
                         # model (H, g) is averaged over the frames, this frame's weight 1 - m: the histogram costs
                         # ripple at the millimetres a frame moves far from the goal; within the limits this
                         # frame's alone (docs/ablations/command-smoothness.md); 0: this frame's alone always
mu_min: 0.0001
mu_max: 1.0
mu_decrease: 0.7
mu_increase: 4.0
verdict_frames: 10        # frames judged together [2, 64]
settled_linear: 0.00005   # settled: the window's mean twist <= this [m/s] (or within twice its standard error) ...
settled_angular: 0.0001   # ... and <= this [rad/s]
min_valid_fraction: 0.5   # fewer cells with a defined histogram than this fraction of the grid is a fault [0, 1]
desired_frames: 8        # [1, 100]: a desired image taken from the camera (~set_desired_image with an empty image) is the
                         # mean of this many frames of the still camera: its noise / sqrt(N), which moves the goal
