"""Derive the Section IV blade presets (paper Table 3, Sec. IV-A, Fig. 17, Table 4).

Run from the repository root::

    .venv/bin/python -m solver.presets._derive_section4            # fit and print
    .venv/bin/python -m solver.presets._derive_section4 --write    # ... and write the presets

It writes ``stiff-inplane-baseline.toml``, ``stiff-inplane-1rev-absorber.toml`` and
``stiff-inplane-2rev-absorber.toml`` next to this file (a few minutes of modal analyses).

What the paper gives and what is chosen here
--------------------------------------------
Given (Table 3, Sec. IV-A): R = 6 m, 4 blades, NACA 0012, chord 0.4 m, no pretwist, 60 kg per
blade, 300 rpm. Baseline blade 9 kg/m with 14 kg/m from 70-80 % and 90-100 % R, no absorber.
Absorber blades 9 kg/m uniform plus a 6 kg absorber at the tip on the pitch axis (y_a0 = 0).
Table 4 lists the rotating frequencies (/rev) of the three blades, the absorber blades with a
nonrotating absorber frequency of sqrt(2) Omega (1/rev) and sqrt(5) Omega (2/rev), whose
rotating frequency, centrifugally softened to sqrt(omega_a^2 - Omega^2), is then 1 and 2/rev.

Not given, chosen here:

- Hub: hingeless (stiff in-plane), every hinge locked, no hinge offsets, no precone: the beam
  root is the hub centre, x = r.
- Section: the Table 1 (Sec. III) blade is the starting point: EA = 1e8 N, EI_flap =
  1.875e5, EI_lag = 1.848e6, GJ = 8.157e4 N m^2, radii of gyration of I_flap = 0.05 and
  I_lag = 0.2 kg m on 10 kg/m. The Sec. IV structure is 9 kg/m, so the mass moments are
  scaled with it (same section shape): I_flap = 0.045, I_lag = 0.18 kg m. The extra 5 kg/m
  of the heavy stretches of the baseline blade is taken as ballast on the elastic axis (no
  added mass moment, no cg offset), so I_flap and I_lag are the same along the blade. No cg
  offset, no trapeze term.
- Torsion: with these mass moments the propeller moment Omega^2 (I_lag - I_flap) raises the
  torsion frequency above its nonrotating value, and Table 1's GJ gives 1T = 5.08/rev; Table 4
  has 4.70, below even Table 1's nonrotating 4.76/rev, so the Sec. IV blades are torsionally
  softer. GJ (uniform) is calibrated to 1T = 4.70/rev. The same GJ serves all three blades:
  the absorber sits on the pitch axis and the ballast on the elastic axis, neither adds
  torsional inertia.
- Flap and lag: each stiffness is piecewise constant over spanwise zones, scaled from Table 1
  by factors found with :func:`solver.calibrate.calibrate_stiffnesses` so that the blade
  meets its Table 4 column exactly (as many factors as targets):
  flap: root 0-30 % R, middle 30-70 % R, outer 70-100 % R (targets 1F, 2F, 3F);
  lag:  root 0-30 % R, outboard 30-100 % R (targets 1L, 2L).
  The paper says it changed the lagwise stiffness between the blades; its flap targets also
  differ between the baseline and the absorber blades, which the mass change alone does not
  explain (Table 1 flap stiffness gives 3F = 8.50 for the baseline and 8.35 for the absorber
  blades; the paper has 8.05 and 8.24), so the flap stiffness is fitted per blade as well.
  The two absorber blades share the flap fit (the chordwise absorber acts in flap as a tip
  mass, whatever its spring).
- Absorber (Table 4 check): natural_frequency_hz = sqrt(2) * 5 Hz and sqrt(5) * 5 Hz, read
  as the nonrotating frequency k_a = m_a (2 pi f_a)^2. The presets carry the operating
  absorbers of Sec. IV-B instead: f_a0 = 6.6 Hz (1/rev) and 10.5 Hz (2/rev), 5 % damping.
- Structural damping: 1 % of critical on the first and second lag modes of the nonrotating
  blade (Sec. IV-B).
- Mesh: 10 elements (the paper used 10 to 15); element ends fall on every zone boundary.

Frequencies are undamped (``include_damping=False``) about the static equilibrium at 300 rpm.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass, replace
from pathlib import Path

from solver.calibrate import (
    FrequencyTarget,
    StiffnessVariable,
    calibrate_stiffness,
    calibrate_stiffnesses,
    per_rev_table,
)
from solver.params import (
    Absorber,
    BladeModel,
    BladeSegment,
    Hinges,
    Rotor,
    StructuralDamping,
)

HERE = Path(__file__).resolve().parent
RPM = 300.0
OMEGA = RPM * 2.0 * math.pi / 60.0  # 31.4159 rad/s, 5 Hz
LABELS = ("1F", "2F", "3F", "1L", "2L", "1T")

TABLE4 = {
    "baseline": {"1F": 1.13, "2F": 3.65, "3F": 8.05, "1L": 1.54, "2L": 10.2, "1T": 4.70},
    "1rev": {"1F": 1.13, "2F": 3.59, "3F": 8.24, "1L": 1.54, "2L": 9.12, "1T": 4.70},
    "2rev": {"1F": 1.13, "2F": 3.59, "3F": 8.24, "1L": 1.45, "2L": 10.2, "1T": 4.70},
}
"""Paper Table 4 (/rev)."""

TABLE4_ABSORBER_HZ = {
    "1rev": math.sqrt(2.0) * OMEGA / (2.0 * math.pi),
    "2rev": math.sqrt(5.0) * OMEGA / (2.0 * math.pi),
}
"""Nonrotating absorber frequency of the Table 4 columns: sqrt(2) Omega and sqrt(5) Omega (Hz)."""

OPERATING_ABSORBER_HZ = {"1rev": 6.6, "2rev": 10.5}
"""Tuned nonrotating absorber frequencies f_a0 of Sec. IV-B (Hz)."""

TABLE1 = {
    "ea_n": 1.0e8,
    "ei_flap_nm2": 1.875e5,
    "ei_lag_nm2": 1.848e6,
    "gj_nm2": 8.157e4,
    "i_flap_kg_m": 0.045,
    "i_lag_kg_m": 0.18,
}
"""Table 1 section, mass moments scaled from 10 to 9 kg/m."""


@dataclass(frozen=True)
class Layout:
    """Segments (start, end, mass per length) and the zones (segment indices) of each fit."""

    segments: tuple[tuple[float, float, float], ...]
    flap_zones: tuple[tuple[int, ...], ...]
    lag_zones: tuple[tuple[int, ...], ...]


BASELINE = Layout(
    segments=(
        (0.0, 1.8, 9.0),
        (1.8, 4.2, 9.0),
        (4.2, 4.8, 14.0),
        (4.8, 5.4, 9.0),
        (5.4, 6.0, 14.0),
    ),
    flap_zones=((0,), (1,), (2, 3, 4)),
    lag_zones=((0,), (1, 2, 3, 4)),
)
ABSORBER_BLADE = Layout(
    segments=((0.0, 1.8, 9.0), (1.8, 4.2, 9.0), (4.2, 6.0, 9.0)),
    flap_zones=((0,), (1,), (2,)),
    lag_zones=((0,), (1, 2)),
)


def start_model(layout: Layout, absorber_hz: float | None) -> BladeModel:
    """Table 1 section on the Sec. IV mass layout, hingeless, at 300 rpm."""
    segments = tuple(
        BladeSegment(x_start_m=a, x_end_m=b, mass_kg_m=m, **TABLE1) for a, b, m in layout.segments
    )
    absorber = None
    if absorber_hz is not None:
        absorber = Absorber(
            mass_kg=6.0, natural_frequency_hz=absorber_hz, damping_ratio=0.0, station_m=6.0
        )
    return BladeModel(
        name="section4",
        segments=segments,
        rotor=Rotor(radius_m=6.0, rotor_speed_rad_s=OMEGA, n_blades=4, chord_m=0.4),
        hinges=Hinges(),
        absorber=absorber,
        damping=StructuralDamping(modes=("1L", "2L"), ratio=0.01),
        n_elements=10,
    )


def fit(model: BladeModel, layout: Layout, table: dict[str, float]) -> BladeModel:
    """Torsion, flap and lag fits in turn (they are uncoupled: no pretwist, cg offset, precone)."""
    torsion = calibrate_stiffness(
        model, mode_label="1T", target_per_rev=table["1T"], field="gj_nm2", bracket=(0.3, 3.0)
    )
    print(f"  GJ factor {torsion.scale:.6f} -> 1T {torsion.per_rev:.6f}/rev")
    flap = calibrate_stiffnesses(
        torsion.model,
        targets=[FrequencyTarget(k, per_rev=table[k]) for k in ("1F", "2F", "3F")],
        variables=[StiffnessVariable("ei_flap_nm2", z, (0.1, 10.0)) for z in layout.flap_zones],
    )
    print(f"  EI_flap factors {[round(s, 6) for s in flap.scales]}, errors {flap.relative_errors}")
    lag = calibrate_stiffnesses(
        flap.model,
        targets=[FrequencyTarget(k, per_rev=table[k]) for k in ("1L", "2L")],
        variables=[StiffnessVariable("ei_lag_nm2", z, (0.1, 10.0)) for z in layout.lag_zones],
    )
    print(f"  EI_lag factors {[round(s, 6) for s in lag.scales]}, errors {lag.relative_errors}")
    return lag.model


def rounded(model: BladeModel, digits: int = 5) -> BladeModel:
    """Stiffnesses rounded to ``digits`` significant digits (as written in the presets)."""

    def r(x: float) -> float:
        return float(f"{x:.{digits - 1}e}")

    segs = tuple(
        replace(s, ei_flap_nm2=r(s.ei_flap_nm2), ei_lag_nm2=r(s.ei_lag_nm2), gj_nm2=r(s.gj_nm2))
        for s in model.segments
    )
    return model.with_changes(segments=segs)


def _segments_toml(model: BladeModel, comments: list[str]) -> str:
    out = []
    for s, note in zip(model.segments, comments, strict=True):
        out.append(
            "[[blade.segments]]\n"
            f"# {note}\n"
            f"x_start_m = {s.x_start_m}\n"
            f"x_end_m = {s.x_end_m}\n"
            f"mass_kg_m = {s.mass_kg_m}\n"
            f"ea_n = {s.ea_n:.4e}\n"
            f"ei_flap_nm2 = {s.ei_flap_nm2:.4e}     # calibrated (flap zone fit)\n"
            f"ei_lag_nm2 = {s.ei_lag_nm2:.4e}      # calibrated (lag zone fit)\n"
            f"gj_nm2 = {s.gj_nm2:.4e}          # calibrated (1T = 4.70/rev)\n"
            f"i_flap_kg_m = {s.i_flap_kg_m}       # Table 1 0.05 scaled to 9 kg/m\n"
            f"i_lag_kg_m = {s.i_lag_kg_m}         # Table 1 0.2 scaled to 9 kg/m\n"
        )
    return "\n".join(out)


COMMON_DESCRIPTION = """\
Hingeless (all hinges locked, no offsets, no precone): the beam root is the hub centre.
Section: Table 1's blade as the starting point, mass moments scaled to the 9 kg/m structure
(I_flap 0.045, I_lag 0.18 kg m, the same on the ballasted stretches: the ballast is taken
on the elastic axis), no cg offset, no pretwist (Table 3), no trapeze term. GJ is lowered
from Table 1 to put the first torsion mode at Table 4's 4.70/rev (the propeller moment
Omega^2 (I_lag - I_flap) stiffens torsion; Table 1's GJ gives 5.08/rev). EI_flap is
piecewise over 0-30/30-70/70-100 % R and EI_lag over 0-30/30-100 % R, scaled from Table 1
by calibration (solver.calibrate.calibrate_stiffnesses, script
solver/presets/_derive_section4.py) to Table 4's frequencies at 300 rpm. 1 % critical
structural damping on the first two lag modes of the nonrotating blade (Sec. IV-B).
10 elements."""


FLIGHT_TOML = """
[flight]                      # the flight state it is flown at: rotor-sim trim's defaults
advance_ratio = 0.15          # Sec. IV-A baseline
thrust_coefficient = 0.006    # Sec. IV-A baseline
beta_1c_deg = 0.0             # Sec. IV-A baseline
beta_1s_deg = 0.0             # Sec. IV-A baseline
shaft_angle_deg = -1.0        # not stated in the paper: chosen (solver.params.Flight)
air_density_kg_m3 = 1.225     # not stated in the paper: sea-level ISA
"""
"""The ``[flight]`` table of the Sec. IV presets (`solver.params.Flight`'s defaults)."""


def preset_text(key: str, model: BladeModel, achieved: dict[str, float]) -> str:
    """The TOML text of one preset."""
    table = TABLE4[key]
    rows = "\n".join(
        f"  {label}: {achieved[label]:.3f}/rev (paper {table[label]})" for label in LABELS
    )
    if "A" in achieved:
        rows += f"\n  A (absorber mode): {achieved['A']:.3f}/rev (not in Table 4)"
    if key == "baseline":
        name = "stiff-inplane-baseline"
        head = (
            "Sec. IV baseline stiff in-plane blade (Table 3, Fig. 17): R = 6 m, 60 kg, 9 kg/m "
            "with 14 kg/m\nfrom 70-80 % and 90-100 % R, no absorber, 300 rpm."
        )
        comments = [
            "0-30 % R",
            "30-70 % R",
            "70-80 % R, ballasted",
            "80-90 % R",
            "90-100 % R, ballasted",
        ]
        extra = ""
    else:
        name = f"stiff-inplane-{key}-absorber"
        f_t4 = TABLE4_ABSORBER_HZ[key]
        ratio = "sqrt(2)" if key == "1rev" else "sqrt(5)"
        head = (
            f"Sec. IV blade with the {key[0]}/rev chordwise absorber (Table 3, Fig. 17): "
            "R = 6 m, uniform 9 kg/m\n(54 kg) plus a 6 kg absorber at the tip on the pitch "
            "axis (y_a0 = 0), 300 rpm. The absorber is the\ntuned operating one of Sec. IV-B: "
            f"f_a0 = {OPERATING_ABSORBER_HZ[key]} Hz nonrotating (k_a = m_a (2 pi f_a0)^2), "
            "5 % damping.\nThe stiffness fit used the Table 4 absorber, "
            f"{ratio} Omega = {f_t4:.4f} Hz nonrotating\n(centrifugally softened to "
            f"{key[0]}/rev rotating)."
        )
        comments = ["0-30 % R", "30-70 % R", "70-100 % R"]
        extra = (
            "\n[absorber]\n"
            "mass_kg = 6.0                 # 10 % of the blade mass (Sec. IV-A)\n"
            f"natural_frequency_hz = {OPERATING_ABSORBER_HZ[key]}    # tuned f_a0 (Sec. IV-B); "
            f"Table 4 uses {f_t4:.4f}\n"
            "damping_ratio = 0.05          # 5 % critical (Sec. IV-B)\n"
            "station_m = 6.0               # blade tip\n"
            "initial_offset_m = 0.0        # on the pitch axis\n"
            "# stroke_limit_m: by default the chord, 0.4 m either way (a cavity: set it)\n"
        )
        if key == "2rev":
            head += (
                "\nTable 4's 1L = 1.45/rev for this blade needs a lag root zone about 2.2 times "
                "stiffer than\nthe outboard blade: a uniform lag scaling that keeps 2L at "
                "10.2/rev gives 1L = 1.30/rev\n(the 2/rev absorber couples with 1L and pulls it "
                "down)."
            )
    description = (
        f"{head}\n{COMMON_DESCRIPTION}\nFrequencies at 300 rpm, Table 4 absorber:\n{rows}\n"
    )
    return (
        f'name = "{name}"\n'
        f'description = """\n{description}"""\n\n'
        "# Generated by solver/presets/_derive_section4.py --write; numbers marked calibrated\n"
        "# come from solver.calibrate (see that script).\n\n"
        "[rotor]\nradius_m = 6.0\nrotor_speed_rpm = 300.0\nn_blades = 4\nchord_m = 0.4\n\n"
        f"{_segments_toml(model, comments)}\n"
        "[hinges]                  # hingeless: all hinges locked, no offsets\n"
        'flap = { mode = "locked" }\nlag = { mode = "locked" }\npitch = { mode = "locked" }\n'
        f"{extra}\n"
        '[damping]\nmodes = ["1L", "2L"]\nratio = 0.01\n\n'
        "[mesh]\nn_elements = 10\n"
        f"{FLIGHT_TOML}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--write", action="store_true", help="write the three presets")
    args = parser.parse_args()

    print("baseline")
    baseline = rounded(fit(start_model(BASELINE, None), BASELINE, TABLE4["baseline"]))
    results = {"baseline": baseline}
    for key in ("1rev", "2rev"):
        print(f"{key} absorber blade")
        model = start_model(ABSORBER_BLADE, TABLE4_ABSORBER_HZ[key])
        results[key] = rounded(fit(model, ABSORBER_BLADE, TABLE4[key]))
    for key, model in results.items():
        achieved = per_rev_table(model, LABELS + (("A",) if model.absorber else ()))
        print(key, {k: round(v, 4) for k, v in achieved.items()})
        if args.write:
            fitted = model
            if key != "baseline":
                assert fitted.absorber is not None
                fitted = fitted.with_changes(
                    absorber=replace(
                        fitted.absorber,
                        natural_frequency_hz=OPERATING_ABSORBER_HZ[key],
                        damping_ratio=0.05,
                    )
                )
            name = (
                "stiff-inplane-baseline" if key == "baseline" else f"stiff-inplane-{key}-absorber"
            )
            path = HERE / f"{name}.toml"
            path.write_text(preset_text(key, fitted, achieved))
            print(f"wrote {path}")


if __name__ == "__main__":
    main()
