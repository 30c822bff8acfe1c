# Blade pitch controls of the swashplate: theta_p = theta_0 + theta_1c cos(psi) + theta_1s sin(psi)
# (paper nomenclature; psi is the blade azimuth, zero over the tail, positive with rotation).
# Angles about the blade pitch axis, nose up positive, measured in the hub (rotating) frame.

std_msgs/Header header  # stamp: simulation time of the command; frame_id: unused

float64 collective_rad            # theta_0, collective pitch (rad)
float64 lateral_cyclic_rad        # theta_1c, lateral cyclic pitch, cos(psi) coefficient (rad)
float64 longitudinal_cyclic_rad   # theta_1s, longitudinal cyclic pitch, sin(psi) coefficient (rad)
