# n/rev harmonics of the root moments over one completed revolution (paper Sec. II-G).
# Entry k (0-based) of each array is the (k + 1)/rev harmonic; the signal is
#   M(psi) = mean + sum_n amplitude[n-1] cos(n psi + phase[n-1]).
# Blade frame as in RotorLoads.

std_msgs/Header header  # stamp: simulation time at the end of the revolution; frame_id: "blade"

uint32 revolution                     # index of the completed revolution (0 = first)
float64 rotor_speed_rad_s             # Omega during that revolution (rad/s)

float64 root_lag_mean_nm              # 0/rev (mean) lagwise root moment (N m)
float64[] root_lag_amplitude_nm       # 1..N/rev lagwise root moment amplitudes (N m)
float64[] root_lag_phase_rad          # 1..N/rev lagwise root moment phases (rad)

float64 root_flap_mean_nm             # 0/rev (mean) flapwise root moment (N m)
float64[] root_flap_amplitude_nm      # 1..N/rev flapwise root moment amplitudes (N m)
float64[] root_flap_phase_rad         # 1..N/rev flapwise root moment phases (rad)

float64 root_torsion_mean_nm          # 0/rev (mean) torsion root moment (N m)
float64[] root_torsion_amplitude_nm   # 1..N/rev torsion root moment amplitudes (N m)
float64[] root_torsion_phase_rad      # 1..N/rev torsion root moment phases (rad)
