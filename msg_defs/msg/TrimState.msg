# Progress of the wind-tunnel trim (paper Sec. II-F, Eq. 16-19): controls x = (theta_0,
# theta_1c, theta_1s), targets y = (C_T, beta_1c, beta_1s). Also published when the node
# returns to its last good flight (a target out of reach, a step that cannot be taken, loads
# beyond the envelope): then the controls are those held, the achieved values NaN.

std_msgs/Header header  # stamp: simulation time after the trim update; frame_id: unused

float64 collective_rad              # theta_0 (rad)
float64 lateral_cyclic_rad          # theta_1c (rad)
float64 longitudinal_cyclic_rad     # theta_1s (rad)

float64 thrust_coefficient          # achieved C_T over the last revolution (-)
float64 thrust_coefficient_target   # target C_T (-)
float64 beta_1c_rad                 # achieved longitudinal tip-path-plane tilt (rad)
float64 beta_1c_target_rad          # target beta_1c (rad)
float64 beta_1s_rad                 # achieved lateral tip-path-plane tilt (rad)
float64 beta_1s_target_rad          # target beta_1s (rad)

float64 residual_norm               # |y - y_target| with beta in rad, C_T scaled by 1/sigma (-)
uint32 iteration                    # trim iteration count (one per revolution)
bool converged                      # residual below tolerance
string status                       # "trimming"; "trimmed in N revolutions"; "not trimmed: why; returned to ..."; "returned: why ..."
