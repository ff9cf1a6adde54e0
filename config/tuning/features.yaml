# hbvs_servo: measured defaults of the features that do not depend on the feature. Change them with
# docs/method.md in hand; a user sets config/servo.yaml. Each feature's own measured values (cell
# overlap, robust weights, coarse to fine, ...) are config/features/<feature>.yaml's. Loaded beside
# config/servo.yaml by every launch file.
bins: 0                  # bins per histogram axis; 0: the paper's (32 intensity/hs_synth, 8x8 hs, 10 hog)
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
hs_dark: 0.2             # hs: pixel weights fade out below this x the image's mean value (1 above 3x); 0: the paper's
                         # (0.2 with hs_achromatic, the dark pixels then colourless mass: docs/results.md)
hs_achromatic: true      # hs: a cell's colourless pixels (each pixel's 1 - saturation weight) are one more bin, so
                         # the share of colour in a cell counts (true); false: the paper's, normalised over the
                         # saturated pixels (docs/method.md)
hs_synth_dark: 0.2       # hs_synth: hue and saturation fade out below this x the image's mean value (1 above 3x);
                         # 0: the paper's (H + S) / 2 (0.2: settles near the goal instead of wandering: docs/results.md)
hs_synth_hue_fade: 30.0  # hs_synth: the hue term fades to 0 over this many degrees before the cut, so (H + S) / 2 does
                         # not jump there [deg]; 0: the paper's jump
robust_c: -1             # the M-estimator's constant in robust scales (-1: the estimator's usual, 4.685 Tukey's, 1.345 Huber's)
hog_min_gradient: 0.05   # hog: ignore pixels with |grad I| below max(this [gray levels/px], ...
hog_relative_gradient: 0.1 # ... this x the image's mean |grad I|)
