# hs_synth's measured defaults: the values of the keys below that suit hs_synth (docs/method.md, docs/ablations/,
# the measurements in docs/archive/results-3f770bd.md). hbvs_servo, hbvs_study and the tests read this file
# after config/servo.yaml and config/tuning/*.yaml; a key set there (or as a node parameter, or
# hbvs_study --set KEY=VALUE) wins over this file. Change them with docs/method.md in hand.
cell_overlap: 0.25       # [0, 0.5] a quarter: with 0.5 it lost the 20 deg view and a false minimum on retina
near_bins: false         # no per-bin terms: with them it settles at the 8-bit rounding floor 0.1 deg away
stall_regrid: true       # after a stall, go on once with a grid one cell finer (coffee's false minimum)
blur_scale: 1.0          # (0, 4] the feature smooths with blur_sigma x this
robust: tukey            # Tukey's weights near the goal, where its cells' law jitters (median 213 -> 48 iterations)
robust_engage: 0.001     # (0, 1] ... once the cost is below this x the first
robust_release: 0.0      # [0, 1) ... to the end
trust_angular: 0.0       # [0, pi] rad: no trust region
relight: 0.3333333333333333  # [0, 1] below 1/3 of the light compare with the desired image relit
refine_rows: 10          # coarse to fine near the goal: 10x10 cells tell the goal 0.2-1 mm closer at 0.8 m
refine_cols: 10
refine_light: 1.0        # [0, 10] ... under any light (the coarser grid confirms)
