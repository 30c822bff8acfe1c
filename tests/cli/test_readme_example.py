"""The README's Python example runs and prints one line per revolution with finite loads."""

from __future__ import annotations

import contextlib
import io
import math
import re
from pathlib import Path

README = Path(__file__).resolve().parents[2] / "README.md"


def test_readme_python_example_runs() -> None:
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), re.S)
    example = next(b for b in blocks if "RotorSimulation" in b)
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        exec(compile(example, str(README), "exec"), {})
    lines = printed.getvalue().splitlines()
    assert [line.split(":")[0] for line in lines] == [f"rev {k}" for k in range(1, 6)]
    for k, line in enumerate(lines, start=1):
        t = float(re.search(r"t = ([0-9.]+) s", line).group(1))  # type: ignore[union-attr]
        assert t == round(k * 0.2, 3)  # 360 steps of 1 deg at 300 rpm: 0.2 s per rev
        moment = float(re.search(r"\(hub\)\s+(-?[0-9.]+) N m", line).group(1))  # type: ignore[union-attr]
        assert math.isfinite(moment)
