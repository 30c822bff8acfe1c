# Flight (wind-tunnel) condition of the rotor and the wind-tunnel trim targets (paper Sec. II-F).
# Shaft frame: x forward, y starboard, z down; the free stream comes from +x in the shaft frame.

std_msgs/Header header  # stamp: simulation time at which the condition applies

float64 advance_ratio              # mu = V cos(alpha_s) / (Omega R), dimensionless (-), >= 0
float64 shaft_angle_rad            # alpha_s, shaft tilt angle, positive aft (nose up) (rad)
float64 rotor_speed_rad_s          # Omega, rotor speed (rad/s), > 0
float64 air_density_kg_m3          # rho, free-stream air density (kg/m^3), > 0

bool trim_enabled                  # true: the node trims the controls to the targets below
float64 thrust_coefficient_target  # C_T = T / (rho pi R^2 (Omega R)^2) target (-)
float64 beta_1c_target_rad         # longitudinal tip-path-plane tilt target, cos(psi) flap (rad)
float64 beta_1s_target_rad         # lateral tip-path-plane tilt target, sin(psi) flap (rad)
