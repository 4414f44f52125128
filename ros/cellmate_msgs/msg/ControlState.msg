std_msgs/Header header
float64[] stiffness
float64[] damping
float64 separation
float64 protective_distance
float64 speed_scale
float64 separation_true
float64 warning_distance
