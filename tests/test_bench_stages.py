"""benchmarks/bench_stages.py's clock: inclusive thread CPU of wrapped functions, a function
re-entered inside itself counted once, the originals put back; and its table on a constructed
run (no render)."""

from __future__ import annotations

import importlib.util
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def bs():
    spec = importlib.util.spec_from_file_location("bench_stages", ROOT / "benchmarks" / "bench_stages.py")
    m = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(m)
    return m


def _burn(s: float) -> None:
    t = time.thread_time()
    while time.thread_time() - t < s:
        pass


class _Work:
    def outer(self, depth=0):
        _burn(0.01)
        if depth < 2:
            self.outer(depth + 1)  # re-entered: counted once, inclusive
        self.inner()

    def inner(self):
        _burn(0.02)


def test_clock_inclusive_once_and_restored(bs):
    orig_outer, orig_inner = _Work.outer, _Work.inner
    clock = bs.Clock()
    clock.wrap(_Work, "outer", "outer")
    clock.wrap(_Work, "inner", "inner")
    _Work().outer()
    assert clock.n == {"outer": 1, "inner": 3}
    assert clock.s["inner"] >= 0.06
    # outer holds three burns of its own and the three inner calls
    assert clock.s["outer"] >= 0.09 and clock.s["outer"] >= clock.s["inner"]
    clock.restore()
    assert _Work.outer is orig_outer and _Work.inner is orig_inner


def test_table_shares_of_process(bs):
    clock = bs.Clock()
    clock.s.update({"process": 0.2, "a": 0.1, "cv2.resize": 0.05})
    clock.n.update({"process": 10, "a": 20, "cv2.resize": 30})
    rows = {r["name"]: r for r in bs.table(clock, 10)}
    assert rows["process"]["ms_per_frame"] == pytest.approx(20.0)
    assert rows["a"]["percent"] == pytest.approx(50.0)
    assert rows["a"]["calls_per_frame"] == pytest.approx(2.0)
    assert rows["cv2.* (all listed)"]["percent"] == pytest.approx(25.0)
