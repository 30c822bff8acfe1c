# Retune the embedded chordwise absorber in flight (paper Sec. II-D).
# Either the spring stiffness or the absorber's nonrotating natural frequency sets the spring:
# k_a = m_a (2 pi f_a)^2. The damper follows from the damping ratio: c_a = 2 zeta_a sqrt(k_a m_a).

uint8 TUNE_BY_FREQUENCY = 0   # use natural_frequency_hz, ignore stiffness_n_m
uint8 TUNE_BY_STIFFNESS = 1   # use stiffness_n_m, ignore natural_frequency_hz

std_msgs/Header header  # stamp: simulation time of the command; frame_id: unused

uint8 tuning_mode               # TUNE_BY_FREQUENCY or TUNE_BY_STIFFNESS
float64 natural_frequency_hz    # f_a, nonrotating natural frequency of the absorber (Hz), > 0
float64 stiffness_n_m           # k_a, chordwise spring stiffness (N/m), > 0
float64 damping_ratio           # zeta_a, damping ratio of the absorber (-), >= 0
