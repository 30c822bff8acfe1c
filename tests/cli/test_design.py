"""``rotor-sim design`` (`solver.design`, `solver.commands.design_command`): the absorber design
search against the closed-form optimum of the tuned-mass damper.

Reference: Den Hartog's H-infinity optimum (Ormondroyd & Den Hartog 1928; Den Hartog,
*Mechanical Vibrations*) for an undamped primary mass with a damped absorber of mass ratio mu,
the worst case over all forcing frequencies of the primary's response:

    f_a / f_1 = 1 / (1 + mu),    zeta_a = sqrt(3 mu / (8 (1 + mu)))   (zeta_a = c_a / 2 m_a w_a),

the damping ratio on the absorber's own frequency, as the solver's absorber defines it (Den
Hartog's ``(c / c_c)^2 = 3 mu / (8 (1 + mu)^3)`` is the same optimum with ``c_c = 2 m_a w_1``);
`test_the_two_mass_twin_reproduces_den_hartog` checks the twin below against it (its
brute-force minimax over a continuous band lands on the closed form within 0.05 % and 1 %).

The case. The blade is made nearly a single-degree-of-freedom system (`sdof_blade`): a 6 m
lag beam of 1 kg/m with a 20 kg tip mass, 2 elements, nonrotating; its first lag mode (5.51 Hz)
holds the tip mass, the next (2L) is at 95 Hz, 17 times higher. The absorber at the tip has
mu = m_a / m_1 = 0.1, with m_1 the modal mass of the 1L mode at the tip, from the solver's own
modes (`solver.modes.bare_blade_modes`, the mode normalised to 1 at the absorber's station:
21.42 kg). The root lag moment is then proportional to the modal (tip) displacement: the static
tip compliance of the 1L mode alone, 1 / (m_1 w_1^2), is the beam's L^3 / 3 EI to 1.2e-4
(`test_the_blade_is_nearly_one_mass`).
The "flight states" are the forcing frequencies 0.80, 0.867, ..., 1.20 f_1 (seven, a tip force
of 10 N: the response stays linear).

Why the equivalence is approximate, and the tolerances. Three things separate the search's
optimum from the closed form, and each is checked on its own:

1. The shake analysis runs the blade without absorber too (the moment ratio's baseline), which
   settles only with structural damping: zero damping at a forcing frequency next to 1L never
   reaches a steady state (measured: the march and shooting both fail), so the blade has 2 %
   modal damping on 1L. A damped primary moves the H-infinity optimum (no closed form).
2. The worst case is over seven forcing frequencies, not a continuous band: the search may
   tune the peaks to fall between them, which lowers the damping chosen.
3. The beam is not a point mass (distributed mass, higher modes, the Newmark time step).

The slow naive twin (`two_mass_response`, brute force on a fine grid of designs) is the
two-mass system with exactly 1 and 2: the same seven frequencies, the same primary damping,
the same mu. Its optimum is the reference for the search (3 only): tolerances 0.3 % in
frequency, 3 % in damping, 2 % in the worst-case moment against the twin's ``L k_1 |X_1|``
(the beam's distributed mass). Against Den Hartog (1 and 2 as well) the search is asserted
within 0.5 % and 10 %. The offsets measured are docs/design.md's table, read back here.

Also: a tight stroke limit moves the optimum to more damping and a larger moment, with the
reported excursion within the limit; a cluster search equals the serial one; the trade-off
curve is the Pareto front of the designs; the excursion and the harmonic of a trim design; the
CLI's JSON, table and plot; bad options are usage errors naming the option.
"""

from __future__ import annotations

import csv
import dataclasses
import itertools
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from solver.commands import design_command, trim_command
from solver.design import Design, Evaluation, _state_groups, pareto_front, parse_flight
from solver.dofs import build_dof_map
from solver.modes import bare_blade_modes
from solver.overrides import write_preset
from solver.params import BladeModel, ParameterError, PointMass, StructuralDamping, load_preset
from solver.sweep import Vary
from tests.cli.test_cli import invoke, plain
from tests.stated import DOCS, stated

F0 = 10.0  # N: the tip force of the search (linear response)
DESIGN_MD = DOCS / "design.md"
MU = 0.1  # absorber mass / modal mass of 1L at the tip
ZETA_P = 0.02  # modal damping of the blade's 1L (item 1 of the module docstring)
RATIOS = np.linspace(0.8, 1.2, 7)  # forcing frequencies / f_1


def sdof_blade() -> BladeModel:
    """A nearly single-mass lag blade: 6 m of 1 kg/m, a 20 kg tip mass, 2 elements, 2 % on 1L."""
    model = load_preset("uniform-blade")
    segment = dataclasses.replace(
        model.segments[0], mass_kg_m=1.0, i_lag_kg_m=0.0, i_flap_kg_m=0.005
    )
    return model.with_changes(
        name="sdof-blade",
        segments=(segment,),
        point_masses=(PointMass(20.0, 6.0),),
        n_elements=2,
        damping=StructuralDamping(("1L",), ZETA_P),
    )


@dataclasses.dataclass(frozen=True)
class Case:
    model: BladeModel
    f1_hz: float  # 1L of the bare blade
    modal_mass_kg: float  # of 1L at the tip (mode = 1 there)
    mass_kg: float  # absorber
    forcing_hz: tuple[float, ...]
    length_m: float


@pytest.fixture(scope="module")
def case() -> Case:
    model = sdof_blade()
    omega, phi, labels, _, _ = bare_blade_modes(model)
    k = labels.index("1L")
    tip = build_dof_map(model).node_dof(model.n_elements, "v")
    modal_mass = 1.0 / phi[tip, k] ** 2  # mass-normalised mode scaled to 1 at the tip
    f1 = omega[k] / (2.0 * math.pi)
    forcing = tuple(float(f"{r * f1:.6g}") for r in RATIOS)
    return Case(model, f1, modal_mass, MU * modal_mass, forcing, model.length_m)


def test_the_blade_is_nearly_one_mass(case: Case) -> None:
    """1L holds the tip mass and the static tip compliance (to 2e-4), 2L is 17 times higher."""
    omega, _, labels, _, _ = bare_blade_modes(case.model)
    assert omega[labels.index("2L")] / omega[labels.index("1L")] > 15.0
    compliance = 1.0 / (case.modal_mass_kg * (2.0 * math.pi * case.f1_hz) ** 2)
    ei = case.model.segments[0].ei_lag_nm2
    assert compliance == pytest.approx(case.length_m**3 / (3.0 * ei), rel=2e-4)
    assert 20.0 < case.modal_mass_kg < 20.0 + 0.25 * 6.0  # the tip mass and a share of the beam
    f1, ratio, error, modal_mass = stated(
        DESIGN_MD,
        "2 elements: 1L at (N) Hz, 2L (N) times higher; the 1L mode's static tip compliance is"
        " the beam's to (N)), an absorber at the tip with mu = 0.1 of the 1L modal mass at the"
        " tip ((N) kg,",
    )
    assert f1.holds(case.f1_hz) and modal_mass.holds(case.modal_mass_kg)
    assert ratio.holds(omega[labels.index("2L")] / omega[labels.index("1L")])
    assert error.holds(abs(compliance * 3.0 * ei / case.length_m**3 - 1.0), rel=0.1)


# ----------------------------------------------------------------------- the naive twin
def two_mass_response(
    f_a: np.ndarray, zeta_a: np.ndarray, forcing: np.ndarray, zeta_p: float, mu: float
) -> tuple[np.ndarray, np.ndarray]:
    """Steady amplitudes of the two-mass system per unit static deflection: primary
    ``|X_1| k_1 / F`` and stroke ``|X_2 - X_1| k_1 / F`` (-), frequencies per f_1.

    ``m_1 = 1, k_1 = (2 pi)^2, c_1 = 2 zeta_p 2 pi``; absorber ``m_2 = mu``, ``k_2 = m_2 w_a^2``,
    ``c_2 = 2 zeta_a m_2 w_a``; force on m_1. Broadcasts over the arguments.
    """
    w = 2.0 * np.pi * forcing
    k1, c1 = (2.0 * np.pi) ** 2, 2.0 * zeta_p * 2.0 * np.pi
    wa = 2.0 * np.pi * f_a
    k2, c2 = mu * wa**2, 2.0 * zeta_a * mu * wa
    d2 = k2 - w**2 * mu + 1j * w * c2
    det = (k1 + k2 - w**2 + 1j * w * (c1 + c2)) * d2 - (k2 + 1j * w * c2) ** 2
    x1 = d2 / det
    return np.abs(x1) * k1, np.abs(x1 * w**2 * mu / d2) * k1


def twin_optimum(
    forcing: np.ndarray, zeta_p: float, mu: float, stroke_limit: float = math.inf,
    f_range: tuple[float, float] = (0.80, 1.0), zeta_range: tuple[float, float] = (0.05, 0.6),
) -> tuple[float, float, float, float]:  # fmt: skip
    """Brute force: the design of least worst-case primary amplitude over ``forcing`` (per
    f_1) with worst stroke <= ``stroke_limit`` (per static deflection), on a grid of 0.00025
    f_1 in frequency and 0.2 % in damping: ``(f_a / f_1, zeta_a, J, worst stroke)``."""
    f = np.arange(f_range[0], f_range[1], 0.00025)[:, None]
    z = np.exp(np.arange(math.log(zeta_range[0]), math.log(zeta_range[1]), 0.002))[None, :]
    worst = np.zeros((f.size, z.size))
    worst_stroke = np.zeros_like(worst)
    for w in forcing:
        amp, stroke = two_mass_response(f, z, np.asarray(w), zeta_p, mu)
        np.maximum(worst, amp, out=worst)
        np.maximum(worst_stroke, stroke, out=worst_stroke)
    worst = np.where(worst_stroke <= stroke_limit, worst, np.inf)
    i, j = np.unravel_index(np.argmin(worst), worst.shape)
    return float(f[i, 0]), float(z[0, j]), float(worst[i, j]), float(worst_stroke[i, j])


def den_hartog(mu: float) -> tuple[float, float]:
    """``(f_a / f_1, zeta_a)`` of the closed form (module docstring)."""
    return 1.0 / (1.0 + mu), math.sqrt(3.0 * mu / (8.0 * (1.0 + mu)))


def test_the_two_mass_twin_reproduces_den_hartog() -> None:
    """Undamped primary, a continuous band (2001 frequencies, 0.7-1.3 f_1): the twin's brute
    force optimum is Den Hartog's within 0.05 % in frequency and 1 % in damping (its grid and
    the band's sampling); with 2 % primary damping and the seven frequencies of the search it
    moves by the amounts the module docstring states."""
    f_dh, z_dh = den_hartog(MU)
    f, z, _, _ = twin_optimum(
        np.linspace(0.7, 1.3, 2001), 0.0, MU, f_range=(0.89, 0.93), zeta_range=(0.15, 0.22)
    )
    assert abs(f / f_dh - 1.0) < 5e-4, (f, f_dh)
    assert abs(z / z_dh - 1.0) < 0.01, (z, z_dh)
    f7, z7, _, _ = twin_optimum(RATIOS, ZETA_P, MU)
    assert abs(f7 / f_dh - 1.0) < 0.005
    assert abs(z7 / z_dh - 1.0) < 0.10
    stated_f, stated_z = stated(DESIGN_MD, "| Den Hartog | (N) | (N) | |")
    assert stated_f.holds(f_dh) and stated_z.holds(z_dh)
    df, dz = stated(DESIGN_MD, "| twin (2 %, 7 frequencies) | +(N) % | (N) % | |")
    assert df.holds(100 * (f7 / f_dh - 1), abs_tol=0.01) and dz.holds(
        100 * (z7 / z_dh - 1), abs_tol=0.01
    )


# ----------------------------------------------------------------------------- the search
def _search(case: Case, max_stroke: float, **kwargs: Any) -> dict[str, Any]:
    options: dict[str, Any] = dict(
        analysis="shake", mass=case.mass_kg, force_amplitude=F0,
        force_frequency=",".join(f"{f:.6g}" for f in case.forcing_hz),
        frequency_range=(0.85 * case.f1_hz, 0.97 * case.f1_hz), damping_range=(0.08, 0.4),
        grid="3x3", max_evaluations=20, workers=0,
    )  # fmt: skip
    options.update(kwargs)
    return design_command(case.model, 1, max_stroke, **options)


@pytest.fixture(scope="module")
def free(case: Case) -> dict[str, Any]:
    """The search without an active stroke limit (1 m)."""
    return _search(case, 1.0)


def _static_deflection(case: Case) -> float:
    """F0 / k_1 (m): the twin's unit of displacement."""
    return F0 / (case.modal_mass_kg * (2.0 * math.pi * case.f1_hz) ** 2)


@pytest.mark.slow
def test_the_search_finds_the_tuned_mass_damper_optimum(case: Case, free: dict) -> None:
    """The search's optimum against the twin (same objective; tolerances 0.3 % in frequency,
    3 % in damping, 2 % in the worst moment and its excursion) and Den Hartog's closed form
    (0.5 % and 10 %: the twin's own offset, -6.8 % in damping, plus the search's tolerance).
    Measured (128 steps a forcing period): +0.06 %, -0.3 %, +0.9 %, +0.3 % against the twin;
    +0.10 % and -7.1 % against Den Hartog; 29 designs (9 grid, 20 COBYQA), 203 shake runs."""
    f_dh, z_dh = den_hartog(MU)
    f_tw, z_tw, j_tw, s_tw = twin_optimum(np.array(case.forcing_hz) / case.f1_hz, ZETA_P, MU)
    o = free["optimum"]
    f = o["absorber_frequency_hz"] / case.f1_hz
    z = o["absorber_damping"]
    assert free["feasible"] and o["stage"] == "refine"
    assert abs(f / f_tw - 1.0) < 0.003, (f, f_tw)
    assert abs(z / z_tw - 1.0) < 0.03, (z, z_tw)
    assert o["worst_moment_nm"] == pytest.approx(case.length_m * F0 * j_tw, rel=0.02)
    assert o["worst_excursion_m"] == pytest.approx(_static_deflection(case) * s_tw, rel=0.02)
    assert abs(f / f_dh - 1.0) < 0.005, (f, f_dh)
    assert abs(z / z_dh - 1.0) < 0.10, (z, z_dh)
    # docs/design.md's table, as measured (within what the BLAS kernels move a search by)
    df, dz, dj = stated(DESIGN_MD, "| search vs twin | +(N) % | (N) % | +(N) % (the beam's mass) |")
    assert df.holds(100 * (f / f_tw - 1), abs_tol=0.1) and dz.holds(
        100 * (z / z_tw - 1), abs_tol=0.5
    )
    assert dj.holds(100 * (o["worst_moment_nm"] / (case.length_m * F0 * j_tw) - 1), abs_tol=0.3)
    df, dz = stated(DESIGN_MD, "| search vs Den Hartog | +(N) % | (N) % | |")
    assert df.holds(100 * (f / f_dh - 1), abs_tol=0.1) and dz.holds(
        100 * (z / z_dh - 1), abs_tol=0.5
    )
    designs, runs, _, _ = stated(
        DESIGN_MD,
        "The free search spends (N) designs ((N) shake runs), the constrained one (N) ((N)).",
    )
    assert designs.holds(free["evaluations"], abs_tol=3) and runs.holds(free["runs"], abs_tol=21)
    # the optimum is the best of everything evaluated, and it was worth refining
    ran = [d for d in free["designs"] if not d["error"]]
    assert o["worst_moment_nm"] == min(d["worst_moment_nm"] for d in ran)
    best_grid = min(d["worst_moment_nm"] for d in ran if d["stage"] == "grid")
    assert o["worst_moment_nm"] < best_grid
    # worst state and excursion as defined: the largest over the states, pp / 2 here
    states = o["states"]
    assert o["worst_moment_nm"] == max(s["moment_nm"] for s in states)
    for s in states:
        assert s["excursion_m"] == pytest.approx(0.5 * s["stroke_peak_to_peak_m"], rel=1e-12)
        assert 0.0 < s["moment_ratio"]


@pytest.mark.slow
def test_a_tight_stroke_limit_moves_the_optimum_to_more_damping(case: Case, free: dict) -> None:
    """A limit of 90 % of the free optimum's excursion: the search's optimum keeps within it
    (every state), takes more damping (x1.1 at least) and a larger worst moment, and is the
    twin's optimum under the same limit: frequency within 0.5 %, damping within 3 %, moment
    within 2 % (measured +0.1 %, +0.1 %, +1.0 % at 128 steps a period; the twin's damping
    there is 1.27 times the free optimum's). The trade-off curve rises monotonically as the
    allowed stroke shrinks."""
    limit = 0.9 * free["optimum"]["worst_excursion_m"]
    # 40 designs: with 20 the constrained search stops on the way, where round-off (the BLAS
    # kernels) decides how far it got (+2.3 % under OpenBLAS's Prescott kernels, +0.9 % here)
    tight = _search(case, limit, max_evaluations=40)
    o, o_free = tight["optimum"], free["optimum"]
    assert tight["feasible"]
    assert o["worst_excursion_m"] <= limit
    assert all(s["excursion_m"] <= limit for s in o["states"])
    assert o["absorber_damping"] > 1.1 * o_free["absorber_damping"]
    assert o["worst_moment_nm"] > o_free["worst_moment_nm"]
    f_tw, z_tw, j_tw, _ = twin_optimum(
        np.array(case.forcing_hz) / case.f1_hz,
        ZETA_P,
        MU,
        stroke_limit=limit / _static_deflection(case),
    )
    assert abs(o["absorber_frequency_hz"] / case.f1_hz / f_tw - 1.0) < 0.005
    assert abs(o["absorber_damping"] / z_tw - 1.0) < 0.03
    assert o["worst_moment_nm"] == pytest.approx(case.length_m * F0 * j_tw, rel=0.02)
    # docs/design.md's table, as measured (within what the BLAS kernels move a search by)
    df, dz, times, dj = stated(
        DESIGN_MD,
        "| search, stroke limited to 90 % (a budget of 40) | vs the twin's constrained optimum:"
        " +(N) % | within (N) % ((N) x the free damping) | +(N) % |",
    )
    assert df.holds(100 * (o["absorber_frequency_hz"] / case.f1_hz / f_tw - 1), abs_tol=0.1)
    assert abs(100 * (o["absorber_damping"] / z_tw - 1)) <= dz + dz.resolution
    assert times.holds(z_tw / o_free["absorber_damping"], rel=0.01)
    assert dj.holds(100 * (o["worst_moment_nm"] / (case.length_m * F0 * j_tw) - 1), abs_tol=0.3)
    *_, designs, runs = stated(
        DESIGN_MD,
        "The free search spends (N) designs ((N) shake runs), the constrained one (N) ((N)).",
    )
    assert designs.holds(tight["evaluations"], abs_tol=3) and runs.holds(tight["runs"], abs_tol=21)
    # the trade-off curve: by increasing excursion, decreasing moment
    front = tight["pareto"]
    assert all(
        a["worst_excursion_m"] < b["worst_excursion_m"] for a, b in itertools.pairwise(front)
    )
    assert all(a["worst_moment_nm"] > b["worst_moment_nm"] for a, b in itertools.pairwise(front))


@pytest.mark.slow
def test_a_cluster_search_equals_the_serial_one(case: Case) -> None:
    """Two forcing frequencies, a 2x2 grid and 3 refinement designs on a LocalCluster of two
    workers (made once by the search, every batch through `solver.sweep.run_sweep` at its
    address) give the serial search's table, ==."""
    kwargs: dict[str, Any] = dict(
        force_frequency=f"{case.forcing_hz[1]:.6g},{case.forcing_hz[4]:.6g}", grid="2x2",
        max_evaluations=3,
    )  # fmt: skip
    serial = _search(case, 1.0, **kwargs)
    cluster = _search(case, 1.0, workers=2, **kwargs)
    assert serial["evaluations"] == 4 + 3
    assert cluster["designs"] == serial["designs"]
    assert cluster["optimum"] == serial["optimum"]


# ------------------------------------------------------------------------- small pieces
def _evaluation(moment: float, excursion: float, error: str = "") -> Evaluation:
    state = {"state": {"force_frequency": 5.0}, "moment_nm": moment, "excursion_m": excursion,
             "stroke_peak_to_peak_m": 2 * excursion, "offset_mean_m": 0.0, "moment_ratio": None,
             "error": error}  # fmt: skip
    return Evaluation(Design(5.0, 0.1), "grid", [state], error)


def test_the_trade_off_curve_is_the_pareto_front() -> None:
    """Against a naive dominance filter on 200 random designs (and a failed one, left out):
    the front holds exactly the designs no other beats in both excursion and moment."""
    rng = np.random.default_rng(1)
    evaluations = [_evaluation(float(m), float(e)) for m, e in rng.uniform(1, 2, (200, 2))]
    evaluations.append(_evaluation(math.nan, math.nan, error="failed"))
    front = pareto_front(evaluations)
    naive = [
        a for a in evaluations[:-1]
        if not any(
            b.worst_excursion_m <= a.worst_excursion_m and b.worst_moment_nm <= a.worst_moment_nm
            and (b.worst_excursion_m, b.worst_moment_nm) != (a.worst_excursion_m, a.worst_moment_nm)
            for b in evaluations[:-1]
        )
    ]  # fmt: skip
    assert sorted(map(id, front)) == sorted(map(id, naive))
    assert [e.worst_excursion_m for e in front] == sorted(e.worst_excursion_m for e in front)


def test_states_and_their_groups() -> None:
    """A product of states runs as one sweep grid, paired states one by one; ``--flight``
    names: short, option, preset path."""
    product = [{"advance_ratio": mu, "thrust_coefficient": ct} for mu in (0.1, 0.2)
               for ct in (0.005, 0.006, 0.007)]  # fmt: skip
    assert _state_groups(product) == [
        [Vary("advance_ratio", (0.1, 0.2)), Vary("thrust_coefficient", (0.005, 0.006, 0.007))]
    ]
    paired = [{"advance_ratio": 0.1, "thrust_coefficient": 0.005},
              {"advance_ratio": 0.2, "thrust_coefficient": 0.007}]  # fmt: skip
    assert _state_groups(paired) == [
        [Vary("advance_ratio", (0.1,)), Vary("thrust_coefficient", (0.005,))],
        [Vary("advance_ratio", (0.2,)), Vary("thrust_coefficient", (0.007,))],
    ]
    assert parse_flight("mu=0.1,ct=0.006", "trim") == {
        "advance_ratio": 0.1, "thrust_coefficient": 0.006,
    }  # fmt: skip
    assert parse_flight("flight.beta_1c_deg=-1,shaft_angle_deg=-2", "trim") == {
        "beta1c_deg": -1.0, "shaft_angle_deg": -2.0,
    }  # fmt: skip
    assert parse_flight("f=5.5", "shake") == {"force_frequency": 5.5}
    for bad, match in (("mu=0.1", "not a state of --analysis shake"),
                       ("absorber_damping=0.1", "not a state"), ("mu=x", "not a number"),
                       ("mu", "KEY=VALUE")):  # fmt: skip
        with pytest.raises(ParameterError, match=match):
            parse_flight(bad, "shake" if "shake" in match else "trim")


@pytest.mark.slow
def test_a_trim_design_reports_the_harmonic_and_the_excursion() -> None:
    """One design, one flight state (two trims): the worst moment is the trim's n/rev root
    lag moment (== `trim_command` run directly, both cold starts), for n = 1 and 2, and the
    excursion is |mean position - cavity centre| + stroke / 2 of that trim; the same with the
    state's thrust target given."""
    preset, centre = "stiff-inplane-1rev-absorber", 0.01
    direct = trim_command(preset, advance_ratio=0.15, absorber_frequency=6.6, absorber_damping=0.05)
    assert direct["converged"]
    for n in (1, 2):
        data = design_command(
            preset, n, 0.3, flight=["mu=0.15"], frequency_range="6.5:6.7",
            damping_range="0.04:0.0625",
            grid="1x1", max_evaluations=0, workers=0, cavity_centre=centre,
        )  # fmt: skip
        o = data["optimum"]
        assert (o["absorber_frequency_hz"], o["absorber_damping"]) == (
            6.6,
            pytest.approx(0.05, rel=1e-12),
        )
        assert o["worst_moment_nm"] == direct["root_lag_moment_harmonics"][str(n)]
        stroke, mean = direct["absorber_stroke_peak_to_peak"], direct["absorber_offset_mean"]
        assert o["worst_excursion_m"] == pytest.approx(abs(mean - centre) + 0.5 * stroke, rel=1e-12)
        assert mean < 0.0  # behind the pitch axis: the centrifugal offset of Sec. IV-B
    # a state with a thrust target (the preset's own C_T): the trim's row kept its target, not
    # the achieved C_T, so the design finds it (every design was "not run" before)
    data = design_command(
        preset, 1, 0.3, flight=["mu=0.15,ct=0.006"], frequency_range="6.5:6.7",
        damping_range="0.04:0.0625", grid="1x1", max_evaluations=0, workers=0,
    )  # fmt: skip
    assert data["optimum"]["worst_moment_nm"] == direct["root_lag_moment_harmonics"]["1"]


# ---------------------------------------------------------------------------------- the CLI
def test_the_cli_writes_json_table_and_plot(tmp_path: Path, case: Case) -> None:
    preset = tmp_path / "sdof.toml"
    write_preset(case.model, preset)
    out, figure = tmp_path / "designs.csv", tmp_path / "tradeoff.png"
    result = invoke(
        "design", str(preset), "--analysis", "shake", "--harmonic", "1", "--max-stroke", "0.01",
        "--mass", f"{case.mass_kg:.6g}", "--force-amplitude", "10", "--force-frequency",
        f"{case.forcing_hz[1]:.6g},{case.forcing_hz[4]:.6g}", "--grid", "2x2",
        "--max-evaluations", "0", "--workers", "0", "--out", str(out), "--plot", str(figure),
        "--json",
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert set(data) == {
        "preset", "analysis", "harmonic", "max_stroke_m", "absorber_mass_kg", "cavity_centre_m",
        "states", "search", "optimum", "feasible", "pareto", "designs", "refinement", "runs",
        "evaluations", "interrupted", "notes", "wall_time_s", "out", "plot",
    }  # fmt: skip
    assert set(data["optimum"]) == {
        "absorber_frequency_hz", "absorber_damping", "absorber_chord_offset_m",
        "worst_moment_nm", "worst_excursion_m", "stroke_peak_to_peak_m", "worst_state",
        "stage", "states", "absorber_on_stop_fraction",
    }  # fmt: skip
    assert data["evaluations"] == 4 and data["runs"] == 8 and len(data["states"]) == 2
    with out.open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 4
    assert sum(r["optimum"] == "True" for r in rows) == 1
    for state in data["optimum"]["states"]:  # the table's columns of the optimum's states
        label = ",".join(f"{k}={v:g}" for k, v in state["state"].items())
        best = next(r for r in rows if r["optimum"] == "True")
        for key in ("moment_nm", "excursion_m", "stroke_peak_to_peak_m", "offset_mean_m"):
            assert float(best[f"{key}[{label}]"]) == state[key]
        # shake: no end stops in the nonrotating runs, no fraction
        assert state["absorber_on_stop_fraction"] is None
        assert best[f"absorber_on_stop_fraction[{label}]"] == ""
    on_front = [r for r in rows if r["pareto"] == "True"]
    assert len(on_front) == len(data["pareto"])
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and figure.stat().st_size > 10_000
    human = invoke(
        "design", str(preset), "--analysis", "shake", "--harmonic", "1", "--max-stroke", "1e-6",
        "--mass", "2", "--force-amplitude", "10", "--force-frequency", "5", "--grid", "1x1",
        "--max-evaluations", "0", "--workers", "0",
    )  # fmt: skip
    assert human.exit_code == 1  # nothing fits a 1 um cavity: said, and status 1
    assert "NO DESIGN FITS" in human.output and "--max-stroke" in plain(human.output)


@pytest.mark.parametrize(
    ("args", "option"),
    [
        (["--harmonic", "2", "--analysis", "shake", "--mass", "2"], "--harmonic"),
        (["--harmonic", "0"], "--harmonic"),
        (["--max-stroke", "-0.1"], "--max-stroke"),
        (["--mass", "0"], "--mass"),
        (["--analysis", "fly"], "--analysis"),
        (["--frequency-range", "7:6"], "--frequency-range"),
        (["--frequency-range", "6"], "--frequency-range"),
        (["--damping-range", "0:0.3"], "--damping-range"),
        (["--grid", "0"], "--grid"),
        (["--grid", "3x3x3"], "--grid"),
        (["--max-evaluations", "-1"], "--max-evaluations"),
        (["--flight", "zz=1"], "--flight"),
        (["--flight", "mu=0.1", "--advance-ratio", "0.2"], "--flight"),
        (["--advance-ratio", "0.1,x"], "--advance-ratio"),
        (["--advance-ratio", "1.5"], "--advance-ratio"),
        (["--force-frequency", "5"], "--force-frequency"),
        (["--offset-range", "0.01:0.02", "--analysis", "shake"], "--offset-range"),
        (["--out", "designs.txt"], "--out"),
        (["--plot", "tradeoff.gif"], "--plot"),
        (["--workers", "-1"], "--workers"),
    ],
)
def test_bad_options_are_usage_errors(args: list[str], option: str) -> None:
    """Refused before any run (exit 2), the message naming the option."""
    base = {"--harmonic": "1", "--max-stroke": "0.1"}
    given = dict(zip(args[::2], args[1::2], strict=True))
    merged = [x for k, v in ({**base, **given}).items() for x in (k, v)]
    if given.get("--flight") and "--advance-ratio" in given:
        merged = [*[x for k, v in base.items() for x in (k, v)], *args]
    if "--workers" not in given:
        merged += ["--workers", "0"]
    result = invoke("design", "stiff-inplane-1rev-absorber", *merged)
    assert result.exit_code == 2, result.output
    assert option in plain(result.output), result.output


def test_a_preset_without_absorber_needs_the_mass() -> None:
    result = invoke("design", "uniform-blade", "--analysis", "shake", "--harmonic", "1",
                    "--max-stroke", "0.1")  # fmt: skip
    assert result.exit_code == 2 and "--mass" in plain(result.output)
