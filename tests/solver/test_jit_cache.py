"""`solver._jit` drops the numba caches when any solver source changed (a kernel cached in one
file can inline another file's, which numba's own per-file check does not see)."""

from __future__ import annotations

from pathlib import Path

import pytest

from solver import _jit


def test_caches_dropped_when_a_source_changes_and_kept_otherwise(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setattr(_jit, "_ROOT", tmp_path)
    (tmp_path / "terms").mkdir()
    source = tmp_path / "terms" / "kernel.py"
    source.write_text("import numba\nx = 1\n")
    plain = tmp_path / "flight.py"
    plain.write_text("x = 1\n")
    cache = tmp_path / "terms" / "__pycache__"
    cache.mkdir()
    _jit._drop_stale_caches()  # first sight: stamp written
    index = cache / "kernel.f-1.py311.nbi"
    index.write_text("cached")
    _jit._drop_stale_caches()
    assert index.exists()  # sources unchanged: kept
    plain.write_text("x = 2\n")
    _jit._drop_stale_caches()
    assert index.exists()  # a file without kernels changed: kept
    source.write_text("import numba\nx = 2\n")
    _jit._drop_stale_caches()
    assert not index.exists()  # a source changed: dropped
    assert (tmp_path / "__pycache__" / "numba-sources.sha1").read_text() == _jit._sources_digest()
