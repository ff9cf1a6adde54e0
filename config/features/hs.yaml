# hs's measured defaults: the values of the keys below that suit hs (docs/method.md, docs/ablations/,
# the measurements in docs/archive/results-3f770bd.md). hbvs_servo, hbvs_study and the tests read this file
# after config/servo.yaml and config/tuning/*.yaml; a key set there (or as a node parameter, or
# hbvs_study --set KEY=VALUE) wins over this file. Change them with docs/method.md in hand.
cell_overlap: 0.5        # [0, 0.5] each cell grows by this fraction of its size on every side: a wider basin
near_bins: true          # the per-bin terms near the goal (law and rule)
stall_regrid: false      # no regrid: it stalls at the rounding floor under falling light, and then loses the goal
blur_scale: 1.0          # (0, 4] the feature smooths with blur_sigma x this
robust: none             # none | tukey | huber (with weights, under falling light it is called converged 0.3 mm away)
robust_engage: 1.0       # (0, 1]
robust_release: 0.0      # [0, 1)
trust_angular: 0.5235987755982988  # [0, pi] rad, 30 deg: its first steps from far starts turn tens of degrees
relight: 0.0             # [0, 1] off: hs loses precision with it
refine_rows: 10          # coarse to fine near the goal: 10x10 cells tell the goal 0.2-1 mm closer at 0.8 m
refine_cols: 10
refine_light: 1.0        # [0, 10] ... under any light (the coarser grid confirms)
