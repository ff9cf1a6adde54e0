# Ground-truth error of the simulated camera with respect to the reference pose.
Header header
float64 translation        # |t| of T_ref^-1 T_cur [m]
float64 rotation           # angle of T_ref^-1 T_cur [rad]
geometry_msgs/Pose delta   # T_ref^-1 T_cur, in the reference camera frame
