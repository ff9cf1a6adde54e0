# hbvs_servo: measured defaults of the features (-1: the feature's own, from the registry). Change them with docs/method.md in hand (and the
# measurement behind each in docs/results.md); a user sets config/servo.yaml. Loaded beside it by every launch file.
bins: 0                  # bins per histogram axis; 0: the paper's (32 intensity/hs_synth, 8x8 hs, 10 hog)
cell_overlap: -1.0       # each cell grows by this fraction of its size on every side [0, 0.5] (0: the paper's
                         # disjoint cells); -1: the feature's (0.5 intensity, hs, hog; 0.25 hs_synth; docs/results.md)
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
