# intensity's measured defaults: the values of the keys below that suit intensity (docs/method.md, docs/ablations/,
# the measurements in docs/archive/results-3f770bd.md). hbvs_servo, hbvs_study and the tests read this file
# after config/servo.yaml and config/tuning/*.yaml; a key set there (or as a node parameter, or
# hbvs_study --set KEY=VALUE) wins over this file. Change them with docs/method.md in hand.
cell_overlap: 0.5        # [0, 0.5] each cell grows by this fraction of its size on every side: a wider basin
near_bins: true          # the per-bin terms near the goal (law and rule)
stall_regrid: true       # after a stall, go on once with a grid one cell finer (its 0.8 m false minima)
blur_scale: 1.0          # (0, 4] the feature smooths with blur_sigma x this
robust: none             # none | tukey | huber: the cells' robust weights (none: under falling light tukey stalls it)
robust_engage: 1.0       # (0, 1] the weights apply below this x the first cost
robust_release: 0.0      # [0, 1) ... and stop below this x the first cost (0: never)
trust_angular: 0.0       # [0, pi] rad: the law's step turns at most this (0: no trust region)
relight: 0.0             # [0, 1] below this light gain compare with the desired image relit (0: off)
refine_rows: 0           # coarse to fine near the goal (0: off: on a brick wall the finer grid stalls it)
refine_cols: 0
refine_light: 0.02       # [0, 10] ... only within this light change (unused while refine is off)
