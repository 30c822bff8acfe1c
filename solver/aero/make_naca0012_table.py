"""Generate the shipped NACA 0012 C81 table from NeuralFoil through AeroSandbox (both MIT).

Run ``make tables``: it installs the pinned generator (`GENERATOR`) into a throw-away venv in
``build/`` and runs this script, which writes ``solver/aero/tables/naca0012.c81`` and the plot
``docs/figures/naca0012_c81.png``. What the numbers are (``docs/airfoil-tables.md``):

- geometry: the analytic NACA 0012 of ``aerosandbox.Airfoil("naca0012")``;
- attached flow: NeuralFoil (model "large"), a network trained on XFoil, incompressible, free
  transition (n_crit 9), at the Reynolds number the rotor section meets at that Mach number:
  ``Re = M a c / nu`` with the 0.4 m chord of the paper's rotor (Table 3) at sea level
  (``a = 340.3 m/s``, ``nu = 1.46e-5 m^2/s``), at least `RE_MIN`;
- post stall and reverse flow: AeroSandbox blends, beyond about +-20 deg, to its separated
  model (Truong 2020: normal and tangential force of a plate-like section; drag 2.08 at 90
  deg) over the whole circle;
- compressibility: AeroSandbox's correction of the incompressible result: lift and moment
  divided by ``beta = sqrt(1 - M^2)`` (Prandtl-Glauert, smoothed near M = 1), the critical
  Mach number from the incompressible minimum pressure (a fit of Laitone's rule against the
  sonic pressure coefficient), a drag-divergence rise above it and a lift loss past buffet;
- symmetry: the section is symmetric, so the generated values are symmetrized, lift and moment
  odd, drag even in the angle (NeuralFoil's own asymmetry is below 1e-3).

Written with 4 decimals (7-column C81 fields).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from solver.aero.c81 import C81Table, CoefficientTable, write_c81

ROOT = Path(__file__).resolve().parents[2]
TABLE = ROOT / "solver" / "aero" / "tables" / "naca0012.c81"
FIGURE = ROOT / "docs" / "figures" / "naca0012_c81.png"
GENERATOR = ("neuralfoil==0.3.3", "aerosandbox==4.2.10", "matplotlib==3.11.2")
"""The generator's pinned packages (installed by ``make tables``)."""

MACH = np.array([0.0, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.75, 0.8, 0.85, 0.9])
_POSITIVE = np.concatenate(
    [np.arange(0.0, 16.0, 1.0), [16.0, 18.0, 20.0, 22.0, 25.0], np.arange(30.0, 181.0, 10.0)]
)
ALPHA_DEG = np.concatenate([-_POSITIVE[:0:-1], _POSITIVE])
"""-180 .. 180 deg: 1 deg to 15 deg, 2-5 deg through stall, 10 deg beyond (73 angles)."""
SPEED_OF_SOUND_M_S = 340.3
KINEMATIC_VISCOSITY_M2_S = 1.46e-5
CHORD_M = 0.4
RE_MIN = 1e6


def reynolds_number(mach: float) -> float:
    """The section's Reynolds number at Mach ``mach`` (module docstring)."""
    return max(mach * SPEED_OF_SOUND_M_S * CHORD_M / KINEMATIC_VISCOSITY_M2_S, RE_MIN)


def generate() -> C81Table:
    import aerosandbox as asb

    airfoil = asb.Airfoil("naca0012")
    cl = np.empty((ALPHA_DEG.size, MACH.size))
    cd = np.empty_like(cl)
    cm = np.empty_like(cl)
    for j, mach in enumerate(MACH):
        aero = airfoil.get_aero_from_neuralfoil(
            alpha=ALPHA_DEG,
            Re=reynolds_number(float(mach)),
            mach=float(mach),
            model_size="large",
            include_360_deg_effects=True,
        )
        cl[:, j], cd[:, j], cm[:, j] = aero["CL"], aero["CD"], aero["CM"]
    # symmetric section: odd lift and moment, even drag (ALPHA_DEG is symmetric about 0)
    cl = 0.5 * (cl - cl[::-1])
    cm = 0.5 * (cm - cm[::-1])
    cd = 0.5 * (cd + cd[::-1])
    # -180 and 180 deg are one angle
    for values in (cl, cd, cm):
        values[0] = values[-1] = 0.5 * (values[0] + values[-1])
    tables = [CoefficientTable(ALPHA_DEG, MACH, v) for v in (cl, cd, cm)]
    return C81Table("NACA 0012 (NeuralFoil)", tables[0], tables[1], tables[2])


def plot(table: C81Table, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 3, figsize=(13, 7), constrained_layout=True)
    for row, (low, high) in enumerate(((-180.0, 180.0), (-25.0, 25.0))):
        for col, (kind, label) in enumerate((("cl", "c_l"), ("cd", "c_d"), ("cm", "c_m,c/4"))):
            ax = axes[row, col]
            t: CoefficientTable = getattr(table, kind)
            keep = (t.alpha_deg >= low) & (t.alpha_deg <= high)
            for j in (0, 2, 5, 7, 8, 10):
                ax.plot(t.alpha_deg[keep], t.values[keep, j], label=f"M = {t.mach[j]:g}")
            ax.set_xlabel("angle of attack (deg)")
            ax.set_ylabel(f"${label}$ (-)")
            ax.grid(True, alpha=0.3)
            ax.set_xlim(low, high)
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(
        "NACA 0012 C81 table (NeuralFoil 'large' + AeroSandbox post-stall and compressibility)"
    )
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)


def main() -> None:
    table = generate()
    TABLE.parent.mkdir(parents=True, exist_ok=True)
    write_c81(table, TABLE)
    plot(table, FIGURE)
    print(f"wrote {TABLE} and {FIGURE}", file=sys.stderr)


if __name__ == "__main__":
    main()
