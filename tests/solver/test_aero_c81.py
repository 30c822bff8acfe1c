"""C81 airfoil tables: the format, the interpolation, and the shipped NACA 0012 table.

1. Reading a hand-written table (11 Mach columns, so continuation lines; negative numbers
   that touch their neighbours) gives the entries written there (hand-picked, exact).
2. Writing and reading back gives the same table (exact for values with 4 decimals), with
   the header counts of the format (A30, 6I2) and 7-column fields.
3. Malformed files raise C81FormatError naming the line: a bad header, a number that is not
   one, a missing continuation, a file that ends early, angles not ascending.
4. Interpolation: exact at the entries; bilinear between them (the mean of the four corners
   at a cell centre); +-180 deg the same angle (181 deg = -179 deg); the Mach number held at
   the table's ends; the derivatives match central finite differences inside a cell (1e-9).
5. The shipped NACA 0012 table against independent references: lift slope at 0 deg within
   7 % of the thin-airfoil value with Prandtl-Glauert, 2 pi / sqrt(1 - M^2), for M <= 0.7
   (NACA 0012 at these Reynolds numbers measures 0.9-1.0 of it); minimum drag between 0.004
   and 0.010 (measured ~0.006 at Re = 3e6, Abbott & von Doenhoff); maximum lift at M = 0.3
   between 1.3 and 1.7 at 12-18 deg; at 90 deg the drag of a flat plate normal to the flow
   (1.8-2.3, Hoerner) and the centre of pressure near mid-chord (c_m,c/4 of -0.4 to -0.6);
   odd lift and moment, even drag in the angle (a symmetric section).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from solver.aero.airfoil import Airfoil, load_airfoil
from solver.aero.c81 import (
    C81FormatError,
    C81Table,
    CoefficientTable,
    format_c81,
    parse_c81,
    read_c81,
)
from solver.aero.make_naca0012_table import RE_MIN, reynolds_number
from tests.stated import DOCS, stated

MACH_11 = [0.0, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.75, 0.8, 0.85, 0.9]


def _row(alpha: float, values: list[float]) -> str:
    """A C81 row: the angle and 9 values, then a continuation line with the rest."""
    first = f"{alpha:7.2f}" + "".join(f"{v:7.4f}" for v in values[:9])
    rest = " " * 7 + "".join(f"{v:7.4f}" for v in values[9:])
    return first + "\n" + rest


def _hand_table() -> str:
    mach = " " * 7 + "".join(f"{m:7.3f}" for m in MACH_11[:9]) + "\n"
    mach += " " * 7 + "".join(f"{m:7.3f}" for m in MACH_11[9:]) + "\n"
    text = f"{'HAND TABLE':<30}" + "".join(f"{c:2d}" for c in (11, 3, 11, 3, 11, 3)) + "\n"
    for scale in (1.0, 0.01, -0.1):
        text += mach
        for alpha in (-180.0, 0.0, 180.0):
            row = [scale * (k + 1) * (1.0 + abs(alpha) / 360.0) for k in range(11)]
            text += _row(alpha, row) + "\n"
    return text


def test_reading_a_hand_written_table() -> None:
    table = parse_c81(_hand_table())
    assert table.name == "HAND TABLE"
    for kind, scale in (("cl", 1.0), ("cd", 0.01), ("cm", -0.1)):
        t = getattr(table, kind)
        np.testing.assert_array_equal(t.mach, MACH_11)
        np.testing.assert_array_equal(t.alpha_deg, [-180.0, 0.0, 180.0])
        assert t.values[1, 10] == round(scale * 11, 4)
        assert t.values[0, 0] == round(scale * 1.5, 4)
    touching = "-0.0123-0.0456"  # two 7-column fields, no blank between them
    assert float(touching[:7]) == -0.0123 and float(touching[7:]) == -0.0456


def test_write_then_read_gives_the_same_table(tmp_path: Path) -> None:
    table = parse_c81(_hand_table())
    text = format_c81(table)
    assert text.splitlines()[0] == f"{'HAND TABLE':<30}11 311 311 3"
    assert all(len(line) <= 7 + 9 * 7 for line in text.splitlines()[1:])
    path = tmp_path / "hand.c81"
    path.write_text(text)
    again = read_c81(path)
    for kind in ("cl", "cd", "cm"):
        a, b = getattr(table, kind), getattr(again, kind)
        np.testing.assert_array_equal(a.values, b.values)
        np.testing.assert_array_equal(a.mach, b.mach)
        np.testing.assert_array_equal(a.alpha_deg, b.alpha_deg)


@pytest.mark.parametrize(
    ("edit", "line", "message"),
    [
        (lambda lines: ["HAND TABLE  x", *lines[1:]], 1, "six 2-column counts"),
        (lambda lines: [*lines[:3], "  0.00 0.5000 abcdef", *lines[4:]], 4, "expected a number"),
        (lambda lines: [*lines[:4], "  1.00 0.5000", *lines[5:]], 5, "continuation line"),
        (lambda lines: lines[:8], 9, "ends"),
        (lambda lines: [*lines[:5], lines[3], lines[4], *lines[7:]], 2, "ascending"),
    ],
)
def test_malformed_files_name_the_line(edit, line: int, message: str) -> None:
    lines = _hand_table().splitlines()
    with pytest.raises(C81FormatError, match=message) as caught:
        parse_c81("\n".join(edit(lines)), source="bad.c81")
    assert caught.value.line == line
    assert f"bad.c81: line {line}" in str(caught.value)


def _grid_airfoil() -> Airfoil:
    alpha = np.array([-180.0, -10.0, 0.0, 10.0, 180.0])
    mach = np.array([0.2, 0.5, 0.8])
    cl = np.array(
        [[0.0, 0.1, 0.2], [-1.0, -1.1, -1.3], [0.0, 0.0, 0.0], [1.0, 1.1, 1.3], [0, 0.1, 0.2]]
    )
    cd = 0.01 + np.abs(cl) * 0.1
    cm = -0.1 * cl
    tables = [CoefficientTable(alpha, mach, v) for v in (cl, cd, cm)]
    return Airfoil("grid", C81Table("grid", tables[0], tables[1], tables[2]))


def test_interpolation_exact_bilinear_periodic_and_clamped() -> None:
    af = _grid_airfoil()
    t = af.table.cl
    cl, _, _ = af.coefficients(np.radians(t.alpha_deg[:, None]), t.mach[None, :])
    np.testing.assert_allclose(cl, t.values, rtol=0, atol=1e-15)
    centre, _, _ = af.coefficients(math.radians(5.0), 0.35)
    assert centre == pytest.approx(np.mean(t.values[2:4, 0:2]), abs=1e-15)
    wrapped = af.coefficients(math.radians(181.0), 0.5)
    assert np.allclose(wrapped, af.coefficients(math.radians(-179.0), 0.5), atol=1e-14)
    assert np.allclose(af.coefficients(0.1, 1.5), af.coefficients(0.1, 0.8), atol=0)
    assert np.allclose(af.coefficients(0.1, 0.0), af.coefficients(0.1, 0.2), atol=0)


def test_derivatives_match_finite_differences() -> None:
    af = _grid_airfoil()
    rng = np.random.default_rng(3)
    alpha = np.radians(rng.uniform(-170.0, 170.0, 40))
    mach = rng.uniform(0.25, 0.75, 40)
    values, derivatives = af.coefficients_and_derivatives(alpha, mach)
    h_a, h_m = 1e-7, 1e-7
    plus_a, _ = af.coefficients_and_derivatives(alpha + h_a, mach)
    minus_a, _ = af.coefficients_and_derivatives(alpha - h_a, mach)
    plus_m, _ = af.coefficients_and_derivatives(alpha, mach + h_m)
    minus_m, _ = af.coefficients_and_derivatives(alpha, mach - h_m)
    np.testing.assert_allclose(derivatives[:, 0], (plus_a - minus_a) / (2 * h_a), atol=1e-6)
    np.testing.assert_allclose(derivatives[:, 1], (plus_m - minus_m) / (2 * h_m), atol=1e-6)
    assert values.shape == (3, 40)


def test_tables_must_cover_the_circle_and_repeat_at_180() -> None:
    af = _grid_airfoil()
    short = CoefficientTable(np.array([-20.0, 20.0]), np.array([0.3]), np.array([[-1.0], [1.0]]))
    with pytest.raises(ValueError, match="cover -180 to 180"):
        Airfoil("short", C81Table("short", short, af.table.cd, af.table.cm))
    values = af.table.cl.values.copy()
    values[-1] += 0.5
    jumpy = CoefficientTable(af.table.cl.alpha_deg, af.table.cl.mach, values)
    with pytest.raises(ValueError, match="same angle"):
        Airfoil("jumpy", C81Table("jumpy", jumpy, af.table.cd, af.table.cm))


@pytest.fixture(scope="module")
def naca0012() -> Airfoil:
    return load_airfoil("naca0012")


@pytest.mark.parametrize("mach", [0.0, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7])
def test_naca0012_lift_slope_and_minimum_drag(naca0012: Airfoil, mach: float) -> None:
    cl, _, _ = naca0012.coefficients(np.radians([-2.0, 2.0]), mach)
    slope = (cl[1] - cl[0]) / math.radians(4.0)
    assert slope == pytest.approx(2.0 * math.pi / math.sqrt(1.0 - mach**2), rel=0.07)
    cd0 = naca0012.coefficients(0.0, mach)[1]
    assert 0.004 <= cd0 <= 0.010


def test_naca0012_stall_flat_plate_and_symmetry(naca0012: Airfoil) -> None:
    alpha = np.radians(np.arange(0.0, 25.0, 1.0))
    cl, _, _ = naca0012.coefficients(alpha, 0.3)
    k = int(np.argmax(cl))
    assert 1.3 <= cl[k] <= 1.7 and 12 <= k <= 18
    _, cd90, cm90 = naca0012.coefficients(math.radians(90.0), 0.3)
    assert 1.8 <= cd90 <= 2.3 and -0.6 <= cm90 <= -0.4
    angles = np.radians(np.linspace(-180.0, 180.0, 721))
    for mach in (0.0, 0.45, 0.8):
        plus = np.array(naca0012.coefficients(angles, mach))
        minus = np.array(naca0012.coefficients(-angles, mach))
        np.testing.assert_allclose(plus[0], -minus[0], atol=1e-12)
        np.testing.assert_allclose(plus[1], minus[1], atol=1e-12)
        np.testing.assert_allclose(plus[2], -minus[2], atol=1e-12)


def test_unknown_table_names_the_shipped_ones() -> None:
    with pytest.raises(ValueError, match="naca0012"):
        load_airfoil("naca9999")


def test_a_preset_names_its_airfoil_table(tmp_path: Path) -> None:
    """``[aerodynamics] airfoil``: the shipped table by default; a C81 path relative to the
    preset file; a malformed table refused with its line; ``--set`` reaches it."""
    from solver.overrides import apply_changes, model_to_dict, write_preset
    from solver.params import ParameterError, load_preset

    model = load_preset("uniform-blade")
    assert model.airfoil == "naca0012"
    (tmp_path / "tables").mkdir()
    (tmp_path / "tables" / "mine.c81").write_text(_hand_table())
    data = model_to_dict(model)
    data["aerodynamics"] = {"airfoil": "tables/mine.c81"}
    preset = tmp_path / "blade.toml"
    import tomli_w

    preset.write_text(tomli_w.dumps(data))
    mine = load_preset(preset)
    assert mine.airfoil == str(tmp_path / "tables" / "mine.c81")
    assert load_airfoil(mine.airfoil).name == "HAND TABLE"
    write_preset(mine, tmp_path / "again.toml")  # absolute now: reads back equal
    assert load_preset(tmp_path / "again.toml") == mine
    (tmp_path / "tables" / "bad.c81").write_text(_hand_table().replace(" 0.0300", " x.xxxx", 1))
    with pytest.raises(ParameterError, match=r"aerodynamics.airfoil: .*bad.c81: line \d+"):
        apply_changes(model, {"aerodynamics.airfoil": str(tmp_path / "tables" / "bad.c81")})
    with pytest.raises(ParameterError, match="unknown airfoil table"):
        apply_changes(model, {"aerodynamics.airfoil": "naca9999"})


def test_the_figures_of_the_airfoil_tables_doc(naca0012: Airfoil) -> None:
    """docs/airfoil-tables.md's figures of the shipped table, as printed."""
    doc = DOCS / "airfoil-tables.md"
    n_mach, n_alpha = (
        stated(doc, "- **Grid**: (N) Mach numbers (0, 0.2-0.9;")[0],
        stated(doc, "and (N) angles over the whole circle")[0],
    )
    assert (n_mach, n_alpha) == (naca0012.table.cl.mach.size, naca0012.table.cl.alpha_deg.size)
    low, high = stated(doc, "up to M = 0.7 (it is (N)-(N) of it)")
    ratios = []
    for mach in (0.0, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7):
        cl, _, _ = naca0012.coefficients(np.radians([-2.0, 2.0]), mach)
        ratios.append(
            (cl[1] - cl[0]) / math.radians(4.0) * math.sqrt(1.0 - mach**2) / (2 * math.pi)
        )
    assert low.holds(min(ratios)) and high.holds(max(ratios)), ratios
    (cd_min,) = stated(doc, "minimum drag is (N) (measured about 0.006")
    assert cd_min.holds(min(float(naca0012.coefficients(0.0, m)[1]) for m in (0.0, 0.3, 0.5, 0.7)))
    floor, re_02, re_07 = stated(doc, "at least (N) ((N) at M = 0.2, (N) at M = 0.7)")
    assert (
        floor == RE_MIN and re_02.holds(reynolds_number(0.2)) and re_07.holds(reynolds_number(0.7))
    )
    (cd90,) = stated(doc, "plate-like section: drag (N) at 90 deg")
    assert cd90.holds(float(naca0012.coefficients(math.radians(90.0), 0.3)[1]))

    def lift(mach: float, deg: float) -> float:
        return float(naca0012.coefficients(math.radians(deg), mach)[0])

    def peak(mach: float, upto_deg: int) -> tuple[float, int]:
        cl = [lift(mach, d) for d in range(upto_deg + 1)]
        k = int(np.argmax(cl))
        return cl[k], k

    cl_max, at = stated(doc, "lift at M = 0.3 is (N) at (N) deg")
    assert (cl_max, at) == pytest.approx(peak(0.3, 25), abs=cl_max.resolution)
    cl_max, at = stated(doc, "(maximum lift (N) at (N) deg, where measured")
    assert (cl_max, at) == pytest.approx(peak(0.4, 25), abs=cl_max.resolution)
    first, at_first, dip, at_dip, second, at_second = stated(
        doc,
        "at M = 0.5 the lift falls from (N) at (N) deg to (N) at (N) deg and rises again to"
        " (N) at (N) deg",
    )
    assert (first, at_first) == pytest.approx(peak(0.5, 8), abs=first.resolution)
    assert dip.holds(lift(0.5, at_dip)) and lift(0.5, at_dip) < lift(0.5, at_dip + 1)
    assert (second, at_second) == pytest.approx(peak(0.5, 19), abs=second.resolution)
