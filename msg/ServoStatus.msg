# State of hbvs_servo, published on ~status for every processed image.
uint8 IDLE=0       # no desired image, or servoing stopped
uint8 SERVOING=1
uint8 CONVERGED=2
uint8 FAULT=3      # bad input or parameters, or the feature sees too little; zero twist is commanded
uint8 STALLED=4    # the motion settled away from the goal (a local minimum); zero twist until ~start or a new goal

Header header
uint8 state
string state_name
string feature               # a name of the feature registry (hbvs_study --list-methods)
string message               # what is wrong in FAULT, why STALLED, empty otherwise
float64 cost                 # sum of cell distances (histograms) / mean squared difference (photometric)
float64[] cell_errors        # per-cell Matusita distances (histograms) / mean squared differences
int32 valid_cells
float64 unexplained_residual # fraction of the residual no camera motion explains (hbvs::unexplainedFraction)
float64 relative_residual    # mean residual over the convergence window / the first frame's
float64 noise_ratio          # mean residual / its frame-to-frame noise over the convergence window
float64 goal_linear          # translation the undamped Gauss-Newton step says is left to the goal [m] (hbvs::gaussNewtonStep)
float64 goal_angular         # ... and rotation [rad]
float64 floor_ratio          # residual / what the goal itself gives under this light and noise, at the last converged verdict (0 before one)
uint32 iteration             # images processed since servoing started
float64 computation_time     # image received -> twist published, this image [s]
float64 latency_median       # ... median over the last 256 twists published while servoing [s]
float64 latency_p90          # ... and their 90th percentile [s]
geometry_msgs/Twist camera_velocity  # camera optical frame [m/s, rad/s]
geometry_msgs/Twist command          # what was published on cmd_vel (robot frame)
bool converged
int32 keyframe_index         # path mode: current key-frame (-1 otherwise)
int32 keyframe_count
