"""Figs. 1-2 (paper Sec. I): the typical 1/rev and 2/rev lag loads of a rigid hinged blade,
``nu^2 / |n^2 - nu^2|`` against the lag frequency ``nu`` (/rev).

The curves are the paper's own formula (Sec. I: the n/rev lag motion of a rigid blade with a
lag spring is proportional to ``1 / (n^2 - nu^2)`` and the spring stiffness to ``nu^2``), not a
result of the solver; the figure checks the ratios the text reads off them.
"""

from __future__ import annotations

from typing import Any

from solver.reproduce.core import Claim, Data, Figure, axes, save
from solver.reproduce.runs import Runs

SOFT = 0.7
"""Typical soft in-plane lag frequency (/rev), Sec. I."""
STIFF = 1.4
"""Typical stiff in-plane lag frequency (/rev), Sec. I."""


def load_factor(nu: float, n: int) -> float:
    """``nu^2 / |n^2 - nu^2|`` (-): the n/rev root lag moment of a rigid blade with lag
    frequency ``nu`` (/rev), up to a constant (paper Sec. I)."""
    return nu * nu / abs(n * n - nu * nu)


def _compute(n: int) -> Any:
    def compute(runs: Runs, resolution: str) -> Data:
        count = 201 if resolution == "coarse" else 801
        top = 2.0 if n == 1 else 3.0
        nu = [top * k / (count - 1) for k in range(count)]
        curve = [load_factor(v, n) if abs(v - n) > 1e-9 else None for v in nu]  # None: singular
        soft, stiff = load_factor(SOFT, n), load_factor(STIFF, n)
        return {
            "harmonic": n,
            "nu_per_rev": nu,
            "load_factor": curve,
            "soft": {"nu_per_rev": SOFT, "load_factor": soft},
            "stiff": {"nu_per_rev": STIFF, "load_factor": stiff},
            "stiff_over_soft": stiff / soft,
            "reduction_to_soft": 1.0 - soft / stiff,
        }

    return compute


def _plot(data: Data, path: Any) -> None:
    n = data["harmonic"]
    fig, ax = axes()
    a = ax[0, 0]
    finite = [
        (x, y)
        for x, y in zip(data["nu_per_rev"], data["load_factor"], strict=True)
        if y is not None
    ]
    a.plot([x for x, _ in finite], [y for _, y in finite], "-", color="C0")
    for key, colour in (("soft", "C2"), ("stiff", "C3")):
        p = data[key]
        a.plot(
            p["nu_per_rev"],
            p["load_factor"],
            "o",
            color=colour,
            label=f"{key} in-plane, $\\nu_\\zeta$ = {p['nu_per_rev']} /rev: {p['load_factor']:.2f}",
        )
    a.axvline(n, color="grey", lw=0.8, ls=":")
    a.set_ylim(0.0, 6.0 if n == 1 else 4.0)
    a.set_xlim(0.0, data["nu_per_rev"][-1])
    a.set_xlabel(r"lag frequency $\nu_\zeta$ (/rev)")
    a.set_ylabel(rf"$\nu_\zeta^2 / |{n * n} - \nu_\zeta^2|$ (-)")
    a.set_title(f"Fig. {n}: typical {n}/rev lagwise load")
    a.grid(True, alpha=0.3)
    a.legend(fontsize=8)
    save(fig, path)


FIGURES = {
    1: Figure(
        "Typical 1/rev lagwise load",
        _compute(1),
        _plot,
        (
            Claim(
                "1/rev load, stiff (1.4/rev) over soft (0.7/rev)",
                "about 2 times",
                2.0,
                "-",
                (1.8, 2.2),
                "10 %, the paper's 'about'",
                lambda d: d["stiff_over_soft"],
            ),
            Claim(
                "1/rev load to remove to reach the soft blade's",
                "about 50 %",
                0.50,
                "%",
                (0.45, 0.55),
                "5 points of per cent",
                lambda d: d["reduction_to_soft"],
                scale=100.0,
            ),
        ),
    ),
    2: Figure(
        "Typical 2/rev lagwise load",
        _compute(2),
        _plot,
        (
            Claim(
                "2/rev load, stiff (1.4/rev) over soft (0.7/rev)",
                "about 7",
                7.0,
                "-",
                (6.3, 7.7),
                "10 %, the paper's 'about'",
                lambda d: d["stiff_over_soft"],
            ),
            Claim(
                "2/rev load to remove to reach the soft blade's",
                "85 %",
                0.85,
                "%",
                (0.84, 0.86),
                "1 point of per cent (the paper's digits)",
                lambda d: d["reduction_to_soft"],
                scale=100.0,
            ),
        ),
    ),
}
