# State of hbvs_servo, published on ~status for every processed image.
uint8 IDLE=0       # no desired image, or servoing stopped
uint8 SERVOING=1
uint8 CONVERGED=2
uint8 FAULT=3      # bad input or parameters; zero twist is commanded

Header header
uint8 state
string state_name
string feature               # intensity | hs_synth | hs | hog | photometric
string message               # what is wrong in FAULT, empty otherwise
float64 cost                 # sum of cell distances (histograms) / mean squared difference (photometric)
float64[] cell_errors        # per-cell Matusita distances (histograms) / mean squared differences
int32 valid_cells
uint32 iteration             # images processed since servoing started
float64 computation_time     # feature + control law [s]
geometry_msgs/Twist camera_velocity  # camera optical frame [m/s, rad/s]
geometry_msgs/Twist command          # what was published on cmd_vel (robot frame)
bool converged
int32 keyframe_index         # path mode: current key-frame (-1 otherwise)
int32 keyframe_count
