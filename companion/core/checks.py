"""Argument checks shared by the public functions.

Every public function validates at the door and raises ``ValueError`` or ``TypeError``
naming the argument and what was expected, so that a reader who scales an example up and
passes something odd gets a sentence instead of a broadcasting error three calls deeper.
"""

from __future__ import annotations

import numbers
import os
import warnings
from collections.abc import Sequence
from typing import Any, Protocol, TypeAlias, TypeVar, cast, overload

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray
from sklearn.exceptions import ConvergenceWarning, NotFittedError

#: The environment variable of the robustness check (``make robustness``). When it holds a
#: number ``eps`` (the check uses ``1e-12``), every float array that enters a public function
#: through :func:`as_float_array` is multiplied entry by entry by ``1 + eps * u``, ``u``
#: uniform on [-1, 1] from a generator seeded once per process. A printed result that such a
#: last-bits change can move is decided by rounding, not by the method and the data, and is
#: what another CPU's BLAS kernels would move too.
PERTURB_ENV = "COMPANION_PERTURB"
_PERTURB_SEED = 20261223
_perturb_rng: np.random.Generator | None = None


class RandomStream(Protocol):
    """What the package draws from: numpy's ``Generator``, :class:`companion.core.rstats.RRandom`
    (R's stream), or any object with these two methods (see :func:`check_rng`)."""

    @overload
    def random(self) -> float: ...
    @overload
    def random(self, size: int) -> NDArray[np.float64]: ...
    def integers(self, high: int, /) -> int | np.integer[Any]:
        """A uniform integer in ``[0, high)``."""
        ...


#: What an ``rng`` argument may be: None or an int seed (numpy's Generator), or a stream.
RandomLike: TypeAlias = "RandomStream | int | np.integer[Any] | None"

_T = TypeVar("_T")


def perturbation_scale() -> float:
    """The relative size of the robustness check's perturbation: 0.0 when it is off."""
    value = os.environ.get(PERTURB_ENV, "")
    if not value:
        return 0.0
    try:
        eps = float(value)
    except ValueError:
        raise ValueError(f"{PERTURB_ENV} must be a number such as 1e-12, got {value!r}") from None
    if not 0.0 <= eps < 1e-3:
        raise ValueError(f"{PERTURB_ENV} must be in [0, 1e-3), got {value!r}")
    return eps


def perturb(arr: NDArray[np.float64]) -> NDArray[np.float64]:
    """``arr`` itself, or, under the robustness check, a copy moved in its last bits.

    Multiplicative, so zeros, signs and exact one-hot patterns' supports are kept; only the
    values move, by at most ``eps`` relative (see :data:`PERTURB_ENV`).
    """
    global _perturb_rng
    eps = perturbation_scale()
    if eps == 0.0 or arr.size == 0:
        return arr
    if _perturb_rng is None:
        _perturb_rng = np.random.default_rng(_PERTURB_SEED)
    u = _perturb_rng.uniform(-1.0, 1.0, size=arr.shape)
    return arr * (1.0 + eps * u)


def check_int(value: object, name: str, *, low: int | None = None, high: int | None = None) -> int:
    """Return ``value`` as a Python int, checking ``low <= value <= high``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be an integer, got {type(value).__name__}")
    value = int(value)
    if low is not None and value < low:
        raise ValueError(f"{name} must be >= {low}, got {value}")
    if high is not None and value > high:
        raise ValueError(f"{name} must be <= {high}, got {value}")
    return value


def check_real(value: object, name: str, *, low: float | None = None, high: float | None = None,
               low_open: bool = False, high_open: bool = False) -> float:
    """Return ``value`` as a float in the given (closed or open) interval."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {type(value).__name__}")
    value = float(value)
    if not np.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value}")
    if low is not None and (value < low or (low_open and value == low)):
        raise ValueError(f"{name} must be {'>' if low_open else '>='} {low}, got {value}")
    if high is not None and (value > high or (high_open and value == high)):
        raise ValueError(f"{name} must be {'<' if high_open else '<='} {high}, got {value}")
    return value


def check_gamma(gamma: object, name: str = "gamma", *, finite_horizon: bool = False) -> float:
    """The package's one rule for a discount factor: a real number in [0, 1).

    ``gamma = 1`` is accepted only with ``finite_horizon=True``, where the discounted sums
    have finitely many terms and so stay finite; an infinite-horizon fixed point needs
    ``gamma < 1`` to exist (and to be reached by a contraction).
    """
    return check_real(gamma, name, low=0.0, high=1.0, high_open=not finite_horizon)


def check_seed(seed: object, name: str = "seed") -> int | None:
    """A seed for numpy's Generator: ``None`` or a non-negative integer; returned as such."""
    if seed is None:
        return None
    return check_int(seed, name, low=0)


def check_features(features: npt.ArrayLike, n_states: int, name: str = "features") -> NDArray[np.float64]:
    """A finite feature matrix with one row per state, returned as a float array (S, k).

    A 1-D array of length S is read as one feature per state (k = 1).
    """
    phi = as_float_array(features, name)
    if phi.ndim == 1:
        phi = phi[:, None]
    if phi.ndim != 2:
        raise ValueError(f"{name} must be a 2-D array (states x features), got shape {phi.shape}")
    if phi.shape[0] != n_states:
        raise ValueError(f"{name} must have one row per state ({n_states}), got {phi.shape[0]} rows")
    if phi.shape[1] < 1:
        raise ValueError(f"{name} must have at least one column")
    return phi


def check_reward(reward: npt.ArrayLike, n_states: int, n_actions: int,
                 name: str = "reward") -> NDArray[np.float64]:
    """A finite reward of shape (S,) or (S, A), returned as a float array of that shape.

    The one shape parser for rewards. The shape is kept because its meaning depends on the
    caller: for an MDP an (S,) reward is received on *entering* a state, for the occupancy
    methods (soft value iteration, MaxEnt) on *occupying* it, and only the caller can turn it
    into an (S, A) table (``TabularMDP.expect`` for the first, a broadcast for the second).
    """
    r = as_float_array(reward, name)
    if r.shape not in ((n_states,), (n_states, n_actions)):
        raise ValueError(f"{name} must have shape (S,) = ({n_states},) or (S, A) = "
                         f"({n_states}, {n_actions}), got {r.shape}")
    return r


def check_classifier(classifier: _T, name: str = "classifier", *, proba: bool = False) -> _T:
    """A scikit-learn-style classifier *instance* with ``fit`` and ``predict``.

    With ``proba=True`` it must also have ``predict_proba`` (scikit-learn hides that method
    when it is unavailable, e.g. ``SVC(probability=False)``). A class passed instead of an
    instance gets a TypeError saying so, rather than a failure inside ``fit``.
    """
    if isinstance(classifier, type):
        raise TypeError(f"{name} must be a classifier instance, got the class "
                        f"{classifier.__name__}; pass {classifier.__name__}() instead")
    needed = ("fit", "predict", "predict_proba") if proba else ("fit", "predict")
    missing = [m for m in needed if not callable(getattr(classifier, m, None))]
    if missing:
        raise TypeError(f"{name} must be a classifier with {', '.join(needed)}; "
                        f"{type(classifier).__name__} lacks {', '.join(missing)}")
    return classifier


def check_fitted(estimator: object, attribute: str) -> None:
    """Raise scikit-learn's ``NotFittedError`` unless ``estimator`` has ``attribute``.

    The package's one not-fitted check, for every learner and classifier (scikit-learn's own
    ``check_is_fitted`` needs its estimator tags, which a plain class lacks).

    >>> class Model:
    ...     pass
    >>> check_fitted(Model(), "weights_")
    Traceback (most recent call last):
    ...
    sklearn.exceptions.NotFittedError: this Model is not fitted yet; call fit() first
    """
    if not hasattr(estimator, attribute):
        raise NotFittedError(f"this {type(estimator).__name__} is not fitted yet; call fit() first")


def check_n_features(estimator: Any, X: NDArray[np.float64]) -> NDArray[np.float64]:
    """Refuse an ``X`` whose column count differs from the one ``estimator`` was fitted on."""
    if X.shape[1] != estimator.n_features_in_:
        raise ValueError(f"X has {X.shape[1]} features, but the model was fitted with "
                         f"{estimator.n_features_in_}")
    return X


def warn_not_converged(what: str, max_iter: int, detail: str = "", *, stacklevel: int = 3) -> None:
    """Warn with scikit-learn's ``ConvergenceWarning`` that an iteration cap was hit.

    ``what`` names the algorithm, ``detail`` says what did not fall below its tolerance and
    what to try. ``stacklevel=3`` points at the caller of the function that calls this one.
    """
    msg = f"{what} stopped at max_iter={max_iter} without converging"
    warnings.warn(f"{msg}: {detail}" if detail else msg, ConvergenceWarning, stacklevel=stacklevel)


def check_probability(p: object, name: str) -> float:
    """A probability in [0, 1]."""
    return check_real(p, name, low=0.0, high=1.0)


def as_float_array(x: npt.ArrayLike, name: str, *, ndim: int | None = None,
                   shape: Sequence[int] | None = None, finite: bool = True,
                   exact: bool = False) -> NDArray[np.float64]:
    """Convert to a float array, checking dimension, shape and finiteness.

    Under the robustness check (:data:`PERTURB_ENV`) the array returned is moved in its last
    bits (:func:`perturb`); otherwise it is ``np.asarray(x, dtype=float)``. ``exact=True``
    exempts a problem's own definition that no computation produced and every machine holds
    bit for bit (an MDP's transition probabilities and start distribution, whose zeros and
    ones are structure: support, determinism).
    """
    try:
        arr = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be numeric array-like: {exc}") from None
    if ndim is not None and arr.ndim != ndim:
        raise ValueError(f"{name} must be {ndim}-dimensional, got shape {arr.shape}")
    if shape is not None and arr.shape != tuple(shape):
        raise ValueError(f"{name} must have shape {tuple(shape)}, got {arr.shape}")
    if finite and not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must contain only finite values")
    return arr if exact else perturb(arr)


def as_index_array(x: npt.ArrayLike, name: str, *, n: int | None = None, ndim: int | None = None,
                   allow_empty: bool = True) -> NDArray[np.int64]:
    """Convert to an int64 array of indices in ``[0, n)``."""
    arr = np.asarray(x)
    if arr.dtype == bool or not (np.issubdtype(arr.dtype, np.integer) or arr.size == 0):
        if (np.issubdtype(arr.dtype, np.floating) and np.all(np.isfinite(arr))
                and np.all(arr == np.round(arr))):
            arr = arr.astype(np.int64)
        else:
            raise TypeError(f"{name} must hold integer indices, got dtype {arr.dtype}")
    arr = arr.astype(np.int64, copy=False)
    if ndim is not None and arr.ndim != ndim:
        raise ValueError(f"{name} must be {ndim}-dimensional, got shape {arr.shape}")
    if not allow_empty and arr.size == 0:
        raise ValueError(f"{name} must not be empty")
    if n is not None and arr.size and (arr.min() < 0 or arr.max() >= n):
        raise ValueError(f"{name} must hold indices in [0, {n}), got values in [{arr.min()}, {arr.max()}]")
    return arr


def check_distribution(p: npt.ArrayLike, name: str, *, axis: int = -1,
                       atol: float = 1e-8) -> NDArray[np.float64]:
    """Check non-negative entries that sum to one along ``axis``."""
    arr = as_float_array(p, name, exact=True)   # a check: the caller converts
    if np.any(arr < 0):
        raise ValueError(f"{name} must be non-negative")
    sums = arr.sum(axis=axis)
    if not np.allclose(sums, 1.0, atol=atol, rtol=0):
        worst = float(np.max(np.abs(sums - 1.0)))
        raise ValueError(f"{name} must sum to one along axis {axis} (largest deviation {worst:.3g})")
    return arr


def check_rng(rng: RandomLike, name: str = "rng") -> RandomStream:
    """Accept anything with ``random()`` and ``integers(n)``; ints seed numpy's Generator."""
    if rng is None or isinstance(rng, numbers.Integral) and not isinstance(rng, bool):
        # (mypy does not see int and numpy's integers registered as numbers.Integral)
        return np.random.default_rng(rng)  # type: ignore[arg-type]
    if callable(getattr(rng, "random", None)) and callable(getattr(rng, "integers", None)):
        return cast(RandomStream, rng)
    raise TypeError(
        f"{name} must be None, an int seed, a numpy Generator or an object with "
        f"random() and integers(n) (such as companion.core.rstats.RRandom), got {type(rng).__name__}"
    )
