# hog's measured defaults: the values of the keys below that suit hog (docs/method.md, docs/ablations/,
# the measurements in docs/archive/results-3f770bd.md). hbvs_servo, hbvs_study and the tests read this file
# after config/servo.yaml and config/tuning/*.yaml; a key set there (or as a node parameter, or
# hbvs_study --set KEY=VALUE) wins over this file. Change them with docs/method.md in hand.
cell_overlap: 0.5        # [0, 0.5] each cell grows by this fraction of its size on every side: a wider basin
near_bins: true          # the per-bin terms near the goal (law and rule)
stall_regrid: true       # after a stall, go on once with 7x7 cells (its 6x6 false minimum on chelsea, 1 mm away)
blur_scale: 1.3333333333333333  # (0, 4] 4/3: the gradients of an 8-bit image need more smoothing
robust: huber            # Huber's weights far from the goal, where a few cells that see other content turn the law
robust_engage: 1.0       # (0, 1] ... from the start
robust_release: 0.01     # [0, 1) ... to 1 % of the first cost (the default study's largest step 70 -> 90 %)
trust_angular: 0.0       # [0, pi] rad: no trust region
relight: 0.3333333333333333  # [0, 1] below 1/3 of the light compare with the desired image relit
refine_rows: 10          # coarse to fine near the goal: 10x10 cells tell the goal 0.2-1 mm closer at 0.8 m
refine_cols: 10
refine_light: 1.0        # [0, 10] ... under any light (the coarser grid confirms)
