"""Paper Sec. IV: the embedded chordwise absorber on the trimmed rotor in forward flight.

Reference: the paper's statements in Sec. IV-B to IV-D (quoted in each test with its figure);
the figures themselves are not in the text we have, so each claim is checked as stated
("about 6.6 Hz", "about 50 %", "changes little", "strong influence"), with the tolerance
written beside it and the number our model gives. Paper against ours, the reasons for the
differences and the choices the paper leaves open (shaft angle -1 deg, sea-level air, the
inflow coupling): docs/section-iv.md.

Every case is a ``rotor-sim trim`` (`tests.reference.section4_cases`) at 1 deg azimuth step,
trimmed to C_T within 1e-5, both tilts within 0.01 deg and periodic (the defaults); the moment
ratio is the absorber blade's n/rev root lag moment over the baseline blade's at the same
flight state (Sec. IV-A). A module-scoped cache runs each distinct trim once (about 60
trims).

The figures our model gives are docs/section-iv.md's (its table and sections), read back here
as printed (`tests.stated`): a 1/rev ratio within 0.4 %, a 1/rev moment within 0.2 %, a
position or stroke within 0.5 % (what repeated trims within the tolerances move them by), the
small 2/rev residuals within 5 %; a spread or percentage change of such figures within the
sum of its terms' tolerances.

Two flight states with the 1/rev absorber at 1 % damping (mu 0.10, beta_1s = -2 deg) did not
trim with the first trim loop (its Jacobian's thrust row divided by a momentum-inflow
feedback swung the collective by the 2 deg step limit every revolution); they are in the
sweeps now, and `test_the_1rev_absorber_trims_at_low_speed_and_negative_lateral_tilt` keeps
them trimming.
"""

from __future__ import annotations

import itertools

import pytest

from tests.reference.section4_cases import (
    ABSORBER_1REV,
    ABSORBER_2REV,
    CHORD_M,
    TrimCache,
    squared_parabola_minimum,
    tip_moment_of_offset,
)
from tests.stated import DOCS, Figure, stated

pytestmark = pytest.mark.slow

SECTION_IV = DOCS / "section-iv.md"
ONE_PERCENT = {"absorber_damping": 0.01}  # Sec. IV-B: 6.6 Hz (the preset's), 1 % damping


@pytest.fixture(scope="module")
def rotor() -> TrimCache:
    """The trims of this module, each run once (the baselines above all)."""
    return TrimCache()


# ------------------------------------------------------------------- B. the 1/rev absorber
RATIO_1REV = 4e-3  # relative spread of a 1/rev moment ratio over repeated trims
MOMENT_1REV = 2e-3  # of a 1/rev moment
POSITION = 5e-3  # of the absorber's mean position and stroke
RESIDUAL_2REV = 0.05  # of the 2/rev residuals of the 2/rev absorber and their ratios


def _row(pattern: str) -> tuple[Figure, ...]:
    return stated(SECTION_IV, pattern)


def test_fig18_the_1rev_absorber_is_tuned_near_6_6_hz(rotor: TrimCache) -> None:
    """Fig. 18, 5 % absorber damping: "the nonrotating tuning frequency of the absorber f_a0
    is about 6.6 Hz".

    Paper: 6.6 Hz. Ours: the vertex of the parabola through the squared 1/rev moments at the
    three best of 6.0-7.2 Hz. Tolerance: 0.2 Hz, the sweep's spacing (the trims repeat the
    1/rev moment to 0.2 %, which moves the vertex by < 0.01 Hz). Also: the ratio rises on
    both sides (the sweep brackets one minimum).
    """
    frequencies = [6.0, 6.2, 6.4, 6.6, 6.8, 7.0, 7.2]
    ratios = [
        rotor.ratio(ABSORBER_1REV, 1, absorber_frequency=f, absorber_damping=0.05)
        for f in frequencies
    ]
    best = min(range(len(ratios)), key=ratios.__getitem__)
    assert all(a > b for a, b in itertools.pairwise(ratios[: best + 1])), ratios
    assert all(a < b for a, b in itertools.pairwise(ratios[best:])), ratios
    tuned = squared_parabola_minimum(frequencies, ratios)
    assert abs(tuned - 6.6) <= 0.2, (tuned, ratios)
    tuned_hz, at_6_6, difference_hz = _row(
        "| 1/rev absorber tuning, 5 % damping (Fig. 18) | about 6.6 Hz | (N) Hz (ratio (N) at"
        " 6.6 Hz) | (N) Hz |"
    )
    assert tuned_hz.holds(tuned, abs_tol=0.01), tuned
    assert difference_hz.holds(tuned - 6.6, abs_tol=0.01), tuned
    assert at_6_6.holds(ratios[frequencies.index(6.6)], rel=RATIO_1REV)


def test_fig19_21_the_1rev_absorber_halves_the_1rev_moment(rotor: TrimCache) -> None:
    """Figs. 19, 21: "Working with a 1 % critical damping, the absorber can absorb about 50 %
    of the 1/rev lagwise root bending moment".

    Paper: ratio about 0.50. Tolerance: 0.40-0.60. Also the stroke the docs state.
    """
    ratio = rotor.ratio(ABSORBER_1REV, 1, **ONE_PERCENT)
    assert 0.40 <= ratio <= 0.60, ratio
    stated_ratio, absorber_nm, baseline_nm = _row(
        "| 1/rev ratio, 6.6 Hz, 1 % (Figs. 19, 21) | about 0.50 | (N) ((N) / (N) N m) |"
    )
    assert stated_ratio.holds(ratio, rel=RATIO_1REV)
    trimmed = rotor.trimmed(ABSORBER_1REV, **ONE_PERCENT)
    assert absorber_nm.holds(trimmed.harmonic(1), rel=MOMENT_1REV)
    assert baseline_nm.holds(rotor.baseline().harmonic(1), rel=MOMENT_1REV)
    stroke_m, percent = _row(
        "| absorber stroke peak to peak, 1 % (Fig. 21) | not given in the text | (N) m ((N) %"
        " chord) |"
    )
    assert trimmed.stroke_peak_to_peak is not None
    assert stroke_m.holds(trimmed.stroke_peak_to_peak, rel=POSITION)
    assert percent.holds(100.0 * trimmed.stroke_peak_to_peak / CHORD_M, rel=POSITION)


def test_fig20_the_absorber_sits_behind_the_pitch_axis(rotor: TrimCache) -> None:
    """Fig. 20: "there is a large static backward movement of the absorber at about 10-15 %
    chord length" (6.6 Hz, 1 % damping; the absorber starts on the pitch axis).

    Paper: 10-15 % chord backward. Ours is smaller: this asserts the model's own value, 9.1
    +- 0.5 % chord (repeat trims and the 2 deg step move it by < 0.05 % chord; the unstated
    shaft angle moves it by 0.4 % chord per degree). Why, and what sets it (the pitched chord
    of the coned tip, growing as C_T^2): docs/section-iv.md, tested here against the C_T^2
    law within 5 %.
    """
    offset = rotor.trimmed(ABSORBER_1REV, **ONE_PERCENT).offset_mean
    assert offset is not None
    backward = -offset / CHORD_M
    assert abs(backward - 0.091) <= 0.005, backward
    percent, metres = _row(
        "| static absorber offset, 1 % (Fig. 20) | 10-15 % chord backward | (N) % ((N) m) |"
    )
    assert percent.holds(100.0 * backward, rel=POSITION) and metres.holds(offset, rel=POSITION)
    offsets = []
    for c_t in (0.004, 0.006, 0.008):
        y = rotor.trimmed(ABSORBER_1REV, thrust_coefficient=c_t, **ONE_PERCENT).offset_mean
        assert y is not None
        offsets.append(y)
    *stated_offsets, low, high, law_low, law_high = _row(
        "(N) / (N) / (N) m at C_T 0.004 / 0.006 / 0.008, (N) / 1 / (N) times the default"
        " state's against (C_T / 0.006)^2 = (N) / 1 / (N)"
    )
    for figure, y in zip(stated_offsets, offsets, strict=True):
        assert figure.holds(y, rel=POSITION), (figure, y)
    scaled = (offsets[0] / offsets[1], offsets[2] / offsets[1])
    law = ((0.004 / 0.006) ** 2, (0.008 / 0.006) ** 2)
    assert low.holds(scaled[0], rel=2 * POSITION) and high.holds(scaled[1], rel=2 * POSITION)
    assert law_low.holds(law[0]) and law_high.holds(law[1])
    for s, c in zip(scaled, law, strict=True):
        assert abs(s / c - 1.0) <= 0.05, (scaled, law)
    y_low, y_high, p_low, p_high = _row("| C_T 0.004 / 0.008 | (N) / (N) m | (N) / (N) |")
    assert y_low.holds(offsets[0], rel=POSITION) and y_high.holds(offsets[2], rel=POSITION)
    assert p_low.holds(-100 * offsets[0] / CHORD_M, rel=POSITION)
    assert p_high.holds(-100 * offsets[2] / CHORD_M, rel=POSITION)
    shipped_m, shipped_percent = _row(
        "| as shipped (shaft angle -1 deg, rho 1.225) | (N) m | (N) |"
    )
    assert shipped_m.holds(offset, rel=POSITION)
    assert shipped_percent.holds(100.0 * backward, rel=POSITION)


DAMPINGS = (0.0, 0.005, 0.01, 0.02, 0.05, 0.10, 0.20)


def test_fig19_20_damping_raises_the_moment_and_lowers_the_stroke(rotor: TrimCache) -> None:
    """Figs. 19-20 (6.6 Hz): "with the increase in the damping, the lagwise root bending
    moment increases and the peak values of the displacement of the absorber decrease".

    Paper: both monotone in damping. Asserted over 0-20 %: the ratio strictly increasing, above
    1 at 20 % (the absorber blade then carries more 1/rev moment than the baseline); the stroke
    peak to peak strictly decreasing from 1 % up (below, it is flat within the trims'
    spread, as docs/section-iv.md says).
    """
    ratios, strokes = [], []
    for damping in DAMPINGS:
        ratios.append(rotor.ratio(ABSORBER_1REV, 1, absorber_damping=damping))
        stroke = rotor.trimmed(ABSORBER_1REV, absorber_damping=damping).stroke_peak_to_peak
        assert stroke is not None
        strokes.append(stroke)
    assert all(b > a for a, b in itertools.pairwise(ratios)), ratios
    assert ratios[-1] > 1.0, ratios
    from_one = strokes[DAMPINGS.index(0.01) :]
    assert all(b < a for a, b in itertools.pairwise(from_one)), strokes
    listed = "0 / 0.5 / 1 / 2 / 5 / 10 / 20 %: " + " / ".join(["(N)"] * len(DAMPINGS))
    stated_ratios = _row(f"| damping raises the ratio (Fig. 19) | monotone | {listed} |")
    stated_strokes = _row(f"| damping lowers the stroke (Fig. 20) | monotone | {listed} m |")
    for figure, value in zip(stated_ratios, ratios, strict=True):
        assert figure.holds(value, rel=RATIO_1REV), (figure, value)
    for figure, value in zip(stated_strokes, strokes, strict=True):
        assert figure.holds(value, rel=POSITION), (figure, value)


def test_fig23_moving_the_absorber_forward_slightly_lowers_the_moment(rotor: TrimCache) -> None:
    """Fig. 23 (6.6 Hz, 1 %): "moving the absorber forward in the chordwise direction (toward
    the leading edge) could slightly decrease the lagwise root bending moment".

    Paper: a slight decrease. Ours, initial offset 0 / +0.01 / +0.02 m (0 / 2.5 / 5 % chord
    ahead of the pitch axis). Asserted: strictly decreasing, by less than 10 % over the 5 %
    chord ("slightly"). Offsets behind the pitch axis are amplified by the centrifugal force
    (docs/section-iv.md).
    """
    moments = [
        rotor.trimmed(ABSORBER_1REV, absorber_chord_offset=y, **ONE_PERCENT).harmonic(1)
        for y in (0.0, 0.01, 0.02)
    ]
    assert all(b < a for a, b in itertools.pairwise(moments)), moments
    assert moments[-1] > 0.90 * moments[0], moments
    *stated_moments, change = _row(
        "initial offset 0 / +0.01 / +0.02 m: (N) / (N) / (N) N m | agrees | (N) % for 5 % chord"
        " forward"
    )
    for figure, value in zip(stated_moments, moments, strict=True):
        assert figure.holds(value, rel=MOMENT_1REV), (figure, value)
    assert change.holds(100.0 * (moments[-1] / moments[0] - 1.0), abs_tol=100 * 2 * MOMENT_1REV)


def _ratio_spread(rotor: TrimCache, cases: list[dict[str, float]]) -> tuple[float, list[float]]:
    ratios = [rotor.ratio(ABSORBER_1REV, 1, **ONE_PERCENT, **case) for case in cases]
    return max(ratios) - min(ratios), ratios


SPEEDS = [{"advance_ratio": mu} for mu in (0.10, 0.15, 0.20, 0.25)]
THRUSTS = [{"thrust_coefficient": c} for c in (0.004, 0.006, 0.008)]
TILTS = [
    {"beta1c_deg": -2.0},
    {"beta1c_deg": -1.0},
    {"beta1c_deg": 1.0},
    {"beta1c_deg": 2.0},
    {"beta1s_deg": -2.0},
    {"beta1s_deg": -1.0},
    {"beta1s_deg": 1.0},
    {"beta1s_deg": 2.0},
]
TRIM_STATES = [*TILTS, {}]
SPREAD_1REV = 2 * RATIO_1REV * 0.6  # a difference of two ratios below 0.6


def test_fig25_26_forward_speed_and_thrust_change_the_1rev_absorber_little(
    rotor: TrimCache,
) -> None:
    """Figs. 25-26 (6.6 Hz, 1 %): "the moments change little with the increase of the forward
    speed" and "the lagwise root bending moment changes little with the increase of the
    thrust" (each ratio against its own baseline at the same flight state).

    Paper: little change. Tolerance: every ratio within 0.40-0.60 and each spread below 0.06,
    while the baseline moments change (their changes as the docs state).
    """
    rows = {
        "speed": "| speed (Fig. 25) | changes little | mu 0.10 / 0.15 / 0.20 / 0.25: (N) / (N) /"
        " (N) / (N) | agrees | spread (N) while the baseline moment changes (N) % ((N)-(N) N m)",
        "thrust": "| thrust (Fig. 26) | changes little | C_T 0.004 / 0.006 / 0.008: (N) / (N) /"
        " (N) | agrees | spread (N) while the baseline moment grows (N) times",
    }
    for name, cases in (("speed", SPEEDS), ("thrust", THRUSTS)):
        spread, ratios = _ratio_spread(rotor, cases)
        assert all(0.40 <= r <= 0.60 for r in ratios), (cases, ratios)
        assert spread < 0.06, (cases, ratios)
        figures = _row(rows[name])
        for figure, value in zip(figures, ratios, strict=False):
            assert figure.holds(value, rel=RATIO_1REV), (name, figure, value)
        baselines = [rotor.baseline(**case).harmonic(1) for case in cases]
        assert figures[len(cases)].holds(spread, abs_tol=SPREAD_1REV), (name, spread)
        low, high = min(baselines), max(baselines)
        if name == "speed":
            change, stated_low, stated_high = figures[len(cases) + 1 :]
            assert change.holds(100.0 * (high / low - 1.0), abs_tol=100 * 2 * MOMENT_1REV)
            assert stated_low.holds(low, rel=MOMENT_1REV), low
            assert stated_high.holds(high, rel=MOMENT_1REV), high
        else:
            assert figures[-1].holds(baselines[-1] / baselines[0], rel=2 * MOMENT_1REV)


def test_fig27_the_trim_state_changes_the_1rev_absorber_strongly(rotor: TrimCache) -> None:
    """Fig. 27 (6.6 Hz, 1 %; beta_1c or beta_1s non-zero, the other zero): "the trim states
    have a strong influence on the ability of the absorber. In large load states, the
    absorber works well and could reduce about 50 % of the baseline load."

    Paper: strong influence; about 0.5 in large load states. Asserted: the spread is at least
    three times the larger of speed's and thrust's, and in the largest load state (beta_1c =
    +2 deg) the ratio is within 0.40-0.60 as at the default state.
    """
    spread, ratios = _ratio_spread(rotor, TRIM_STATES)
    calm = max(_ratio_spread(rotor, SPEEDS)[0], _ratio_spread(rotor, THRUSTS)[0])
    assert spread >= 3.0 * calm, (ratios, calm)
    largest = max(TRIM_STATES, key=lambda case: rotor.baseline(**case).harmonic(1))
    assert largest == {"beta1c_deg": 2.0}, largest
    at_largest = rotor.ratio(ABSORBER_1REV, 1, **ONE_PERCENT, **largest)
    assert 0.40 <= at_largest <= 0.60
    *tilt_ratios, stated_spread, stated_calm, load_knm, stated_at_largest = _row(
        "beta_1c -2 / -1 / +1 / +2 deg: (N) / (N) / (N) / (N); beta_1s -2 / -1 / +1 / +2 deg:"
        " (N) / (N) / (N) / (N) | agrees | spread (N) against (N) for speed and for thrust;"
        " the largest load state (beta_1c +2, (N) kN m) gives (N) |"
    )
    for figure, case in zip(tilt_ratios, TILTS, strict=True):
        assert figure.holds(rotor.ratio(ABSORBER_1REV, 1, **ONE_PERCENT, **case), rel=RATIO_1REV)
    assert stated_spread.holds(spread, abs_tol=SPREAD_1REV)
    for cases in (SPEEDS, THRUSTS):
        assert stated_calm.holds(_ratio_spread(rotor, cases)[0], abs_tol=SPREAD_1REV)
    assert load_knm.holds(rotor.baseline(**largest).harmonic(1) / 1e3, rel=MOMENT_1REV)
    assert stated_at_largest.holds(at_largest, rel=RATIO_1REV)


def test_the_choices_the_paper_leaves_open_move_the_offset_not_the_ratio(
    rotor: TrimCache,
) -> None:
    """docs/section-iv.md, "What the paper leaves unstated": the shaft angle and the air
    density, which the paper does not give, move the static offset (Fig. 20) by up to 1 % chord
    and the 1/rev ratio by up to 0.01. Asserted: the figures as stated, and every ratio within
    0.02 of the shipped state's."""
    angles = (2.0, 0.0, -2.0, -3.0)
    offsets = []
    for angle in angles:
        y = rotor.trimmed(ABSORBER_1REV, shaft_angle_deg=angle, **ONE_PERCENT).offset_mean
        assert y is not None
        offsets.append(y)
    figures = _row(
        "| shaft angle +2 / 0 / -2 / -3 deg | (N) / (N) / (N) / (N) m | (N) / (N) / (N) / (N) |"
    )
    for metres, percent, y in zip(figures[:4], figures[4:], offsets, strict=True):
        assert metres.holds(y, rel=POSITION) and percent.holds(-100 * y / CHORD_M, rel=POSITION)
    thin = rotor.trimmed(ABSORBER_1REV, air_density=1.0, **ONE_PERCENT).offset_mean
    assert thin is not None
    metres, percent = _row("| rho 1.0 kg/m^3 (same C_T) | (N) m | (N) |")
    assert metres.holds(thin, rel=POSITION) and percent.holds(-100 * thin / CHORD_M, rel=POSITION)
    shipped = rotor.ratio(ABSORBER_1REV, 1, **ONE_PERCENT)
    ratios = [
        rotor.ratio(ABSORBER_1REV, 1, shaft_angle_deg=a, **ONE_PERCENT) for a in (0.0, -2.0, -3.0)
    ]
    stated_ratios = _row("(1/rev (N) / (N) / (N) / (N) at 0 / -1 / -2 / -3 deg)")
    for figure, value in zip(stated_ratios, [ratios[0], shipped, *ratios[1:]], strict=True):
        assert figure.holds(value, rel=RATIO_1REV), (figure, value)
    (thin_ratio,) = _row("rho 1.0 lowers the 1/rev ratio to (N).")
    rho_ratio = rotor.ratio(ABSORBER_1REV, 1, air_density=1.0, **ONE_PERCENT)
    assert thin_ratio.holds(rho_ratio, rel=RATIO_1REV)
    assert all(abs(r - shipped) <= 0.02 for r in [*ratios, rho_ratio]), (ratios, rho_ratio)


# ------------------------------------------------------------------- C. the 2/rev absorber
def test_fig28_the_2rev_absorber_is_tuned_near_10_5_hz(rotor: TrimCache) -> None:
    """Fig. 28, 5 % damping: "At the tuning frequency 10.5 Hz, the absorber can absorb about
    94 % of the 2/rev lagwise root bending moment".

    Paper: optimum 10.5 Hz, ratio about 0.06 there. Ours: the vertex of the squared 2/rev
    moments at the three best of 10.0-11.25 Hz. Tolerances: the optimum within 0.3 Hz of
    10.5 Hz, the ratio at 10.5 Hz at most 0.10 and the best swept ratio at most 0.06.
    """
    frequencies = [10.0, 10.25, 10.5, 10.75, 11.0, 11.25]
    ratios = [
        rotor.ratio(ABSORBER_2REV, 2, absorber_frequency=f, absorber_damping=0.05)
        for f in frequencies
    ]
    tuned = squared_parabola_minimum(frequencies, ratios)
    assert abs(tuned - 10.5) <= 0.3, (tuned, ratios)
    assert ratios[frequencies.index(10.5)] <= 0.10, ratios
    assert min(ratios) <= 0.06, ratios
    tuned_hz, difference_hz, percent = _row(
        "| 2/rev absorber tuning, 5 % (Fig. 28) | 10.5 Hz | (N) Hz | +(N) Hz (+(N) %) |"
    )
    # the vertex of residuals that repeat to 5 %: within 0.02 Hz
    assert tuned_hz.holds(tuned, abs_tol=0.02) and difference_hz.holds(tuned - 10.5, abs_tol=0.02)
    assert percent.holds(100.0 * (tuned / 10.5 - 1.0), abs_tol=0.2)
    stated_ratio, absorber_nm, baseline_nm, absorbed = _row(
        "| about 0.06 (94 % absorbed) | (N) ((N) / (N) N m, (N) %) |"
    )
    at_10_5 = ratios[frequencies.index(10.5)]
    assert stated_ratio.holds(at_10_5, rel=RESIDUAL_2REV)
    assert absorber_nm.holds(rotor.trimmed(ABSORBER_2REV).harmonic(2), rel=RESIDUAL_2REV)
    assert baseline_nm.holds(rotor.baseline().harmonic(2), rel=RESIDUAL_2REV)
    assert absorbed.holds(100.0 * (1.0 - at_10_5), abs_tol=100 * RESIDUAL_2REV * at_10_5)
    (at_10_75,) = _row("the minimum is sharp ((N) at 10.75 Hz)")
    assert at_10_75.holds(ratios[frequencies.index(10.75)], rel=RESIDUAL_2REV)


def test_fig29_31_forward_speed_and_thrust_change_the_2rev_absorber_little(
    rotor: TrimCache,
) -> None:
    """Figs. 29-31 (10.5 Hz, 5 %): "the ability to absorb the 2/rev lagwise root bending
    moment alters little with the increase of forward speed" and "changes little with the
    increase of the thrust"; the stroke is much smaller than the 1/rev absorber's.

    Paper: little change. Tolerance: at least 87 % absorbed everywhere (ratio <= 0.13), while
    the baseline's 2/rev grows several times with speed. Stroke: peak to peak below a third of
    the 1/rev absorber's at the same state.
    """
    speeds = [{"advance_ratio": mu} for mu in (0.10, 0.15, 0.20, 0.25)]
    for case in speeds + THRUSTS:
        ratio = rotor.ratio(ABSORBER_2REV, 2, **case)
        assert ratio <= 0.13, (case, ratio)
    *speed_ratios, growth, low, high = _row(
        "| 2/rev, speed (Figs. 29-30) | alters little | mu 0.10 / 0.15 / 0.20 / 0.25: (N) / (N) /"
        " (N) / (N) | agrees | the baseline's 2/rev grows (N) times ((N) -> (N) N m)"
    )
    for figure, case in zip(speed_ratios, speeds, strict=True):
        assert figure.holds(rotor.ratio(ABSORBER_2REV, 2, **case), rel=RESIDUAL_2REV)
    first, last = (rotor.baseline(**case).harmonic(2) for case in (speeds[0], speeds[-1]))
    assert low.holds(first, rel=MOMENT_1REV) and high.holds(last, rel=MOMENT_1REV)
    assert growth.holds(last / first, rel=2 * MOMENT_1REV)
    *thrust_ratios, least, most, smallest_nm, largest_nm = _row(
        "| 2/rev, thrust (Fig. 31) | changes little | C_T 0.004 / 0.006 / 0.008: (N) / (N) / (N)"
        " | (N)-(N) % absorbed everywhere | the residual 2/rev moment is (N)-(N) N m"
    )
    ratios = [rotor.ratio(ABSORBER_2REV, 2, **case) for case in THRUSTS]
    residuals = [rotor.trimmed(ABSORBER_2REV, **case).harmonic(2) for case in THRUSTS]
    for figure, value in zip(thrust_ratios, ratios, strict=True):
        assert figure.holds(value, rel=RESIDUAL_2REV), (figure, value)
    assert least.holds(100 * (1 - max(ratios)), abs_tol=100 * RESIDUAL_2REV * max(ratios))
    assert most.holds(100 * (1 - min(ratios)), abs_tol=100 * RESIDUAL_2REV * min(ratios))
    assert smallest_nm.holds(min(residuals), rel=RESIDUAL_2REV)
    assert largest_nm.holds(max(residuals), rel=RESIDUAL_2REV)
    two = rotor.trimmed(ABSORBER_2REV).stroke_peak_to_peak
    one = rotor.trimmed(ABSORBER_1REV, **ONE_PERCENT).stroke_peak_to_peak
    assert two is not None and one is not None
    assert two < one / 3.0, (two, one)
    stated_two, stated_one = _row("| much smaller | (N) against (N) m peak to peak |")
    assert stated_two.holds(two, rel=RESIDUAL_2REV) and stated_one.holds(one, rel=POSITION)


def test_fig32_the_2rev_absorber_works_well_in_large_load_states(rotor: TrimCache) -> None:
    """Fig. 32 (10 Hz, 1 %): "the trim states have a strong influence on the ability of the
    absorber ... In large load states, the absorber works well and it could reduce about
    90 % of the baseline load."

    Paper: about 0.10 in large load states. Asserted: the ratio at most 0.10 at beta_1c = +2
    deg (the larger baseline 2/rev) and at least twice as large at beta_1c = -2 deg.
    """
    tuned = {"absorber_frequency": 10.0, "absorber_damping": 0.01}
    large = rotor.ratio(ABSORBER_2REV, 2, beta1c_deg=2.0, **tuned)
    small = rotor.ratio(ABSORBER_2REV, 2, beta1c_deg=-2.0, **tuned)
    assert large <= 0.10, large
    assert small >= 2.0 * large, (small, large)
    large_nm, stated_large, small_nm, stated_small = _row(
        "beta_1c +2 (baseline (N) N m): (N); beta_1c -2 ((N) N m): (N) |"
    )
    assert large_nm.holds(rotor.baseline(beta1c_deg=2.0).harmonic(2), rel=MOMENT_1REV)
    assert small_nm.holds(rotor.baseline(beta1c_deg=-2.0).harmonic(2), rel=MOMENT_1REV)
    assert stated_large.holds(large, rel=RESIDUAL_2REV)
    assert stated_small.holds(small, rel=RESIDUAL_2REV)


# ------------------------------------------------------------------- D. the tip moment
@pytest.mark.parametrize(
    ("preset", "case", "tolerance_nm", "sentence"),
    [
        (ABSORBER_1REV, ONE_PERCENT, 0.005 * 1292.0, "(N) against (N) N m (1/rev absorber, 1 %)"),
        (ABSORBER_1REV, {"absorber_damping": 0.05}, 0.005 * 1298.0, "(N) against (N) N m (5 %)"),
        (ABSORBER_2REV, {}, 5.0, "(N) against (N) N m (the 2/rev absorber)"),
    ],
    ids=["1rev-1%", "1rev-5%", "2rev-5%"],
)
def test_sec4d_the_tip_moment_is_the_absorbers_centrifugal_moment(
    rotor: TrimCache, preset: str, case: dict[str, float], tolerance_nm: float, sentence: str
) -> None:
    """Sec. IV-D, Fig. 34 (6.6 Hz, 1 %): "The tip lagwise bending moment can be predicted
    using M_tip = m_a Omega^2 R x_a" (the absorber's centrifugal force, 35.5 kN, at its
    chordwise offset from the pitch axis).

    Compared: the mean tip lag moment against m_a Omega^2 R times the mean absorber position.
    What the formula leaves out (docs/section-iv.md): the bare blade's own tip moment in the
    finite-element model and terms of second order in the deflections and the stroke.
    Tolerance: 0.5 % of M_tip for the 1/rev absorber (about 6.5 N m), 5 N m for the 2/rev one
    (M_tip = 211 N m).
    """
    trimmed = rotor.trimmed(preset, **case)
    assert trimmed.offset_mean is not None
    predicted = tip_moment_of_offset(trimmed.offset_mean)
    assert abs(trimmed.tip_lag_moment_mean - predicted) <= tolerance_nm, (
        trimmed.tip_lag_moment_mean,
        predicted,
    )
    found, formula = _row(sentence)
    assert found.holds(trimmed.tip_lag_moment_mean, rel=POSITION)
    assert formula.holds(predicted, rel=POSITION)
    if case == ONE_PERCENT:
        found, formula, percent = _row(
            "mean tip lag moment (N) N m against (N) N m from the mean position | (N) % |"
        )
        assert found.holds(trimmed.tip_lag_moment_mean, rel=POSITION)
        assert formula.holds(predicted, rel=POSITION)
        difference = 100.0 * abs(trimmed.tip_lag_moment_mean / predicted - 1.0)
        assert percent.holds(difference, abs_tol=0.1)


# ------------------------------------------------------------------- states that once failed
@pytest.mark.parametrize(
    "case", [{"advance_ratio": 0.10}, {"beta1s_deg": -2.0}], ids=["mu-0.10", "beta1s--2"]
)
def test_the_1rev_absorber_trims_at_low_speed_and_negative_lateral_tilt(
    rotor: TrimCache, case: dict[str, float]
) -> None:
    """Figs. 25, 27 at the states the first trim loop did not reach: mu 0.10 and beta_1s = -2
    deg with the 1/rev absorber at 1 % (docs/section-iv.md, "Found on the way"); with Eq. 19's
    thrust row (no inflow feedback) they trim well within the default 150 revolutions."""
    result = rotor.trimmed(ABSORBER_1REV, **ONE_PERCENT, **case)
    assert result.converged and result.revolutions <= 60, result.message
