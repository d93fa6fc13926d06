"""The glm port (:mod:`companion.core.rstats`) against R itself, from a committed golden file.

``tests/data/glm_golden.json`` was written by real R (``tools/glm_golden.R``; ``make
r-golden`` regenerates it): R 4.2.2 (Debian 12's ``r-base-core``) with Debian's reference BLAS
and LAPACK 3.11, as the file's ``"r"`` entry records. It holds the inputs and R's results:
``glm.fit(X, y, family = binomial())`` with R's default control (epsilon 1e-8, maxit 25) on the
gridworld demo's cloning fits (the source's data set on R's stream, the page's numpy-stream data
set, the sweep's sizes 5 to 160 episodes on seeds 0 to 2; intercept plus one-hot row and
column), separable designs, rank-deficient designs and 200 random designs; and R's ``qr(X, tol =
1e-11)`` (dqrdc2 alone) on 40 matrices. This test needs neither R nor the script.

The port cannot be R's bits: R's reference BLAS and numpy's OpenBLAS sum in other orders, and so
do different CPUs. So a decision R takes by comparing a computed number with a tolerance is the
port's decision too only when that number is clear of the tolerance by more than rounding can
move it. For every case the file records what R's decisions had to clear, at every IRLS
iteration:

- pivoting (dqrdc2, tol 1e-11): each tested column's norm, after removing the columns kept
  before it, over its own norm, recomputed accurately; with the rounding noise such a ratio
  carries (``eps * (|a| + sum |b_i| |a_i|) / |a|``). Clear: every kept column's ratio at least
  ``PIVOT_MARGIN`` times the tolerance and ``NOISE_MARGIN`` times its noise, every cycled
  column's at most the tolerance over ``PIVOT_MARGIN``; and recomputing the tests gives R's own
  pivot and rank. The noise margin is about conditioning, not pivoting: a column kept at only
  ``r`` times its noise makes the weighted least squares lose digits, and the stopping
  criterion near 1e-8 then differs between R and the port by about 1e6 / r (measured: 0.9 at r
  = 1e6, 5e-4 at r = 1.2e9), which at 1e10 is a hundredth of ``STOP_MARGIN``;
- stopping (epsilon 1e-8): R's criterion ``|dev - devold| / (|dev| + 0.1)`` at every iteration,
  from R's deviances (the same fit stopped by ``maxit = 1, 2, ...``). Clear: it is at least
  ``1 + STOP_MARGIN`` times epsilon before the last iteration, and at most epsilon over that at
  the last one when R converged.

Where all of a case's decisions are clear, the port must make R's: the same aliased (``NA``)
coefficients, rank, pivot, iteration count and convergence; and its coefficients must be R's to
``COEF_RTOL`` (relative to ``max(1, max |coefficient|)``). Measured on a 2-core AMD EPYC with
numpy's OpenBLAS picking its Haswell kernels, and by hand with its SandyBridge and Prescott
kernels (selected by hand for one run): at most 1.7e-7 (``sep_all_ones``, a constant response whose
intercept runs off towards infinity), next about 1e-7 (the separable one-hot fits); every clear
case made R's decisions under all three.

The cases not clear of the margins are listed in :data:`NOT_CLEAR` (a test checks the list is
complete); on those the port is only required to fit as well as R (fitted probabilities within
0.05 of R's on every row, deviance within 0.5%). They are 20 of 332:

- 16 of the demo's 78 cloning fits, at the pivoting tolerance, in 5- and 10-episode data sets and
  three larger ones (the page's numpy-stream data set among them): one-hot designs whose
  classes are separable, so the IRLS weights of well-fitted rows fall to ~1e-8 and an exactly
  aliased column's computed residual (rounding, relative to its own now tiny norm) comes
  within a factor of 4 of 1e-11: cycled at 2.9e-12 to 9.8e-12, or, in 6 of them, kept at 1.0e-11
  to 1.5e-11 by R at some iteration. In 4 of them R and the port decide differently here
  (Haswell kernels; ``NOT_CLEAR`` says how): R keeps one column more than the design's rank
  and runs to 25 iterations where the port drops it and converges, or R stops two iterations
  later. Which ones differ is itself rounding: with the SandyBridge kernels it is 2 of these
  4 and ``rd_near_alias_2m30``;
- ``rd_near_alias_2m30`` and ``rd_near_alias_2m20``: a column 2^-30 (2^-20) away from aliased,
  kept at only ~1e6 (~1e9) times its rounding noise;
- ``rd_short2``, ``random033``: R's stopping criterion within 1% of 1e-8 (0.11% and 0.26%).
"""

import json
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from companion.core.rstats import OneVsRestGLM, _dqrdc2, glm_binomial_fit

GOLDEN = Path(__file__).resolve().parent / "data" / "glm_golden.json"

EPSILON = 1e-8            # glm.control()$epsilon
QR_TOL = 1e-11            # glm.fit's qr tolerance, min(1e-7, epsilon / 1000)
PIVOT_MARGIN = 10.0       # kept ratios >= 10 * QR_TOL, cycled ratios <= QR_TOL / 10
NOISE_MARGIN = 1e10       # kept ratios >= 1e10 times their rounding noise
STOP_MARGIN = 0.01        # the stopping criterion at least 1% away from EPSILON
COEF_RTOL = 1e-6          # |port - R| <= COEF_RTOL * max(1, max |R's coefficients|)
DEV_RTOL = 1e-5           # deviance, relative (a separable fit's deviance is ~1e-10: log(1 - tiny))

#: Every glm case whose decisions are not clear of the margins, with why: "pivot" (a dqrdc2
#: ratio within PIVOT_MARGIN of its tolerance, or R's pivot not what the recomputed tests give),
#: "noise" (a kept column within NOISE_MARGIN of its rounding noise), "stop" (the stopping
#: criterion within STOP_MARGIN of epsilon); then what the port does on this machine (Haswell
#: kernels), which is not asserted: "differs" where R and the port decide differently.
NOT_CLEAR = {
    # an exactly aliased column cycled, its computed residual (rounding) within 4x of 1e-11
    "demo_sweep_e5_s0_a2": (["pivot"], "same decisions here"),
    "demo_sweep_e5_s1_a0": (["pivot"], "same decisions here"),
    "demo_sweep_e5_s1_a1": (["pivot"], "same decisions here"),
    "demo_sweep_e5_s2_a0": (["pivot"], "same decisions here"),
    "demo_sweep_e5_s2_a3": (["pivot"], "same decisions here"),
    "demo_sweep_e10_s0_a1": (["pivot"], "same decisions here"),
    "demo_sweep_e10_s0_a2": (["pivot"], "same decisions here"),
    "demo_sweep_e10_s0_a3": (["pivot"], "same decisions here"),
    "demo_sweep_e10_s1_a2": (["pivot"], "same decisions here"),
    "demo_sweep_e10_s2_a1": (["pivot"], "same decisions here"),
    # ... and a column R kept at some iteration whose ratio (1.0e-11 to 1.5e-11) is rounding
    "demo_numpy42_a0": (["pivot", "noise"], "differs: R keeps 9 columns, 25 its; port 8, 19"),
    "demo_sweep_e5_s1_a2": (["pivot", "noise"], "same decisions here"),
    "demo_sweep_e5_s1_a3": (["pivot", "noise"], "differs: R stops after 22 its, port 20"),
    "demo_sweep_e10_s0_a0": (["pivot", "noise"], "same decisions here"),
    "demo_sweep_e40_s1_a2": (["pivot", "noise"], "differs: R keeps 9 columns, 25 its; port 8, 18"),
    "demo_sweep_e80_s0_a2": (["pivot", "noise"], "differs: R keeps 9 columns, 25 its; port 8, 19"),
    # a kept column 2^-30 (2^-20) from aliased: ~1e6 (~1e9) times its noise
    "rd_near_alias_2m30": (["noise"], "same decisions here"),
    "rd_near_alias_2m20": (["noise"], "same decisions here"),
    # R's stopping criterion 0.11% and 0.26% away from 1e-8 at one iteration
    "rd_short2": (["stop"], "same decisions here"),
    "random033": (["stop"], "same decisions here"),
}


def _load():
    with GOLDEN.open() as fh:
        data = json.load(fh)
    designs = {k: np.array(v, dtype=float).reshape(len(v), -1) for k, v in data["designs"].items()}
    return data, designs


DATA, DESIGNS = _load()
CASES = {c["name"]: c for c in DATA["glm"]}


def criterion(history):
    """R's stopping criterion after each iteration, from the deviances before and after."""
    h = np.asarray(history, dtype=float)
    return np.abs(h[1:] - h[:-1]) / (np.abs(h[1:]) + 0.1)


def why_not_clear(case):
    """The margins a case's decisions miss (empty when every decision is clear)."""
    why = []
    kept, noise, cycled = (case["kept_min_ratio"], case["kept_min_over_noise"],
                           case["cycled_max_ratio"])
    if (not case["tests_agree"] or (kept is not None and kept < PIVOT_MARGIN * QR_TOL)
            or (cycled is not None and cycled > QR_TOL / PIVOT_MARGIN)):
        why.append("pivot")
    if noise is not None and noise < NOISE_MARGIN:
        why.append("noise")
    crit = criterion(case["deviance_history"])
    go_on = crit[:-1] if case["converged"] else crit
    if np.any(go_on < EPSILON * (1 + STOP_MARGIN)) or (
            case["converged"] and crit[-1] > EPSILON / (1 + STOP_MARGIN)):
        why.append("stop")
    return why


def r_coefficients(case):
    return np.array([np.nan if v is None else v for v in case["coefficients"]])


def coef_difference(got, want):
    """max |got - want| over the kept coefficients, relative to max(1, max |want|)."""
    kept = ~np.isnan(want)
    if not kept.any():
        return 0.0
    return float(np.max(np.abs(got[kept] - want[kept])) / max(1.0, np.max(np.abs(want[kept]))))


@pytest.fixture(autouse=True)
def _no_perturbation(monkeypatch):
    # the comparison is with R on the file's exact inputs, whatever the environment says
    monkeypatch.delenv("COMPANION_PERTURB", raising=False)


@pytest.fixture(scope="module")
def port_fits():
    out = {}
    with pytest.MonkeyPatch.context() as mp:    # module scope: before the autouse fixture
        mp.delenv("COMPANION_PERTURB", raising=False)
        for name, case in CASES.items():
            out[name] = glm_binomial_fit(DESIGNS[case["design"]],
                                         np.array(case["y"], dtype=float), warn=False)
    return out


def _same_decisions(fit, case):
    return (np.array_equal(np.isnan(fit.coefficients), np.isnan(r_coefficients(case)))
            and fit.rank == case["rank"] and (fit.pivot + 1).tolist() == case["pivot"]
            and fit.iterations == case["iter"] and fit.converged == case["converged"])


# ------------------------------------------------------------------------------- the file

def test_golden_file_says_where_it_came_from():
    r = DATA["r"]
    assert r["version"].startswith("R version ") and r["blas"] and r["lapack"]
    assert DATA["control"] == {"epsilon": EPSILON, "maxit": 25, "qr_tol": QR_TOL}
    kinds = Counter(c["kind"] for c in DATA["glm"])
    assert kinds["demo"] >= 70 and kinds["random"] >= 200
    assert kinds["separable"] >= 30 and kinds["rank_deficient"] >= 20
    assert len(DATA["qr"]) >= 40
    assert GOLDEN.stat().st_size < 2 * 2**20
    for case in DATA["glm"]:                 # the inputs are there, and they fit together
        X = DESIGNS[case["design"]]
        assert len(case["y"]) == X.shape[0] and len(case["coefficients"]) == X.shape[1]
        assert len(case["deviance_history"]) == case["iter"] + 1


def test_the_cases_not_clear_of_the_margins_are_the_listed_ones():
    found = {name: why_not_clear(case) for name, case in CASES.items()}
    found = {name: why for name, why in found.items() if why}
    assert found == {name: why for name, (why, _) in NOT_CLEAR.items()}
    # and most of every kind is clear
    for kind in ("demo", "separable", "rank_deficient", "random"):
        names = [n for n, c in CASES.items() if c["kind"] == kind]
        assert sum(n not in NOT_CLEAR for n in names) >= 0.75 * len(names), kind


# ---------------------------------------------------------------------------- the glm fits

def test_port_makes_rs_decisions_wherever_they_are_clear(port_fits):
    checked, wrong = 0, []
    for name, case in CASES.items():
        if name in NOT_CLEAR:
            continue
        if not _same_decisions(port_fits[name], case):
            wrong.append(name)
        checked += 1
    assert not wrong, f"the port decides otherwise than R on clear cases: {wrong}"
    assert checked == len(CASES) - len(NOT_CLEAR)
    # R's decisions include aliased columns and fits that stop at maxit
    clear = [CASES[n] for n in CASES if n not in NOT_CLEAR]
    assert sum(c["rank"] < len(c["coefficients"]) for c in clear) >= 50
    assert sum(not c["converged"] for c in clear) >= 5


def test_port_coefficients_are_rs_to_the_stated_tolerance(port_fits):
    worst = 0.0
    for name, case in CASES.items():
        if name in NOT_CLEAR:
            continue
        fit = port_fits[name]
        diff = coef_difference(fit.coefficients, r_coefficients(case))
        assert diff <= COEF_RTOL, (name, diff)
        assert fit.deviance == pytest.approx(case["deviance"], rel=DEV_RTOL, abs=1e-300)
        worst = max(worst, diff)
    assert worst > 0.0                       # not R's bits: another summation order


def test_port_stopping_criterion_is_rs_well_inside_the_margin(port_fits):
    # the measured agreement that makes a 1% margin on the stopping rule safe: where R's
    # criterion is within a factor 10 of epsilon, the port's is the same to 1e-4 relative
    worst = 0.0
    for name, case in CASES.items():
        if name in NOT_CLEAR:
            continue
        r_crit = criterion(case["deviance_history"])
        p_crit = criterion(port_fits[name].deviance_history)
        near = (r_crit > EPSILON / 10) & (r_crit < EPSILON * 10)
        if near.any():
            worst = max(worst, float(np.max(np.abs(p_crit[near] / r_crit[near] - 1))))
    assert worst < STOP_MARGIN / 100


def test_where_decisions_are_not_clear_the_port_fits_as_well_as_r(port_fits):
    for name in NOT_CLEAR:
        case, fit = CASES[name], port_fits[name]
        X = DESIGNS[case["design"]]
        want = r_coefficients(case)
        kept = ~np.isnan(want)
        r_mu = 1 / (1 + np.exp(-(X[:, kept] @ want[kept])))
        assert np.max(np.abs(fit.fitted_values - r_mu)) < 0.05, name
        assert fit.deviance == pytest.approx(case["deviance"], rel=5e-3), name
        assert abs(fit.rank - case["rank"]) <= 1 and fit.rank >= np.linalg.matrix_rank(X)


def test_one_vs_rest_on_the_source_data_sets_is_rs():
    # the page's two 40-episode data sets: one-vs-rest on the one-hot features (the design
    # without its intercept column), one fit per action, against R's fits of the same
    for data_set in ("demo_source_r42", "demo_numpy42"):
        cases = [c for c in DATA["glm"] if c["design"] == data_set]
        X = DESIGNS[data_set]
        labels = np.full(X.shape[0], -1)
        for c in cases:
            labels[np.array(c["y"]) == 1] = c["label"]
        assert np.all(labels >= 0)
        clf = OneVsRestGLM().fit(X[:, 1:], labels)
        assert clf.classes_.tolist() == [c["label"] for c in cases]
        for k, case in enumerate(cases):
            fit = clf.fits_[k]
            if case["name"] in NOT_CLEAR:
                continue
            assert _same_decisions(fit, case), case["name"]
            want = r_coefficients(case)
            assert coef_difference(fit.coefficients, want) <= COEF_RTOL
            np.testing.assert_array_equal(np.isnan(clf.coef_[k]), np.isnan(want[1:]))


def test_clear_decisions_survive_a_last_bits_change_of_the_design():
    # what another CPU's BLAS does to the port, made on purpose: X * (1 + 1e-12 u). Where
    # R's decisions are clear and every kept column is at least 1e-6 of its own norm away
    # from the columns before it (so a 1e-12 change moves the fit by less than ~1e-6), the
    # port's decisions do not move. A sixth of the cases, every kind.
    rng = np.random.default_rng(20261223)
    checked = 0
    for i, (name, case) in enumerate(CASES.items()):
        if name in NOT_CLEAR or case["kept_min_ratio"] < 1e-6 or i % 6:
            continue
        X = DESIGNS[case["design"]]
        fit = glm_binomial_fit(X * (1 + 1e-12 * rng.uniform(-1, 1, X.shape)),
                               np.array(case["y"], dtype=float), warn=False)
        assert _same_decisions(fit, case), name
        checked += 1
    assert checked >= 40


# ------------------------------------------------------------------------- dqrdc2 alone

@pytest.mark.parametrize("case", DATA["qr"], ids=[q["name"] for q in DATA["qr"]])
def test_dqrdc2_is_rs_qr(case):
    X = np.array(case["X"], dtype=float).reshape(len(case["X"]), -1)
    assert case["tests_agree"]
    kept, cycled = case["kept_min_ratio"], case["cycled_max_ratio"]
    assert kept is None or kept >= PIVOT_MARGIN * QR_TOL        # every qr case is clear
    assert cycled is None or cycled <= QR_TOL / PIVOT_MARGIN
    qr, k, qraux, pivot = _dqrdc2(X, QR_TOL)
    assert k == case["rank"] and (pivot + 1).tolist() == case["pivot"]
    want = np.array(case["qr"], dtype=float).reshape(X.shape)
    scale = np.linalg.norm(X, axis=0)[pivot]
    scale = np.where(scale > 0, scale, 1.0)
    # R (upper triangle) relative to each column's norm, over the kept columns and, above the
    # diagonal, the cycled ones too; the Householder vectors below it (O(1) entries) of the
    # kept columns. Below the diagonal a cycled column holds rounding, whatever the BLAS.
    diff = qr - want
    assert np.max(np.abs(np.triu(diff[:, :k])) / scale[:k], initial=0) < 1e-13
    assert np.max(np.abs(diff[:k, k:]) / scale[k:], initial=0) < 1e-13
    assert np.max(np.abs(np.tril(diff[:, :k], -1)), initial=0) < 1e-10
    np.testing.assert_allclose(qraux[:k], np.array(case["qraux"])[:k], rtol=1e-10, atol=0)
