"""The benchmark scripts run, on problems small enough for the test suite.

Speed is measured by `make bench` and never asserted here. These tests run each benchmark's
measuring code on tiny problems and check what must hold whatever the timings: the solvers
compared perform the same sweeps and agree on the values (the glm's reference is one
scikit-learn logistic regression per action, R's fit where the data are far from separable),
every timing is a positive number, and without QuantEcon (a benchmark-only dependency) its
columns are left empty, not faked.
"""

import importlib
import sys
from pathlib import Path

import numpy as np
import pytest

BENCH = Path(__file__).resolve().parent.parent / "benchmarks"


@pytest.fixture
def bench(monkeypatch):
    monkeypatch.syspath_prepend(str(BENCH))

    def load(name):
        sys.modules.pop(name, None)
        return importlib.import_module(name)

    yield load
    for name in ("bench_planning", "bench_maxent", "bench_glm", "_timing"):
        sys.modules.pop(name, None)


def test_value_iteration_benchmark_compares_like_with_like(bench, capsys):
    bp = bench("bench_planning")
    problems = [("grid 8x8", bp.grid(8)), ("random", bp.random_sparse_mdp(300, 3, 2, seed=1))]
    rows = bp.value_iteration_rows(problems, 1)
    for r in rows:
        assert r["sweeps"] == r["sweeps_numpy"] and r["numpy_equal"]
        assert r["companion"] > 0 and r["numpy"] > 0
        if bp.DiscreteDP is not None:
            assert r["sweeps_qe"] == r["sweeps"] and r["qe_max_diff"] < 1e-9
    bp.print_value_iteration(rows)
    assert "same sweeps and bitwise equal values as the numpy loop: True" in capsys.readouterr().out


def test_value_iteration_benchmark_without_quantecon(bench, monkeypatch, capsys):
    bp = bench("bench_planning")
    monkeypatch.setattr(bp, "DiscreteDP", None)
    rows = bp.value_iteration_rows([("grid 6x6", bp.grid(6))], 1)
    assert rows[0]["qe_warm"] is None and rows[0]["sweeps_qe"] is None
    bp.print_value_iteration(rows)
    assert "n/a" in capsys.readouterr().out


def test_sweep_scaling_rows(bench):
    bp = bench("bench_planning")
    rows = bp.sweep_rows([("grid 6x6", bp.grid(6)), ("grid 12x12", bp.grid(12))], 3, 1)
    assert [r["sa_k"] for r in rows] == [6 * 6 * 4, 12 * 12 * 4]
    assert all(r["per_sweep"] > 0 for r in rows)


def test_maxent_benchmark_matches_its_reference(bench, capsys):
    bm = bench("bench_maxent")
    rows = bm.maxent_rows(sizes=(4, 6), repeats=1)
    for r in rows:
        assert r["soft_equal"] and r["eval_diff"] < 1e-9
        assert r["policy_mib"] == pytest.approx(2 * r["n"] * r["states"] * 4 * 8 / 2**20)
        assert r["peak"] >= r["policy_mib"]            # the policy itself is stored
    bm.print_maxent(rows)
    assert "bitwise equal to the reference's: True" in capsys.readouterr().out


def test_glm_benchmark_times_the_port_against_scikit_learn(bench, capsys):
    bg = bench("bench_glm")
    rows = bg.glm_rows(budgets=(3,), seeds=range(2), repeats=1)
    assert rows[0]["iterations"] > 0 and rows[0]["rows"] > 0
    assert rows[0]["port"] > 0 and rows[0]["sklearn"] > 0
    assert 0.0 <= rows[0]["same_clone"] <= 1.0
    bg.print_glm(rows)
    assert "port / sklearn" in capsys.readouterr().out


def test_glm_benchmarks_reference_is_one_logistic_regression_per_action(bench):
    bg = bench("bench_glm")
    rng = np.random.default_rng(0)
    X = rng.normal(size=(80, 3))
    y = np.where(X[:, 0] > 0.5, 2, np.where(X[:, 1] > 0, 1, 0)) + (rng.random(80) < 0.1)
    ref = bg.SklearnOneVsRest().fit(X, y % 3)
    assert ref.classes_.tolist() == [0, 1, 2] and len(ref.models_) == 3
    scores = np.column_stack([m.decision_function(X) for m in ref.models_])
    np.testing.assert_array_equal(ref.predict(X), ref.classes_[scores.argmax(axis=1)])
    # far from separable, the nearly unpenalised fits are R's glm's (the port's) to 1e-6
    from companion.core.rstats import OneVsRestGLM
    port = OneVsRestGLM().fit(X, y % 3)
    for k, m in enumerate(ref.models_):
        np.testing.assert_allclose(m.coef_[0], port.coef_[k], rtol=0, atol=1e-6)


def test_every_script_has_a_main(bench):
    for path in sorted(BENCH.glob("bench_*.py")):
        assert callable(getattr(bench(path.stem), "main", None)), path.name
