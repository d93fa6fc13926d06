"""The benchmark scripts stay runnable: their imports and definitions load (no timing here).

Speed is measured by `make bench`, never asserted in unit tests; this only catches a script
that an API change has broken.
"""

import runpy
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parent.parent / "benchmarks"


@pytest.mark.parametrize("script", sorted(p.name for p in BENCH.glob("bench_*.py")))
def test_benchmark_script_loads(script, monkeypatch):
    monkeypatch.syspath_prepend(str(BENCH))          # bench_maxent imports bench_planning
    namespace = runpy.run_path(str(BENCH / script), run_name="benchmark_smoke_test")
    assert callable(namespace.get("main")), f"{script} defines no main()"
    sys.modules.pop("bench_planning", None)
