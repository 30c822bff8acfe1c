"""Aerodynamics of the blade section (paper Sec. II-C, Eq. 11-13): airfoil tables first."""
