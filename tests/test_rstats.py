"""Tests for companion.rstats: R's random stream, R's glm.fit (binomial) and OneVsRestGLM.

Known answers come from R (printed values quoted in the tests), from hand derivations of
R's algorithms from those printed uniforms, and from an independent maximum-likelihood fit.
"""

import math

import numpy as np
import pytest
from scipy.optimize import minimize
from scipy.special import expit

from companion.rstats import (GLMWarning, OneVsRestGLM, RRandom, glm_binomial_fit,
                              _dqrdc2, _dqrsl_coef,
                              _dqrls, _fixup, _logit_linkinv, _logit_mu_eta,
                              _binomial_dev_resids, _temper_reference, _twist_numpy,
                              _twist_reference)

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
    with pytest.raises(RuntimeError, match="not fitted"):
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


# ---------------------------------------------------------------------- lockstep one-vs-rest


def _fits_equal(a, b):
    """Two GLMFit objects bit for bit (NaN where R reports NA)."""
    return (np.array_equal(a.coefficients, b.coefficients, equal_nan=True)
            and a.rank == b.rank and np.array_equal(a.pivot, b.pivot)
            and a.iterations == b.iterations and a.converged == b.converged
            and a.boundary == b.boundary and a.deviance == b.deviance
            and np.array_equal(a.linear_predictors, b.linear_predictors)
            and np.array_equal(a.fitted_values, b.fitted_values)
            and a.deviance_history == b.deviance_history)


def _one_at_a_time(X, y):
    design = np.column_stack([np.ones(len(X)), X])
    return [glm_binomial_fit(design, (y == a).astype(float), warn=False) for a in np.unique(y)]


def _random_problems(n_problems, seed):
    rng = np.random.default_rng(seed)
    for _ in range(n_problems):
        n, p = int(rng.integers(2, 60)), int(rng.integers(1, 8))
        X = rng.normal(size=(n, p))
        if rng.random() < 0.3:
            X[:, -1] = 2.0 * X[:, 0]                       # aliased column: NA coefficient
        if rng.random() < 0.3:
            X = np.round(X)                                # ties and exact zeros
        if rng.random() < 0.2:
            X[:, 0] = 0.0                                  # a zero column
        yield X, rng.integers(0, int(rng.integers(2, 5)), size=n)


@pytest.mark.parametrize("seed", range(4))
def test_one_vs_rest_lockstep_is_bitwise_the_one_response_port(seed):
    for X, y in _random_problems(40, seed):
        clf = OneVsRestGLM().fit(X, y)
        for fast, slow in zip(clf.fits_, _one_at_a_time(X, y)):
            assert _fits_equal(fast, slow)


def test_one_vs_rest_lockstep_keeps_the_ports_bits_for_any_memory_layout():
    # the compiled QR reads values only; the linear predictor is numpy's product on X as
    # given, as in the port, so a column-major design gives the port's bits too
    for X, y in _random_problems(30, 11):
        F = np.asfortranarray(X)
        clf = OneVsRestGLM(fit_intercept=False).fit(F, y)
        slow = [glm_binomial_fit(F, (y == a).astype(float), warn=False) for a in np.unique(y)]
        assert all(_fits_equal(f, s) for f, s in zip(clf.fits_, slow))


def test_one_vs_rest_without_the_compiled_kernel_fits_one_class_at_a_time(monkeypatch):
    import companion.rstats as rstats

    problems = list(_random_problems(10, 12))
    fast = [OneVsRestGLM().fit(X, y).fits_ for X, y in problems]
    monkeypatch.setattr(rstats, "_linpack_kernel", lambda: None)
    for (X, y), fits in zip(problems, fast):
        slow = OneVsRestGLM().fit(X, y).fits_
        assert all(_fits_equal(f, s) for f, s in zip(fits, slow))


def test_compiled_kernel_is_used_only_if_it_reproduces_the_port():
    from companion import _linpack

    good = _linpack.kernel()
    assert _linpack._self_check(good)

    class OffByARounding:                       # e.g. a BLAS that sums in another order
        def qr_coef(self, x, y, tol):
            coef, rank, pivot = good.qr_coef(x, y, tol)
            coef[:, 0] = np.nextafter(coef[:, 0], np.inf)
            return coef, rank, pivot

        def link_deviance(self, *args):
            return good.link_deviance(*args)

    class DevianceOffByARounding(OffByARounding):   # e.g. a log that rounds otherwise
        def qr_coef(self, x, y, tol):
            return good.qr_coef(x, y, tol)

        def link_deviance(self, *args):
            mu, mu_eta, valid, dev = good.link_deviance(*args)
            return mu, mu_eta, valid, np.nextafter(dev, np.inf)

    assert not _linpack._self_check(OffByARounding())
    assert not _linpack._self_check(DevianceOffByARounding())


def test_compiled_inverse_link_and_deviance_are_the_ports():
    from companion._linpack import kernel
    from companion.rstats import _DBL_EPSILON, _THRESH

    rng = np.random.default_rng(5)
    eta = rng.normal(0.0, 15.0, (4, 200))                   # many entries past R's clamp
    eta[0, :3] = np.nan, -np.inf, np.inf
    Y = (rng.random((4, 200)) < 0.4).astype(float)
    Y[3] = rng.random(200)                                  # proportions, not only 0 and 1
    with np.errstate(invalid="ignore"):
        mu, mu_eta, valid, dev = kernel().link_deviance(eta, Y, _THRESH, _DBL_EPSILON)
        ref_mu, ref_mu_eta = _logit_linkinv(eta), _logit_mu_eta(eta)
    np.testing.assert_array_equal(mu, ref_mu)
    np.testing.assert_array_equal(mu_eta, ref_mu_eta)
    assert valid.tolist() == [False, True, True, True]      # a NaN mu is not a valid mu
    with np.errstate(invalid="ignore"):
        ref_dev = [float(np.sum(_binomial_dev_resids(y, m))) for y, m in zip(Y, ref_mu)]
    np.testing.assert_array_equal(dev[1:], ref_dev[1:])
    assert np.isnan(dev[0]) and np.isnan(ref_dev[0])


def test_compiled_irls_step_flags_what_the_port_refits_alone():
    from companion._linpack import kernel

    X = np.column_stack([np.ones(4), [0.0, 1.0, 2.0, 3.0]])
    Y = np.array([[0.0, 1.0, 0.0, 1.0], [1.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 1.0]])
    eta = np.zeros((3, 4))
    mu, mu_eta = np.full((3, 4), 0.5), np.full((3, 4), 0.25)
    mu_eta[1, 2] = 0.0                                      # a zero weight: the port's branch
    eta[2, 0] = np.inf                                      # an infinite working response
    flag, start, rank, pivot = kernel().irls_step(X, eta, mu, mu_eta, Y, 1e-11)
    assert flag.tolist() == [0, 1, 2]
    # class 0 is one weighted least-squares step of the port: w = sqrt(mu.eta^2 / V(mu))
    w, z = np.sqrt(0.25 ** 2 / 0.25), (Y[0] - 0.5) / 0.25
    coef, k, piv = _dqrls(X * w, z * w, 1e-11)
    assert rank[0] == k and pivot[0].tolist() == piv.tolist()
    assert start[0][piv].tolist() == coef.tolist()


def test_one_vs_rest_lockstep_on_the_demos_cloning_fits():
    from companion.demos import collect_demonstrations
    from companion.features import onehot_states, row_col_onehot
    from companion.worlds import source_gridworld
    from companion.planning import value_iteration
    world = source_gridworld()
    expert = value_iteration(world, terminal_value="reward").policy
    checked = 0
    for phi in (row_col_onehot(world), onehot_states(world)):
        for n_eps in (5, 20, 80):
            for seed in range(3):
                demos = collect_demonstrations(world, expert, n_eps,
                                               np.random.default_rng([seed, n_eps]),
                                               epsilon=0.15, max_steps=50)
                X = np.asarray(phi)[demos.states]
                clf = OneVsRestGLM().fit(X, demos.actions)
                slow = _one_at_a_time(X, demos.actions)
                assert all(_fits_equal(f, s) for f, s in zip(clf.fits_, slow))
                checked += len(slow)
    assert checked >= 60 and any(np.isnan(f.coefficients).any() for f in slow)


def _onehot_problems(n_problems, seed):
    """The demo's kind of design: one-hot row and column of a 5 x 5 grid (so two columns are
    aliased, and rows or columns never visited give zero columns), 4 labels, n up to 2000."""
    rng = np.random.default_rng(seed)
    eye = np.eye(5)
    for _ in range(n_problems):
        n = int(rng.choice([3, 8, 40, 200, 2000]))
        n_cells = int(rng.integers(1, 26))
        cells = rng.choice(25, size=n_cells, replace=False)
        s = rng.choice(cells, size=n)
        X = np.hstack([eye[s // 5], eye[s % 5]])
        if rng.random() < 0.5:                              # labels mostly a function of s
            y = (s * 7 + 3) % 4
            flip = rng.random(n) < 0.1
            y[flip] = rng.integers(0, 4, size=int(flip.sum()))
        else:
            y = rng.integers(0, 4, size=n)
        yield X, y


@pytest.mark.parametrize("seed", range(3))
def test_one_vs_rest_lockstep_is_bitwise_the_port_on_onehot_designs(seed):
    n_aliased = 0
    for X, y in _onehot_problems(25, seed):
        clf = OneVsRestGLM().fit(X, y)
        slow = _one_at_a_time(X, y)
        assert len(clf.fits_) == len(slow)
        for fast, ref in zip(clf.fits_, slow):
            assert _fits_equal(fast, ref)
            n_aliased += int(np.isnan(fast.coefficients).sum())
    assert n_aliased > 0                                    # rank-deficient fits were checked


def test_compiled_qr_and_solve_are_bitwise_the_one_matrix_port():
    # different matrices in one stack, with different ranks (aliased and zero columns, a
    # column zero below the diagonal only, rows weighted over many orders of magnitude), so
    # every class-by-class branch is exercised
    from companion._linpack import kernel

    run = kernel()
    assert run is not None                      # pip's numpy on this machine: compiled
    rng = np.random.default_rng(2024)
    for _ in range(60):
        n_c, n, p = int(rng.integers(1, 5)), int(rng.integers(2, 60)), int(rng.integers(1, 12))
        x = rng.normal(size=(n_c, n, p)) * np.exp(rng.normal(0.0, 3.0, size=(n_c, n, 1)))
        for c in range(n_c):
            kind = rng.integers(0, 4)
            if kind == 1 and p > 1:
                x[c, :, -1] = 3.0 * x[c, :, 0]
            elif kind == 2:
                x[c, :, int(rng.integers(0, p))] = 0.0
            elif kind == 3 and p > 1 and n > 1:
                x[c, 1:, 1] = 0.0
        y = rng.normal(size=(n_c, n))
        coef, k, pivot = run.qr_coef(x.copy(), y.copy(), 1e-7)
        for c in range(n_c):
            qr1, k1, qraux1, pivot1 = _dqrdc2(x[c], 1e-7)
            assert k[c] == k1 and pivot[c].tolist() == pivot1.tolist()
            ref = np.zeros(p)
            if k1 > 0:
                ref[:k1] = _dqrsl_coef(qr1, qraux1, k1, y[c])
            assert coef[c].tolist() == ref.tolist()


# ------------------------------------------------------------------------- solver="grouped"

def _agree_to_rounding(a, b, rtol):
    """Two GLMFit objects with the same decisions and coefficients equal to ``rtol``."""
    assert a.rank == b.rank and a.pivot.tolist() == b.pivot.tolist()
    assert a.iterations == b.iterations and a.converged == b.converged
    assert np.array_equal(np.isnan(a.coefficients), np.isnan(b.coefficients))
    kept = ~np.isnan(a.coefficients)
    scale = np.maximum(1.0, np.abs(a.coefficients[kept]))
    assert np.all(np.abs(a.coefficients[kept] - b.coefficients[kept]) <= rtol * scale)
    assert b.deviance == pytest.approx(a.deviance, rel=1e-9, abs=1e-12)
    assert len(a.deviance_history) == len(b.deviance_history)
    np.testing.assert_allclose(b.deviance_history, a.deviance_history, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(b.fitted_values, a.fitted_values, rtol=1e-8, atol=1e-14)


def _grouped_problems(n_problems, seed):
    """Non-separable logistic data on few distinct rows (repeats), some aliased or zero
    columns: fits where R's rank decisions are clear-cut."""
    rng = np.random.default_rng(seed)
    for _ in range(n_problems):
        m, p = int(rng.integers(4, 30)), int(rng.integers(1, 6))
        base = rng.normal(size=(m, p))
        if p > 1 and rng.random() < 0.4:
            base[:, -1] = base[:, 0] - 0.5 * base[:, 1 % p]       # aliased
        if rng.random() < 0.2:
            base[:, 0] = 0.0                                      # zero column
        n = int(rng.integers(3 * m, 40 * m))
        rows = rng.integers(0, m, size=n)
        X = base[rows]
        y = rng.integers(0, int(rng.integers(2, 5)), size=n)      # labels unrelated to X
        yield X, y


@pytest.mark.parametrize("seed", range(3))
def test_grouped_solver_is_the_port_up_to_rounding(seed):
    n_aliased = 0
    for X, y in _grouped_problems(25, seed):
        fast = OneVsRestGLM(solver="grouped").fit(X, y)
        for got, ref in zip(fast.fits_, _one_at_a_time(X, y)):
            _agree_to_rounding(ref, got, rtol=1e-9)
            n_aliased += int(ref.aliased.sum())
        exact = OneVsRestGLM().fit(X, y)
        # the same predictions, except where two classes tie to rounding (a saturated
        # design fits equal shares: then rounding picks which tied class comes first)
        top2 = np.sort(exact.decision_function(X), axis=1)[:, -2:]
        clear = top2[:, 1] - top2[:, 0] > 1e-9
        np.testing.assert_array_equal(fast.predict(X)[clear], exact.predict(X)[clear])
    assert n_aliased > 0


def test_grouped_solver_on_the_demos_cloning_fits():
    """On separable cloning data the port sometimes keeps a column that is an exact
    combination of others; the grouped solver always keeps the design's rank. Where the
    port keeps the true rank too, both make the same decisions."""
    from companion.demos import collect_demonstrations
    from companion.features import row_col_onehot
    from companion.planning import value_iteration
    from companion.worlds import source_gridworld
    world = source_gridworld()
    expert = value_iteration(world, terminal_value="reward").policy
    phi = row_col_onehot(world)
    same = extra = same_pred = n_sets = 0
    for n_eps in (5, 40, 160):
        for seed in range(8):
            demos = collect_demonstrations(world, expert, n_eps,
                                           np.random.default_rng([seed, n_eps]),
                                           epsilon=0.15, max_steps=50)
            X = phi[demos.states]
            design = np.column_stack([np.ones(len(X)), X])
            true_rank = np.linalg.matrix_rank(design)
            fast = OneVsRestGLM(solver="grouped").fit(X, demos.actions)
            exact = OneVsRestGLM().fit(X, demos.actions)
            for got, ref in zip(fast.fits_, exact.fits_):
                assert got.rank == true_rank
                if ref.rank == true_rank:
                    assert got.pivot.tolist() == ref.pivot.tolist()
                    assert got.iterations == ref.iterations
                    same += 1
                else:                                   # the port's extra, aliased column
                    assert ref.rank == true_rank + 1
                    extra += 1
            same_pred += np.array_equal(fast.predict(phi), exact.predict(phi))
            n_sets += 1
    assert same > 3 * extra and extra > 0
    assert same_pred >= n_sets - 1


def test_grouped_solver_short_designs_use_the_port():
    X = np.array([[0.0], [1.0]])                           # n <= p with the intercept
    fast = OneVsRestGLM(solver="grouped").fit(X, [0, 1])
    exact = OneVsRestGLM().fit(X, [0, 1])
    assert all(_fits_equal(a, b) for a, b in zip(fast.fits_, exact.fits_))
    zero = OneVsRestGLM(fit_intercept=False, solver="grouped").fit(np.zeros((6, 2)),
                                                                   [0, 1, 0, 1, 1, 0])
    assert zero.rank_.tolist() == [0, 0]                   # every column aliased


def test_distinct_rows_survive_a_projection_collision(monkeypatch):
    import companion.rstats as rstats
    rng = np.random.default_rng(5)
    X = rng.integers(0, 3, size=(50, 4)).astype(float)
    rows, inverse, counts = rstats._distinct_rows(X)
    np.testing.assert_array_equal(rows[inverse], X)
    assert counts.sum() == 50 and len(rows) == len(np.unique(X, axis=0))
    monkeypatch.setattr(rstats, "_ROW_KEY", np.zeros(64))   # every row projects to 0
    rows, inverse, counts = rstats._distinct_rows(X)
    np.testing.assert_array_equal(rows[inverse], X)
    assert len(rows) == len(np.unique(X, axis=0))


def test_kept_columns_follow_dqrdc2s_rule():
    from companion.rstats import _kept_columns
    rng = np.random.default_rng(11)
    for _ in range(60):
        m, p = int(rng.integers(2, 12)), int(rng.integers(1, 14))
        X = rng.normal(size=(m, p))
        for j in range(p):
            if rng.random() < 0.3 and j >= 2:
                X[:, j] = X[:, 0] - 2.0 * X[:, 1]                   # aliased
            elif rng.random() < 0.1:
                X[:, j] = 0.0
        # the port's QR on the rows padded to p (dqrdc2 tests only min(n, p) columns)
        padded = np.vstack([X, np.zeros((max(p - m, 0), p))])
        _, k, _, pivot = _dqrdc2(padded, 1e-11)
        kept = _kept_columns(X, 1e-11)
        assert kept.sum() == k == np.linalg.matrix_rank(X)
        assert np.flatnonzero(kept).tolist() == sorted(pivot[:k].tolist())


def test_grouped_solver_bad_input():
    X, y = np.eye(3)[[0, 1, 2, 0, 1, 2]], [0, 1, 0, 1, 0, 1]
    for bad in ("lapack", None, 1):
        with pytest.raises(ValueError, match="solver"):
            OneVsRestGLM(solver=bad).fit(X, y)


def test_grouped_solver_hands_a_class_to_the_port_when_the_rank_rule_breaks(monkeypatch):
    import companion.rstats as rstats
    rng = np.random.default_rng(4)
    base = rng.normal(size=(12, 3))
    base[:, 2] = base[:, 0] + base[:, 1]                  # aliased: the rule must drop it
    X = base[rng.integers(0, 12, size=300)]
    y = rng.integers(0, 3, size=300)
    # a wrong first guess (keep every column) breaks the rule in the first iteration
    monkeypatch.setattr(rstats, "_kept_columns", lambda rows, tol: np.ones(rows.shape[1], bool))
    fast = OneVsRestGLM(solver="grouped").fit(X, y)
    for got, ref in zip(fast.fits_, _one_at_a_time(X, y)):
        assert _fits_equal(got, ref)                      # the port's own fit, bit for bit
    assert np.all(fast.rank_ == 3)                        # intercept + 2 of the 3 columns
