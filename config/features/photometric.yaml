# photometric's measured defaults: the values of the keys below that suit photometric (docs/method.md, docs/ablations/,
# the measurements in docs/archive/results-3f770bd.md). hbvs_servo, hbvs_study and the tests read this file
# after config/servo.yaml and config/tuning/*.yaml; a key set there (or as a node parameter, or
# hbvs_study --set KEY=VALUE) wins over this file. Change them with docs/method.md in hand.
cell_overlap: 0.0        # no cells: unused
near_bins: false         # no bins: unused
stall_regrid: false      # no regrid
blur_scale: 1.0          # (0, 4] the feature smooths with blur_sigma x this
robust: none             # no cells: none
robust_engage: 1.0
robust_release: 0.0
trust_angular: 0.0       # [0, pi] rad: no trust region
relight: 0.0             # [0, 1] off
refine_rows: 0           # no grid to refine
refine_cols: 0
refine_light: 0.02
