"""Tests for companion.core.rstats: R's random stream, R's glm.fit (binomial) and OneVsRestGLM.

Known answers come from R (printed values quoted in the tests), from hand derivations of
R's algorithms from those printed uniforms, from an independent maximum-likelihood fit, and,
for dqrdc2's pivoting, from its rule recomputed with numpy's least squares. The comparison with
R's own glm.fit and qr() on hundreds of cases is tests/test_rstats_golden.py.
"""

import math

import numpy as np
import pytest
from scipy.optimize import minimize
from scipy.special import expit
from sklearn.exceptions import NotFittedError
from sklearn.utils.estimator_checks import parametrize_with_checks

from companion.core import rstats
from companion.core.rstats import (
    GLMWarning,
    OneVsRestGLM,
    RRandom,
    _binomial_dev_resids,
    _dqrdc2,
    _dqrls,
    _fixup,
    _logit_linkinv,
    _logit_mu_eta,
    _temper_reference,
    _twist_numpy,
    _twist_reference,
    glm_binomial_fit,
    irls_binomial,
)

EPS = np.finfo(float).eps

# set.seed(42); print(runif(3), digits = 15)
R_SEED42_RUNIF3 = [0.914806043496355, 0.937075413297862, 0.286139534786344]
# set.seed(1); runif(2) as printed by R
R_SEED1_RUNIF2 = [0.2655086631421, 0.37212389963679]
# set.seed(42); sample(1:10)   (R >= 3.6, sample.kind = "Rejection")
R_SEED42_SAMPLE10 = [1, 5, 10, 8, 2, 4, 6, 9, 7, 3]


# ------------------------------------------------------------------------------------------
# RRandom: values printed by R
# ------------------------------------------------------------------------------------------

def test_runif_seed42_matches_r():
    got = RRandom(42).runif(3)
    assert got.shape == (3,)
    np.testing.assert_allclose(got, R_SEED42_RUNIF3, rtol=0, atol=1e-15)


def test_random_is_the_same_stream_as_runif():
    rng = RRandom(42)
    got = [rng.random() for _ in range(3)]
    assert all(isinstance(u, float) for u in got)
    np.testing.assert_allclose(got, R_SEED42_RUNIF3, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(RRandom(42).random(3), RRandom(42).runif(3))


def test_runif_seed1_matches_r():
    got = RRandom(1).runif(2)
    assert np.all(np.abs(got - R_SEED1_RUNIF2) < 5e-14)


def test_sample_seed42_matches_r():
    assert RRandom(42).sample_int(10).tolist() == R_SEED42_SAMPLE10
    assert RRandom(42).sample(np.arange(1, 11)).tolist() == R_SEED42_SAMPLE10
    letters = list("abcdefghij")
    assert RRandom(42).sample(letters).tolist() == [letters[i - 1] for i in R_SEED42_SAMPLE10]


def test_sample_int_4_1_follows_rbits_from_the_r_uniform():
    # bits = ceil(log2 4) = 2; one uniform; floor(u * 65536) masked to 2 bits.
    u = R_SEED42_RUNIF3[0]
    expected = math.floor(u * 65536) & 3
    assert expected < 4                             # accepted at the first draw
    assert RRandom(42).sample_int(4, 1).tolist() == [expected + 1]
    assert RRandom(42).integers(4) == expected
    rng = RRandom(42)
    rng.integers(4)                                 # consumed exactly one uniform
    assert abs(rng.random() - R_SEED42_RUNIF3[1]) < 1e-15


def test_integers_one_consumes_one_uniform():
    rng = RRandom(42)
    assert rng.integers(1) == 0                     # bits = 0, but the loop runs once
    assert abs(rng.random() - R_SEED42_RUNIF3[1]) < 1e-15


def test_integers_uses_two_uniforms_above_16_bits():
    # n = 70000: bits = 17, so rbits draws twice: v = 65536 * v1 + v2, masked to 17 bits;
    # rejected (another two draws) while >= n.
    n = 70000
    ref = RRandom(42).runif(20)
    expected, i = None, 0
    while expected is None:
        v = (math.floor(ref[i] * 65536) * 65536 + math.floor(ref[i + 1] * 65536)) & (2**17 - 1)
        i += 2
        if v < n:
            expected = v
    rng = RRandom(42)
    assert rng.integers(n) == expected
    assert rng.random() == ref[i]                   # consumed exactly i uniforms


def test_integers_rejection_matches_hand_computation_for_non_power_of_two():
    # n = 5: bits = 3, values 5..7 rejected. Replay 200 draws by hand from the uniforms.
    ref = iter(RRandom(7).runif(2000))
    rng = RRandom(7)
    n_rejected = 0
    for _ in range(200):
        while True:
            v = math.floor(next(ref) * 65536) & 7
            if v < 5:
                break
            n_rejected += 1
        assert rng.integers(5) == v
    assert n_rejected > 0                           # the rejection branch was exercised


def test_integers_returns_python_int_in_range():
    rng = RRandom(3)
    draws = [rng.integers(n) for n in (1, 2, 3, 4, 10, 1000, 70000, 2**31 + 5) for _ in range(50)]
    assert all(type(d) is int for d in draws)
    k = 0
    for n in (1, 2, 3, 4, 10, 1000, 70000, 2**31 + 5):
        for _ in range(50):
            assert 0 <= draws[k] < n
            k += 1


def test_integers_roughly_uniform():
    rng = RRandom(2024)
    n, m = 7, 70000
    counts = np.bincount([rng.integers(n) for _ in range(m)], minlength=n)
    expected = m / n
    chi2 = float(np.sum((counts - expected) ** 2 / expected))
    assert counts.size == n and counts.min() > 0
    assert chi2 < 30.0                              # 6 df: P(chi2 > 30) ~ 4e-5


def test_runif_roughly_uniform_and_open_interval():
    u = RRandom(99).runif(20000)
    assert np.all((u > 0) & (u < 1))
    counts = np.histogram(u, bins=10, range=(0, 1))[0]
    chi2 = float(np.sum((counts - 2000) ** 2 / 2000))
    assert chi2 < 35.0                              # 9 df
    assert abs(u.mean() - 0.5) < 0.01


def test_runif_min_max():
    base = RRandom(42).runif(3)
    np.testing.assert_allclose(RRandom(42).runif(3, 2.0, 5.0), 2.0 + 3.0 * base, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(RRandom(42).runif(2, 1.5, 1.5), [1.5, 1.5])


def test_reproducible_and_seed_dependent():
    a, b = RRandom(123), RRandom(123)
    xa = [a.random() for _ in range(1500)]          # crosses two 624-word regenerations
    xb = [b.random() for _ in range(1500)]
    assert xa == xb
    assert RRandom(124).runif(5).tolist() != RRandom(123).runif(5).tolist()


def test_negative_seed_wraps_like_r_int32_cast():
    np.testing.assert_array_equal(RRandom(-1).runif(5), RRandom(2**32 - 1).runif(5))
    np.testing.assert_array_equal(RRandom(-42).runif(5), RRandom(2**32 - 42).runif(5))


@pytest.mark.parametrize("seed", [0, 1, 42, -7, 2**31 - 1])
def test_vectorised_stream_equals_pure_python_reference(seed):
    rng = RRandom(seed)
    mt = rng._mt.tolist()
    assert _twist_numpy(mt).tolist() == _twist_reference(mt)
    # a complete pure-Python generator over 1300 draws
    expected = []
    for _ in range(3):
        mt = _twist_reference(mt)
        expected.extend(_temper_reference(y) * 2.3283064365386963e-10 for y in mt)
    got = [rng.random() for _ in range(1300)]
    assert got == [_fixup(x) for x in expected[:1300]]


def test_fixup_keeps_draws_inside_the_open_interval():
    i2_32m1 = 2.328306437080797e-10
    assert _fixup(0.0) == 0.5 * i2_32m1
    assert _fixup(1.0) == 1.0 - 0.5 * i2_32m1
    assert _fixup(0.25) == 0.25


def test_sample_int_without_replacement_is_a_permutation():
    perm = RRandom(5).sample_int(50)
    assert sorted(perm.tolist()) == list(range(1, 51))
    part = RRandom(5).sample_int(50, 10)
    assert len(set(part.tolist())) == 10
    assert part.tolist() == perm[:10].tolist()      # same algorithm, stopped early


def test_sample_int_with_replacement_is_repeated_unif_index():
    ref = RRandom(8)
    expected = [ref.integers(6) + 1 for _ in range(30)]
    got = RRandom(8).sample_int(6, 30, replace=True)
    assert got.tolist() == expected
    assert len(set(expected)) < 30                  # with replacement: repeats occur


def test_sample_int_large_n_hashing_branch():
    got = RRandom(11).sample_int(2 * 10**7, 5)
    assert len(set(got.tolist())) == 5
    assert np.all((got >= 1) & (got <= 2 * 10**7))


def test_rrandom_bad_inputs():
    with pytest.raises(TypeError, match="seed"):
        RRandom(1.5)
    with pytest.raises(ValueError, match="seed"):
        RRandom(2**32)
    with pytest.raises(ValueError, match="seed"):
        RRandom(-(2**31))                           # R's NA_integer_
    rng = RRandom(1)
    with pytest.raises(ValueError, match="n"):
        rng.integers(0)
    with pytest.raises(TypeError, match="n"):
        rng.integers(2.0)
    with pytest.raises(TypeError, match="n"):
        rng.integers(True)
    with pytest.raises(ValueError, match="population"):
        rng.sample_int(3, 5)
    with pytest.raises(ValueError, match="size"):
        rng.sample_int(3, -1)
    with pytest.raises(ValueError, match="n"):
        rng.sample_int(0, 1)
    with pytest.raises(ValueError, match="min and max"):
        rng.runif(2, 1.0, 0.0)
    with pytest.raises(ValueError, match="x"):
        rng.sample(np.zeros((2, 2)))


# ------------------------------------------------------------------------------------------
# glm.fit, binomial
# ------------------------------------------------------------------------------------------

def _nll(beta, X, y):
    eta = X @ beta
    return float(np.sum(np.logaddexp(0.0, eta) - y * eta))


def _mle(X, y):
    """An independent MLE: plain Newton-Raphson on the log-likelihood (no QR, no IRLS
    stopping rule), run until the gradient vanishes to rounding."""
    beta = np.zeros(X.shape[1])
    for _ in range(100):
        p = expit(X @ beta)
        grad = X.T @ (p - y)
        if np.max(np.abs(grad)) < 1e-11:
            break
        beta = beta - np.linalg.solve((X * (p * (1 - p))[:, None]).T @ X, grad)
    assert np.max(np.abs(X.T @ (expit(X @ beta) - y))) < 1e-11
    # and it is a minimum of the negative log-likelihood, checked with scipy
    assert _nll(beta, X, y) <= minimize(_nll, beta + 0.01, args=(X, y)).fun + 1e-9
    return beta


@pytest.fixture
def logistic_data():
    rng = np.random.default_rng(12345)
    n = 200
    X = np.column_stack([np.ones(n), rng.normal(size=(n, 3))])
    beta = np.array([-0.4, 1.0, -0.7, 0.3])
    y = (rng.random(n) < expit(X @ beta)).astype(float)
    return X, y


def test_family_functions_match_r_c_code():
    assert _logit_linkinv(np.array([-40.0]))[0] == EPS / (1 + EPS)
    assert _logit_linkinv(np.array([40.0]))[0] == (1 / EPS) / (1 + 1 / EPS)
    assert _logit_linkinv(np.array([0.0]))[0] == 0.5
    np.testing.assert_array_equal(_logit_mu_eta(np.array([31.0, -31.0])), [EPS, EPS])
    assert _logit_mu_eta(np.array([0.0]))[0] == 0.25
    np.testing.assert_allclose(_binomial_dev_resids(np.array([1.0, 0.0]), np.array([0.5, 0.5])),
                               [2 * math.log(2)] * 2, rtol=1e-15)


def test_dqrls_full_rank_equals_least_squares():
    rng = np.random.default_rng(3)
    A, b = rng.normal(size=(30, 5)), rng.normal(size=30)
    coef, rank, pivot = _dqrls(A, b, 1e-11)
    assert rank == 5 and pivot.tolist() == [0, 1, 2, 3, 4]
    np.testing.assert_allclose(coef, np.linalg.lstsq(A, b, rcond=None)[0], rtol=1e-12, atol=1e-12)


def test_glm_matches_independent_mle(logistic_data):
    X, y = logistic_data
    fit = glm_binomial_fit(X, y)
    mle = _mle(X, y)
    np.testing.assert_allclose(fit.coefficients, mle, rtol=0, atol=1e-6)
    assert fit.converged and fit.iterations <= 8
    assert fit.rank == 4 and not fit.aliased.any()
    assert fit.deviance == pytest.approx(2 * _nll(mle, X, y), rel=1e-10)
    np.testing.assert_allclose(fit.linear_predictors, X @ fit.coefficients, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(fit.fitted_values, expit(fit.linear_predictors), rtol=1e-12)


def test_glm_stopping_rule_is_rs(logistic_data):
    X, y = logistic_data
    fit = glm_binomial_fit(X, y)
    h = fit.deviance_history
    assert len(h) == fit.iterations + 1
    crit = [abs(h[i] - h[i - 1]) / (abs(h[i]) + 0.1) for i in range(1, len(h))]
    assert crit[-1] < 1e-8 and all(c >= 1e-8 for c in crit[:-1])
    # a looser epsilon stops earlier, at the first iteration satisfying it
    loose = glm_binomial_fit(X, y, tol=1e-3)
    assert loose.iterations == next(i for i, c in enumerate(crit, 1) if c < 1e-3)


def test_glm_full_onehot_aliases_the_last_level():
    rng = np.random.default_rng(7)
    n = 200
    level = np.concatenate([np.arange(5), rng.integers(0, 5, size=n - 5)])
    y = (rng.random(n) < np.array([0.2, 0.4, 0.5, 0.6, 0.8])[level]).astype(float)
    X = np.column_stack([np.ones(n), np.eye(5)[level]])
    fit = glm_binomial_fit(X, y)
    assert fit.rank == 5
    assert fit.aliased.tolist() == [False] * 5 + [True]
    assert fit.pivot.tolist() == [0, 1, 2, 3, 4, 5]
    reduced = glm_binomial_fit(X[:, :5], y)
    np.testing.assert_allclose(fit.coefficients[:5], reduced.coefficients, rtol=1e-9, atol=1e-10)
    np.testing.assert_allclose(fit.predict_link(X), reduced.predict_link(X[:, :5]),
                               rtol=1e-9, atol=1e-10)
    # known answer: intercept-plus-treatment fit reproduces each level's empirical log-odds
    p = np.array([y[level == j].mean() for j in range(5)])
    np.testing.assert_allclose(fit.predict_link(np.column_stack([np.ones(5), np.eye(5)])),
                               np.log(p / (1 - p)), rtol=0, atol=1e-7)


def test_glm_zero_and_collinear_columns_are_aliased(logistic_data):
    X, y = logistic_data
    n = X.shape[0]
    Xz = np.column_stack([X[:, :2], np.zeros(n), X[:, 2:]])      # zero column at index 2
    fit = glm_binomial_fit(Xz, y)
    assert fit.rank == 4 and fit.aliased.tolist() == [False, False, True, False, False]
    assert fit.pivot.tolist() == [0, 1, 3, 4, 2]
    full = glm_binomial_fit(X, y)
    np.testing.assert_allclose(fit.predict_link(Xz), full.predict_link(X), rtol=1e-9, atol=1e-10)
    # a column equal to 2 * x1 - intercept is a combination of earlier columns
    Xc = np.column_stack([X[:, :2], 2 * X[:, 1] - 1, X[:, 2:]])
    fit_c = glm_binomial_fit(Xc, y)
    assert fit_c.rank == 4 and fit_c.aliased.tolist() == [False, False, True, False, False]
    np.testing.assert_allclose(fit_c.predict_link(Xc), full.predict_link(X), rtol=1e-9, atol=1e-9)


def _separable():
    x = np.linspace(-2, 2, 40)
    return np.column_stack([np.ones(40), x]), (x > 0.05).astype(float)


def test_glm_separable_data_runs_to_rs_stopping_point():
    X, y = _separable()
    with pytest.warns(GLMWarning) as record:
        fit = glm_binomial_fit(X, y)
    messages = {str(w.message) for w in record}
    assert "glm.fit: fitted probabilities numerically 0 or 1 occurred" in messages
    assert ("glm.fit: algorithm did not converge" in messages) == (not fit.converged)
    assert abs(fit.coefficients[1]) > 10            # diverging towards infinity
    assert fit.deviance < 1e-6
    h = fit.deviance_history
    crit = abs(h[-1] - h[-2]) / (abs(h[-1]) + 0.1)
    assert fit.converged == (crit < 1e-8)
    assert fit.converged or fit.iterations == 25
    assert all(abs(h[i] - h[i - 1]) / (abs(h[i]) + 0.1) >= 1e-8 for i in range(1, len(h) - 1))
    assert np.array_equal(fit.predict_link(X) > 0, y == 1)


def test_glm_iteration_cap():
    X, y = _separable()
    with pytest.warns(GLMWarning, match="did not converge"):
        fit = glm_binomial_fit(X, y, max_iter=3)
    assert not fit.converged and fit.iterations == 3 and len(fit.deviance_history) == 4
    h = fit.deviance_history
    assert abs(h[-1] - h[-2]) / (abs(h[-1]) + 0.1) >= 1e-8
    # the first three iterates of the uncapped fit are the same computation
    uncapped = glm_binomial_fit(X, y, warn=False)
    assert uncapped.deviance_history[:4] == h


def test_glm_warn_false_is_silent(recwarn):
    X, y = _separable()
    glm_binomial_fit(X, y, max_iter=3, warn=False)
    assert not [w for w in recwarn if issubclass(w.category, GLMWarning)]


def test_glm_constant_response_and_empty_model():
    X = np.column_stack([np.ones(10), np.arange(10.0)])
    fit = glm_binomial_fit(X, np.ones(10), warn=False)     # R: fitted values all ~1
    assert np.all(fit.fitted_values > 1 - 1e-6)
    empty = glm_binomial_fit(np.zeros((4, 0)), [0, 1, 1, 0])
    assert empty.rank == 0 and empty.iterations == 0
    assert empty.deviance == pytest.approx(8 * math.log(2), rel=1e-15)


def test_glm_bad_inputs():
    X = np.column_stack([np.ones(4), np.arange(4.0)])
    with pytest.raises(ValueError, match="X"):
        glm_binomial_fit(np.arange(4.0), [0, 1, 0, 1])
    with pytest.raises(ValueError, match="X"):
        glm_binomial_fit(np.zeros((0, 2)), [])
    with pytest.raises(ValueError, match="X"):
        glm_binomial_fit(np.where(X > 2, np.nan, X), [0, 1, 0, 1])
    with pytest.raises(ValueError, match="y"):
        glm_binomial_fit(X, [0, 1, 0])
    with pytest.raises(ValueError, match="y"):
        glm_binomial_fit(X, [0, 1, 2, 1])
    with pytest.raises(ValueError, match="y"):
        glm_binomial_fit(X, [[0, 1, 0, 1]])
    with pytest.raises(ValueError, match="max_iter"):
        glm_binomial_fit(X, [0, 1, 0, 1], max_iter=0)
    with pytest.raises(ValueError, match="tol"):
        glm_binomial_fit(X, [0, 1, 0, 1], tol=0.0)


# ------------------------------------------------------------------------------------------
# OneVsRestGLM
# ------------------------------------------------------------------------------------------

def test_ovr_is_one_glm_per_class(logistic_data):
    X, yb = logistic_data
    feats = X[:, 1:]
    labels = np.where(yb == 1, 3, np.where(feats[:, 0] > 0.5, 1, 0))
    clf = OneVsRestGLM().fit(feats, labels)
    assert clf.classes_.tolist() == [0, 1, 3]
    scores = clf.decision_function(feats)
    assert scores.shape == (200, 3)
    for k, a in enumerate(clf.classes_):
        fit = glm_binomial_fit(X, (labels == a).astype(float), warn=False)
        np.testing.assert_allclose(scores[:, k], X @ fit.coefficients, rtol=1e-12, atol=1e-12)
        np.testing.assert_array_equal(clf.coef_[k], fit.coefficients[1:])
        assert clf.intercept_[k] == fit.coefficients[0]
        assert clf.n_iter_[k] == fit.iterations and clf.converged_[k] == fit.converged
    assert clf.rank_.tolist() == [4, 4, 4]
    np.testing.assert_array_equal(clf.predict(feats), clf.classes_[scores.argmax(axis=1)])


def test_ovr_two_noncontiguous_classes(logistic_data):
    X, yb = logistic_data
    labels = np.where(yb == 1, 4, 2)
    clf = OneVsRestGLM().fit(X[:, 1:], labels)
    assert clf.classes_.tolist() == [2, 4]
    # "2 versus rest" is "4 versus rest" with the response flipped: negated MLE
    np.testing.assert_allclose(clf.coef_[0], -clf.coef_[1], rtol=0, atol=1e-6)
    np.testing.assert_allclose(clf.intercept_[0], -clf.intercept_[1], rtol=0, atol=1e-6)
    np.testing.assert_allclose(clf.coef_[1], _mle(X, yb)[1:], rtol=0, atol=1e-6)
    pred = clf.predict(X[:, 1:])
    assert set(pred.tolist()) <= {2, 4}
    np.testing.assert_array_equal(pred, np.where(X @ _mle(X, yb) > 0, 4, 2))


def test_ovr_predict_takes_first_maximum_on_ties():
    # no usable feature and no intercept: every coefficient aliased, every score exactly 0
    X = np.zeros((6, 1))
    clf = OneVsRestGLM(fit_intercept=False).fit(X, [5, 3, 9, 3, 5, 9])
    assert clf.rank_.tolist() == [0, 0, 0] and np.isnan(clf.coef_).all()
    np.testing.assert_array_equal(clf.decision_function(X), 0.0)
    assert clf.predict(X).tolist() == [3] * 6                    # which.max: the first
    # ties that are not in the first column
    clf.decision_function = lambda X: np.array([[1.0, 3.0, 3.0], [5.0, 5.0, 0.0], [-1.0, -2.0, -1.0]])
    assert clf.predict(np.zeros((3, 1))).tolist() == [5, 3, 3]


def test_ovr_classifies_separable_onehot_data_perfectly():
    # the chapter's setting: one-hot row and column of a 5 x 5 grid, deterministic expert
    rows, cols = np.divmod(np.arange(25), 5)
    phi = np.hstack([np.eye(5)[rows], np.eye(5)[cols]])
    expert = np.where(cols < 4, 3, 1)                              # "right", else "down"
    expert[cols == 4] = np.where(rows[cols == 4] < 4, 1, 0)
    states = np.tile(np.arange(25), 2)
    clf = OneVsRestGLM().fit(phi[states], expert[states])
    assert clf.classes_.tolist() == [0, 1, 3]
    np.testing.assert_array_equal(clf.predict(phi), expert)
    # r5 and c5 are combinations of the intercept and the other indicators: R's two NAs
    assert clf.rank_.tolist() == [9, 9, 9]
    assert np.isnan(clf.coef_).nonzero()[1].tolist() == [4, 9] * 3


def test_ovr_single_class():
    X = np.arange(8.0).reshape(4, 2)
    clf = OneVsRestGLM().fit(X, [6, 6, 6, 6])
    assert clf.classes_.tolist() == [6]
    assert clf.predict(X).tolist() == [6] * 4
    np.testing.assert_array_equal(clf.predict_proba(X), np.ones((4, 1)))
    assert np.all(clf.decision_function(X) > 10)


def test_ovr_predict_proba_normalises_logistic_scores(logistic_data):
    X, yb = logistic_data
    labels = np.where(yb == 1, 2, np.where(X[:, 1] > 0, 1, 0))
    clf = OneVsRestGLM().fit(X[:, 1:], labels)
    proba = clf.predict_proba(X[:, 1:])
    raw = expit(clf.decision_function(X[:, 1:]))
    np.testing.assert_allclose(proba, raw / raw.sum(axis=1, keepdims=True), rtol=1e-12)
    np.testing.assert_allclose(proba.sum(axis=1), 1.0, rtol=1e-14)
    np.testing.assert_array_equal(proba.argmax(axis=1), clf.decision_function(X[:, 1:]).argmax(axis=1))
    # very negative scores (separable classes far from a point) stay finite
    far = clf.predict_proba(np.full((1, 3), 1e3))
    assert np.all(np.isfinite(far)) and far.sum() == pytest.approx(1.0)


def test_ovr_bad_inputs():
    X = np.arange(12.0).reshape(6, 2)
    y = [0, 1, 0, 1, 1, 0]
    with pytest.raises(NotFittedError, match="not fitted"):
        OneVsRestGLM().predict(X)
    with pytest.raises(ValueError, match="X"):
        OneVsRestGLM().fit(np.arange(6.0), y)
    with pytest.raises(ValueError, match="X"):
        OneVsRestGLM().fit(np.zeros((0, 2)), [])
    with pytest.raises(ValueError, match="X"):
        OneVsRestGLM().fit(np.where(X > 10, np.inf, X), y)
    with pytest.raises(ValueError, match="y"):
        OneVsRestGLM().fit(X, y[:5])
    with pytest.raises(ValueError, match="y"):
        OneVsRestGLM().fit(X, [0, 1, np.nan, 1, 1, 0])
    with pytest.raises(ValueError, match="max_iter"):
        OneVsRestGLM(max_iter=0).fit(X, y)
    clf = OneVsRestGLM().fit(X, y)
    with pytest.raises(ValueError, match="features"):
        clf.predict(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="X"):
        clf.decision_function(np.zeros(2))
    assert clf.predict(np.zeros((0, 2))).shape == (0,)             # empty input is fine
    assert clf.predict_proba(np.zeros((0, 2))).shape == (0, 2)



# ------------------------------------------------------------------------------------------
# dqrdc2: R's limited column pivoting
# ------------------------------------------------------------------------------------------

def _dqrdc2_rule(X, tol):
    """dqrdc2's decisions recomputed independently of it: columns are tested left to right; one
    whose part orthogonal to the columns kept before it has a norm below ``tol`` times its own
    norm (1 for a zero column) is moved to the end and never tested again; only the first
    ``min(n, p)`` positions are tested; the rank is ``min(columns not moved, n)``."""
    n, p = X.shape
    order, k, pos = list(range(p)), p, 0
    norms = np.linalg.norm(X, axis=0)
    while pos < min(n, p) and pos < k:
        j = order[pos]
        resid = X[:, j]
        if pos:
            kept = X[:, order[:pos]]
            resid = resid - kept @ np.linalg.lstsq(kept, resid, rcond=None)[0]
        if np.linalg.norm(resid) < tol * (norms[j] if norms[j] > 0 else 1.0):
            order.append(order.pop(pos))
            k -= 1
        else:
            pos += 1
    return min(k, n), order


def _qr_problems(count, seed):
    """Matrices whose dqrdc2 decisions are far from the tolerance either way: aliased and zero
    columns, a column zero below the diagonal, columns 2^-20 from aliased (kept), rows weighted
    over many orders of magnitude, fewer rows than columns."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        n, p = int(rng.integers(1, 40)), int(rng.integers(1, 10))
        X = rng.normal(size=(n, p)) * np.exp(rng.normal(0.0, 3.0, size=(n, 1)))
        for j in range(2, p):
            u = rng.random()
            if u < 0.25:
                X[:, j] = X[:, 0] - 2.0 * X[:, 1]                       # aliased
            elif u < 0.35:
                X[:, j] = X[:, 0] + 2.0**-20 * X[:, 1]                  # nearly, but kept
        if p > 1 and rng.random() < 0.15:
            X[:, int(rng.integers(p))] = 0.0
        if p > 1 and n > 1 and rng.random() < 0.15:
            X[1:, 1] = 0.0
        yield X


def test_dqrdc2_keeps_and_cycles_columns_by_rs_rule():
    n_cycled = n_short = 0
    for X in _qr_problems(150, 11):
        qr, k, qraux, pivot = _dqrdc2(X, 1e-11)
        rank, order = _dqrdc2_rule(X, 1e-11)
        assert (k, pivot.tolist()) == (rank, order)
        assert sorted(pivot.tolist()) == list(range(X.shape[1]))
        n_cycled += k < min(X.shape)
        n_short += X.shape[0] < X.shape[1]
    assert n_cycled > 20 and n_short > 10


def test_dqrdc2_known_answer_from_r_with_fewer_rows_than_columns():
    # R 4.2.2: q <- qr(cbind(0, matrix(c(1,2,3,4,5,7,1,0,2,3,3,1), 3)), tol = 1e-11)
    # q$rank: 3; q$pivot: 2 3 4 5 1 (the zero column goes to the very end, past column n)
    X = np.column_stack([np.zeros(3),
                         np.array([1, 2, 3, 4, 5, 7, 1, 0, 2, 3, 3, 1.0]).reshape(4, 3).T])
    _, k, _, pivot = _dqrdc2(X, 1e-11)
    assert k == 3 and (pivot + 1).tolist() == [2, 3, 4, 5, 1]


@pytest.mark.parametrize("k, kept", [(30, True), (35, True), (38, False), (45, False)])
def test_dqrdc2_decides_near_its_tolerance_from_recomputed_norms(k, kept):
    # a column 2^-k from a combination of the first two: its residual ratio is ~2^-k, here
    # 9.3e-10, 2.9e-11 (both kept), 3.6e-12, 2.8e-14 (both cycled) against tol = 1e-11. The
    # norm downdate loses every digit at such a cancellation, so these decisions rest on
    # dqrdc2's recomputation of the remaining norm (the |tt| < 1e-6 branch).
    rng = np.random.default_rng(k)
    base = np.round(rng.normal(size=(50, 2)) * 64) / 64
    z = np.round(rng.normal(size=50) * 8) / 8
    z -= base @ np.linalg.lstsq(base, z, rcond=None)[0]           # orthogonal to the others
    z /= np.linalg.norm(z)
    col = base[:, 0] + base[:, 1]
    X = np.column_stack([base, col + 2.0**-k * np.linalg.norm(col) * z])
    ratio = 2.0**-k * np.linalg.norm(col) / np.linalg.norm(X[:, 2])
    assert (ratio > 1e-11) == kept and not 0.5 < ratio / 1e-11 < 2   # rounding is ~1e-16
    _, rank, _, pivot = _dqrdc2(X, 1e-11)
    assert rank == (3 if kept else 2) and pivot.tolist() == [0, 1, 2]


def test_dqrls_rank_deficient_is_least_squares_on_the_kept_columns():
    for X in _qr_problems(60, 12):
        b = np.random.default_rng(X.shape[0]).normal(size=X.shape[0])
        coef, k, pivot = _dqrls(X, b, 1e-11)
        kept = pivot[:k]
        assert np.all(coef[k:] == 0.0)
        if k:
            ref = np.linalg.lstsq(X[:, kept], b, rcond=None)[0]
            fitted, ref_fitted = X[:, kept] @ coef[:k], X[:, kept] @ ref
            assert np.linalg.norm(fitted - ref_fitted) <= 1e-8 * max(1.0, np.linalg.norm(b))


# ------------------------------------------------------------------------------------------
# The robustness check reaches the glm's design
# ------------------------------------------------------------------------------------------

def test_glm_design_is_moved_under_the_robustness_check_and_its_decisions_hold(
        monkeypatch, logistic_data):
    from companion.core import checks as _checks

    X, y = logistic_data
    monkeypatch.delenv(_checks.PERTURB_ENV, raising=False)
    ref = glm_binomial_fit(X, y)
    monkeypatch.setenv(_checks.PERTURB_ENV, "1e-12")
    monkeypatch.setattr(_checks, "_perturb_rng", None)
    got = glm_binomial_fit(X, y)                 # y (0/1) is exempt; X moves in its last bits
    assert not np.array_equal(got.coefficients, ref.coefficients)
    np.testing.assert_allclose(got.coefficients, ref.coefficients, rtol=1e-9)
    assert (got.rank, got.iterations, got.converged) == (ref.rank, ref.iterations, ref.converged)


def test_ovr_warns_when_it_stops_at_max_iter_on_data_that_are_not_separated():
    import warnings

    from sklearn.exceptions import ConvergenceWarning
    X = np.arange(6.0)[:, None]
    y = [0, 0, 1, 0, 1, 1]                         # overlapping classes: the MLE exists
    with pytest.warns(ConvergenceWarning, match=r"OneVsRestGLM stopped at max_iter=2 without "
                                                r"converging: classes \[0, 1\] are not separated"):
        capped = OneVsRestGLM(max_iter=2).fit(X, y)
    assert not capped.converged_.any() and capped.n_iter_.tolist() == [2, 2]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert OneVsRestGLM().fit(X, y).converged_.all()          # the default cap suffices
        # separated classes: the estimate does not exist and IRLS stops where max_iter stops
        # it, as R's does (the source chapter's data); reported in converged_, not warned
        sep = OneVsRestGLM(max_iter=10).fit(X, [2, 2, 4, 2, 9, 9])
        assert sep.converged_.tolist() == [True, True, False] and sep.n_iter_[2] == 10
        # a class that stops early for another reason than the cap is not this warning's
        assert OneVsRestGLM().fit(X, [6] * 6).classes_.tolist() == [6]
    # the mixed case warns for the classes that are not separated only
    with pytest.warns(ConvergenceWarning, match=r"classes \[2, 4\] are not"):
        OneVsRestGLM(max_iter=2).fit(X, [2, 2, 4, 2, 9, 9])


def test_separation_is_decided_exactly():
    from companion.core.rstats import _separated
    Z = np.column_stack([np.ones(6), np.arange(6.0)])
    assert _separated(Z, np.array([0, 0, 0, 1, 1, 1]))            # complete separation
    assert _separated(Z, np.array([0, 0, 1, 0, 1, 1])) is False   # overlap
    # quasi-complete: x = 2 holds both labels, everything else is split at it
    Zq = np.column_stack([np.ones(6), [0.0, 1, 2, 2, 3, 4]])
    assert _separated(Zq, np.array([0, 0, 0, 1, 1, 1]))
    # an aliased column (a copy of the intercept) separates nothing by itself
    Za = np.column_stack([Z, np.ones(6)])
    assert not _separated(Za, np.array([0, 0, 1, 0, 1, 1]))
    # last-bit changes of an aliased design do not create a separation
    rng = np.random.default_rng(0)
    assert not _separated(Za * (1 + 1e-12 * rng.uniform(-1, 1, Za.shape)),
                          np.array([0, 0, 1, 0, 1, 1]))


# ------------------------------------------------------------------------------------------
# irls_binomial: the loop that runs, and IRLS as the textbooks write it
# ------------------------------------------------------------------------------------------

def _textbook_irls(X, y, iterations):
    """IRLS for logistic regression written from the formulas (plain numpy least squares):
    z = eta + (y - mu) / mu', w = mu'^2 / V(mu), beta = argmin sum w (z - X b)^2."""
    mu = (y + 0.5) / 2.0
    eta = np.log(mu / (1 - mu))
    devs = [_deviance_of(y, mu)]
    for _ in range(iterations):
        d_mu = mu * (1 - mu)
        z = eta + (y - mu) / d_mu
        sw = np.sqrt(d_mu ** 2 / (mu * (1 - mu)))
        beta = np.linalg.lstsq(X * sw[:, None], z * sw, rcond=None)[0]
        eta = X @ beta
        mu = expit(eta)
        devs.append(_deviance_of(y, mu))
    return beta, devs


def _deviance_of(y, mu):
    return float(-2 * np.sum(y * np.log(mu) + (1 - y) * np.log(1 - mu)))


def test_irls_binomial_is_the_textbook_iteration(logistic_data):
    X, y = logistic_data
    fit = irls_binomial(X, y)
    beta, devs = _textbook_irls(X, y, fit.iterations)
    np.testing.assert_allclose(fit.deviance_history, devs, rtol=1e-12)
    np.testing.assert_allclose(fit.coefficients, beta, rtol=1e-10)
    # ... and it stopped by R's deviance test, the iteration before it had not
    crit = np.abs(np.diff(devs)) / (np.abs(devs[1:]) + 0.1)
    assert fit.converged and crit[-1] < 1e-8 <= crit[-2]


def test_glm_binomial_fit_is_irls_binomial_after_its_checks(monkeypatch, logistic_data):
    monkeypatch.delenv("COMPANION_PERTURB", raising=False)      # the same X, bit for bit
    X, y = logistic_data
    for args in [(X, y), _separable()]:
        a, b = glm_binomial_fit(*args, warn=False), irls_binomial(*args, warn=False)
        for field in ("coefficients", "pivot", "linear_predictors", "fitted_values",
                      "deviance_history"):
            got, want = np.asarray(getattr(a, field)), np.asarray(getattr(b, field))
            assert got.tobytes() == want.tobytes()
        assert (a.rank, a.iterations, a.converged, a.deviance) == (b.rank, b.iterations,
                                                                  b.converged, b.deviance)


def _patched(monkeypatch, name, calls, bad):
    """Make rstats.<name> return bad(result) on the given (1-based) calls."""
    original = getattr(rstats, name)
    count = [0]

    def wrapper(*args):
        count[0] += 1
        out = original(*args)
        return bad(out) if count[0] in calls else out

    monkeypatch.setattr(rstats, name, wrapper)


def test_step_halving_when_mu_leaves_the_unit_interval(monkeypatch, logistic_data):
    X, y = logistic_data
    ref = glm_binomial_fit(X, y)
    # the second iterate is declared invalid, and R's loop re-tests it (call 3): one halving
    # back towards the first, which is valid (call 4)
    _patched(monkeypatch, "_binomial_validmu", {2, 3}, lambda ok: False)
    with pytest.warns(GLMWarning, match="step size truncated: out of bounds") as record:
        fit = glm_binomial_fit(X, y)
    assert all(w.filename == __file__ for w in record)            # the caller's line
    assert fit.converged and not fit.boundary                      # only the last one counts
    assert fit.deviance_history[:2] == ref.deviance_history[:2]
    assert fit.deviance_history[2] != ref.deviance_history[2]      # the halved iterate
    np.testing.assert_allclose(fit.coefficients, ref.coefficients, rtol=1e-6)   # same MLE
    # invalid at the first iteration: no previous coefficients to halve towards (R's error)
    monkeypatch.undo()
    _patched(monkeypatch, "_binomial_validmu", {1}, lambda ok: False)
    with pytest.raises(FloatingPointError, match="no valid set of coefficients"):
        glm_binomial_fit(X, y)
    # never valid again: R's inner loop gives up
    monkeypatch.undo()
    _patched(monkeypatch, "_binomial_validmu", set(range(2, 100)), lambda ok: False)
    with pytest.raises(FloatingPointError, match="inner loop 2; cannot correct step size"):
        with pytest.warns(GLMWarning):
            glm_binomial_fit(X, y)


def test_step_halving_on_divergence_and_the_boundary_warning(monkeypatch, logistic_data):
    X, y = logistic_data
    n_iter = glm_binomial_fit(X, y).iterations
    # deviance calls: the start, then one per iteration (+1 per halving), then the result's;
    # an infinite deviance at the last iteration leaves the fit at the boundary
    _patched(monkeypatch, "_binomial_dev_resids", {1 + n_iter}, lambda d: d + np.inf)
    with pytest.warns(GLMWarning) as record:
        fit = glm_binomial_fit(X, y)
    messages = [str(w.message) for w in record]
    assert messages[0] == "step size truncated due to divergence"
    assert "glm.fit: algorithm stopped at boundary value" in messages
    assert fit.boundary and all(w.filename == __file__ for w in record)


def test_non_finite_coefficients_stop_at_the_previous_iterate(monkeypatch, logistic_data):
    X, y = logistic_data
    capped = glm_binomial_fit(X, y, max_iter=2, warn=False)
    _patched(monkeypatch, "_dqrls", {3}, lambda out: (out[0] * np.nan, out[1], out[2]))
    with pytest.warns(GLMWarning) as record:
        fit = glm_binomial_fit(X, y)
    assert [str(w.message) for w in record] == ["non-finite coefficients at iteration 3",
                                                "glm.fit: algorithm did not converge"]
    assert all(w.filename == __file__ for w in record)
    assert not fit.converged and fit.iterations == 3
    np.testing.assert_array_equal(fit.coefficients, capped.coefficients)
    monkeypatch.undo()
    _patched(monkeypatch, "_dqrls", {1}, lambda out: (out[0] * np.nan, out[1], out[2]))
    with pytest.raises(FloatingPointError, match="before any valid coefficients"):
        glm_binomial_fit(X, y, warn=False)


def test_family_values_that_cannot_be_used_are_rs_errors(monkeypatch, logistic_data):
    X, y = logistic_data
    for name, bad, msg in [("_binomial_variance", lambda v: v * np.nan, "NAs in V"),
                           ("_binomial_variance", lambda v: v * 0.0, "0s in V"),
                           ("_logit_mu_eta", lambda d: d * np.nan, r"NAs in d\(mu\)")]:
        with monkeypatch.context() as mp:
            _patched(mp, name, {2}, bad)
            with pytest.raises(FloatingPointError, match=msg):
                glm_binomial_fit(X, y)


# ------------------------------------------------------------------------------------------
# OneVsRestGLM is a scikit-learn estimator
# ------------------------------------------------------------------------------------------

#: The checks of sklearn.utils.estimator_checks that OneVsRestGLM fails, and why. All the
#: others pass (the test below runs them); these are run as strict xfails, so a check that
#: starts to pass (say after a change of check_n_features' message) must leave the list.
SKLEARN_CHECKS_FAILED = {
    # R's semantics: one glm per class and which.max, also for two classes
    "check_classifiers_train": "decision_function has one column per class also for two "
                               "classes (R fits both 'a versus the rest' glms); scikit-learn's "
                               "binary convention is one column",
    "check_classifiers_classes": "the same: a binary decision_function of shape (n, 2)",
    "check_estimators_empty_data_messages": "X without columns is R's intercept-only model "
                                            "y ~ 1 (or R's empty model), which R fits",
    # the package's conventions
    "check_supervised_y_2d": "a y of shape (n, 1) is refused at the door, not flattened",
    "check_n_features_in_after_fitting": "companion.core.checks.check_n_features words its "
                                         "error 'X has 1 features, but the model was fitted "
                                         "with 4', not scikit-learn's 'is expecting 4 features "
                                         "as input'",
}


@parametrize_with_checks([OneVsRestGLM()], expected_failed_checks=lambda est: SKLEARN_CHECKS_FAILED,
                         xfail_strict=True)
def test_ovr_passes_scikit_learns_estimator_checks(estimator, check):
    check(estimator)


def test_ovr_get_params_set_params_clone_and_pickle(logistic_data):
    import pickle

    from sklearn.base import clone

    X, yb = logistic_data
    labels = np.where(yb == 1, 2, np.where(X[:, 1] > 0, 1, 0))
    clf = OneVsRestGLM(fit_intercept=True, max_iter=np.int64(30), tol=1e-9)
    assert clf.get_params() == {"fit_intercept": True, "max_iter": 30, "tol": 1e-9}
    assert type(clf.max_iter) is np.int64                   # stored as given
    assert clf.fit(X[:, 1:], labels) is clf                 # fit returns self
    twin = clone(clf)
    assert twin.get_params() == clf.get_params() and not hasattr(twin, "fits_")
    assert twin.set_params(max_iter=5) is twin and twin.max_iter == 5 and clf.max_iter == 30
    learned = sorted(k for k in vars(clf) if k not in clf.get_params())
    assert learned and all(k.endswith("_") for k in learned)
    again = pickle.loads(pickle.dumps(clf))
    for method in ("decision_function", "predict", "predict_proba"):
        np.testing.assert_array_equal(getattr(again, method)(X[:, 1:]),
                                      getattr(clf, method)(X[:, 1:]))
    assert clf.score(X[:, 1:], labels) == np.mean(clf.predict(X[:, 1:]) == labels)
    for method in ("decision_function", "predict", "predict_proba"):
        with pytest.raises(NotFittedError, match="OneVsRestGLM is not fitted"):
            getattr(OneVsRestGLM(), method)(X[:, 1:])
    with pytest.raises(NotFittedError):
        OneVsRestGLM().score(X[:, 1:], labels)


def test_ovr_refuses_what_is_not_a_dense_real_matrix_or_class_labels():
    from scipy import sparse

    X = np.arange(12.0).reshape(6, 2)
    y = [0, 1, 0, 1, 1, 0]
    with pytest.raises(TypeError, match="X must be a dense array.*sparse.*toarray"):
        OneVsRestGLM().fit(sparse.csr_matrix(X), y)
    with pytest.raises(ValueError, match="X must hold real numbers.*Complex data not supported"):
        OneVsRestGLM().fit(X + 1j, y)
    bad = X.astype(object)
    bad[0, 0] = {"a": 1}
    with pytest.raises(TypeError, match="X must be a numeric array"):
        OneVsRestGLM().fit(bad, y)
    with pytest.raises(ValueError, match=r"X must be 2-dimensional, got shape \(6,\). Reshape"):
        OneVsRestGLM().fit(X[:, 0], y)
    with pytest.raises(ValueError, match="X must contain only finite values, got NaN$"):
        OneVsRestGLM().fit(np.where(X == 3, np.nan, X), y)
    with pytest.raises(ValueError, match="got NaN and inf"):
        OneVsRestGLM().fit(np.where(X == 3, np.nan, np.where(X == 4, -np.inf, X)), y)
    with pytest.raises(ValueError, match="y must be given"):
        OneVsRestGLM().fit(X, None)
    with pytest.raises(ValueError, match="y must hold class labels, got continuous values such "
                                         "as 0.5"):
        OneVsRestGLM().fit(X, [0, 1, 0.5, 1, 1, 0])
    with pytest.raises(ValueError, match="y must hold class labels, got complex"):
        OneVsRestGLM().fit(X, np.array(y) + 1j)
    # whole-number floats, strings and bools are class labels
    assert OneVsRestGLM().fit(X, np.array(y, dtype=float)).classes_.tolist() == [0.0, 1.0]
    assert OneVsRestGLM().fit(X, list("abaabb")).classes_.tolist() == ["a", "b"]
    assert OneVsRestGLM().fit(X, np.array(y, dtype=bool)).classes_.tolist() == [False, True]
