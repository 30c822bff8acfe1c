# Elastic deflection of the blade along the span at one instant.
# Displacements in the pitch frame at the blade root (x along the pitch axis outward, y toward
# the leading edge, z up); twist about the deformed elastic axis.
# All arrays have the same length, one entry per span station.

std_msgs/Header header  # stamp: simulation time; frame_id: "blade"

float64 azimuth_rad           # psi, blade azimuth (rad)
float64[] span_station_m      # x, undeformed span coordinate from the pitch hinge (m)
float64[] axial_m             # u, axial elastic displacement (m)
float64[] lag_m               # v, lagwise elastic displacement, positive toward the leading edge (m)
float64[] flap_m              # w, flapwise elastic displacement, positive up (m)
float64[] torsion_rad         # phi, elastic twist, nose up positive (rad)
