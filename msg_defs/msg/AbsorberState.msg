# State of the embedded chordwise absorber (paper Sec. II-D, Eq. 14).
# Chordwise: along the deformed section's eta axis, positive toward the leading edge.

std_msgs/Header header  # stamp: simulation time; frame_id: "blade"

float64 azimuth_rad           # psi, blade azimuth (rad)
float64 stroke_m              # y_a, chordwise displacement from the initial position y_a0 (m)
float64 velocity_m_s          # d(y_a)/dt, chordwise velocity relative to the blade (m/s)
float64 chordwise_position_m  # y_a0 + y_a, absolute chordwise position from the pitch axis (m)
float64 spring_stiffness_n_m  # k_a in force at this instant (N/m)
float64 damping_ratio         # zeta_a in force at this instant (-)
float64 stop_force_n          # the end stops' force on it along the chord, + toward the leading edge (N): 0 between them
bool on_stop                  # beyond one of its stops (|y_a| > [absorber] stroke_limit_m) at this instant
