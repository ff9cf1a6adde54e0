# State of hbvs_servo, published on ~status for every processed image.
uint8 IDLE=0       # no desired image, or servoing stopped
uint8 SERVOING=1
uint8 CONVERGED=2  # the witness puts the camera within the tolerance; the law's twist goes on until it settles, then zero
uint8 FAULT=3      # bad input or parameters, or the feature sees too little; zero twist is commanded
uint8 STALLED=4    # settled, and the witness puts the camera beyond the tolerance (a minimum elsewhere); zero twist until ~start or a new goal
uint8 AT_GOAL=5    # settled at the goal as far as the images can tell, to within delta_linear / delta_angular (> the tolerance); zero twist
uint8 LEFT_GOAL=6  # a verdict held, then the view left the goal (hold: false); zero twist until ~start
uint8 LOST=7       # path mode: no key-frame matches the view (keyframe_confidence below keyframe_lost_confidence for 0.5 s); zero twist, the whole path searched each image

Header header
uint8 state
string state_name
string feature               # a name of the feature registry (hbvs_study --list-methods)
string message               # the verdict's sentence (CONVERGED, AT_GOAL, STALLED, LEFT_GOAL), what is wrong in FAULT, empty while servoing
float64 cost                 # sum of cell distances (histograms) / mean squared difference (photometric)
float64[] cell_errors        # per-cell Matusita distances (histograms) / mean squared differences
int32 valid_cells
float32 depth_missing        # interaction_depth desired / current: the fraction of this frame's depth image without a reading (0 / NaN), filled from their neighbours
float64 offset_linear        # the witness's estimate of the camera's distance to the goal, last frame it was asked [m] (hbvs::GoalWitness)
float64 offset_angular       # ... and of its rotation from the goal [rad]
float64 delta_linear         # the largest offset of the verdict's window [m]: within it of the goal (0 before a verdict)
float64 delta_angular        # ... [rad]
uint32 iteration             # images processed since servoing started
float64 computation_time     # image received -> twist published, this image [s]
float64 latency_median       # ... median over the last 256 twists published while servoing [s]
float64 latency_p90          # ... and their 90th percentile [s]
geometry_msgs/Twist camera_velocity  # camera optical frame [m/s, rad/s]
geometry_msgs/Twist command          # what was published on cmd_vel (robot frame)
bool converged
int32 keyframe_index         # path mode: current key-frame (-1 otherwise)
int32 keyframe_count
float64 keyframe_confidence  # path mode: how well the view matches its best key-frame, in [0, 1] (hbvs::PlaceMatch)
int32 keyframe_match         # ... that key-frame (-1: none)
bool keyframe_ambiguous      # ... and another place more than 2 key-frames away matches within 0.05 of it
