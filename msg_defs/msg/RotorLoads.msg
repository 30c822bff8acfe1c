# Blade root and tip loads (paper Sec. II-G), from the generalized structural forces at the
# constrained root degrees of freedom: the loads the blade applies to its root fitting, equal
# to the internal resultants at the root (lag moment = EI_lag v''(0) in the linear limit).
# Blade frame: the undeformed blade axes at the root, rotated by the pitch angle
#   (x along the pitch axis outward, y chordwise toward the leading edge, z normal, up).
# Hub frame: the rotating hub frame (x radial outward, y in the direction of rotation, z up).
# Signs: lag moment about +z, flap moment about -y (positive when the blade bends up),
# torsion about +x (nose up); axial force tension positive; shears along +y and +z.

std_msgs/Header header  # stamp: simulation time; frame_id: "blade"

float64 azimuth_rad                   # psi, blade azimuth, zero over the tail (rad)

float64 root_lag_moment_blade_nm      # lagwise (chordwise) bending moment at the root, blade frame, about +z (N m)
float64 root_flap_moment_blade_nm     # flapwise bending moment at the root, blade frame, about -y (N m)
float64 root_torsion_moment_blade_nm  # torsion moment at the root, blade frame, about +x (N m)

float64 root_lag_moment_hub_nm        # lagwise root moment, hub (rotating) frame, about +z (N m)
float64 root_flap_moment_hub_nm       # flapwise root moment, hub frame, about -y (N m)
float64 root_torsion_moment_hub_nm    # torsion root moment, hub frame, about +x (N m)

float64 tip_lag_moment_nm             # lag bending moment just inboard of the absorber station, blade frame, about +z (N m)

float64 root_axial_force_n            # root shear force along the blade x axis (tension positive) (N)
float64 root_lag_shear_n              # root shear force along the blade y axis (N)
float64 root_flap_shear_n             # root shear force along the blade z axis (N)
