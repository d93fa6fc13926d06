"""The cases R's glm is run on for the golden file (``make r-golden``).

Writes a plain-text file that ``tools/glm_golden.R`` reads (R has no JSON reader in its base
packages). ``tests/data/glm_golden.json``, which R writes, holds these inputs back together
with R's results, so the test that reads it needs neither this script nor R.

    python tools/glm_cases.py CASES.txt

Kinds of case:

- ``demo``: the gridworld demo's cloning fits: one ``glm(y == a ~ ., binomial)`` per action on
  the intercept plus the one-hot row and column of every demonstrated state (11 columns, rank
  at most 9), for the source's data set (R's stream, ``set.seed(42)``, 40 episodes), the
  numpy-stream data set of the same page, and the page's sweep sizes 5 to 160 episodes on
  seeds 0 to 2, drawn as :func:`companion.studies.gridworld_demo.cloning_sweep` draws them;
- ``separable``: complete and quasi-complete separation, where the fit runs off;
- ``rank_deficient``: aliased, duplicated and zero columns, fewer rows than columns, columns
  nearly aliased on either side of dqrdc2's tolerance;
- ``random``: 200 random designs (sizes, scales, integer and binary columns, now and then an
  aliased or zero column);
- ``qr``: matrices for R's ``qr(X, tol = 1e-11)`` alone (dqrdc2 without the IRLS around it).

File format: ``design NAME N P`` or ``qr NAME N P`` followed by N lines of P numbers; ``case
NAME KIND DESIGN CLASS`` followed by one line of N responses. Numbers are exact: dyadic
values in decimal, the others as C99 hex floats, which R reads without rounding.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from companion.core.demos import collect_demonstrations  # noqa: E402
from companion.core.planning import value_iteration  # noqa: E402
from companion.core.rstats import RRandom  # noqa: E402
from companion.worlds.features import row_col_onehot  # noqa: E402
from companion.worlds.gridworld import source_gridworld  # noqa: E402

SEED = 20240619
SWEEP_BUDGETS = (5, 10, 20, 40, 80, 160)     # the demo page's sweep sizes
SWEEP_SEEDS = range(3)


def _num(v):
    v = float(v)
    if v == 0.0:
        return "0"
    if v == round(v * 2**20) / 2**20 and abs(v) < 2**30:
        return repr(v).removesuffix(".0")
    return v.hex()


class Cases:
    def __init__(self):
        self.lines = []
        self.names = {"design": set(), "qr": set(), "case": set()}

    def _name(self, tag, name):
        if name in self.names[tag] or " " in name:
            raise ValueError(f"bad or repeated name {name!r}")
        self.names[tag].add(name)
        return name

    def _matrix(self, tag, name, X):
        X = np.asarray(X, dtype=float)
        n, p = X.shape
        self.lines.append(f"{tag} {self._name(tag, name)} {n} {p}")
        self.lines.extend(" ".join(_num(v) for v in row) for row in X)

    def design(self, name, X):
        self._matrix("design", name, X)
        return name

    def qr(self, name, X):
        self._matrix("qr", name, X)

    def case(self, name, kind, design, y, label="NA"):
        y = np.asarray(y, dtype=float)
        assert np.all((y == 0) | (y == 1))
        self.lines.append(f"case {self._name('case', name)} {kind} {design} {label}")
        self.lines.append(" ".join(_num(v) for v in y))

    def fit(self, name, kind, X, y):
        """One design with one response."""
        self.case(name, kind, self.design(name, X), y)

    def one_vs_rest(self, name, kind, X, labels):
        """One design (intercept prepended) and one response per distinct label."""
        d = self.design(name, np.column_stack([np.ones(len(X)), X]))
        for a in np.unique(labels):
            self.case(f"{name}_a{int(a)}", kind, d, labels == a, label=str(int(a)))


def dyadic(a, bits=6):
    return np.round(np.asarray(a) * 2**bits) / 2**bits


def demo_cases(out):
    world = source_gridworld()
    expert = value_iteration(world, tol=1e-8, terminal_value="reward").policy
    phi = np.asarray(row_col_onehot(world))
    for name, rng in [("demo_source_r42", RRandom(42)), ("demo_numpy42", 42)]:
        d = collect_demonstrations(world, expert, 40, rng, epsilon=0.15, max_steps=50)
        out.one_vs_rest(name, "demo", phi[d.states], d.actions)
    for n_eps in SWEEP_BUDGETS:
        for seed in SWEEP_SEEDS:
            d = collect_demonstrations(world, expert, n_eps, np.random.default_rng([seed, n_eps]),
                                       epsilon=0.15, max_steps=50)
            out.one_vs_rest(f"demo_sweep_e{n_eps}_s{seed}", "demo", phi[d.states], d.actions)


def separable_cases(out, rng):
    x = np.arange(-20, 21) / 8
    one = np.ones_like(x)
    out.fit("sep_threshold", "separable", np.column_stack([one, x]), x > 0.05)
    # quasi-complete: both labels at x = 0, separated elsewhere
    xq = np.concatenate([x, [0.0, 0.0]])
    yq = np.concatenate([x > 0, [True, False]])
    out.fit("sep_quasi", "separable", np.column_stack([np.ones_like(xq), xq]), yq)
    out.fit("sep_no_intercept", "separable", x[:, None], x > 0)
    out.fit("sep_all_ones", "separable", np.column_stack([one, x]), np.ones_like(x))
    out.fit("sep_all_zeros", "separable", np.column_stack([one, x]), np.zeros_like(x))
    single = np.zeros_like(x)
    single[-1] = 1
    out.fit("sep_single_one", "separable", np.column_stack([one, x]), single)
    # the 5 x 5 one-hot expert: right except in the last column, down there, up at the corner
    rows, cols = np.divmod(np.arange(25), 5)
    phi = np.hstack([np.eye(5)[rows], np.eye(5)[cols]])
    expert = np.where(cols < 4, 3, 1)
    expert[cols == 4] = np.where(rows[cols == 4] < 4, 1, 0)
    states = np.tile(np.arange(25), 2)
    out.one_vs_rest("sep_onehot_expert", "separable", phi[states], expert[states])
    # separated by a random hyperplane through dyadic data, p = 2..6, n = 20..200
    for i in range(24):
        n, p = int(rng.integers(20, 201)), int(rng.integers(1, 6))
        X = np.column_stack([np.ones(n), dyadic(rng.normal(size=(n, p)))])
        beta = rng.normal(size=p + 1)
        eta = X @ beta
        keep = np.abs(eta) > 0.05                       # a gap, so the separation is strict
        X, eta = X[keep], eta[keep]
        if i % 6 == 5 and p >= 2:
            X = np.column_stack([X, X[:, 1] - 2 * X[:, 2]])     # and an aliased column
        out.fit(f"sep_random{i:02d}", "separable", X, eta > 0)


def rank_deficient_cases(out, rng):
    n = 120
    x = dyadic(rng.normal(size=(n, 3)))
    one = np.ones(n)
    y = rng.random(n) < 1 / (1 + np.exp(-(0.3 + x[:, 0] - 0.5 * x[:, 1])))
    base = np.column_stack([one, x])
    out.fit("rd_full_rank", "rank_deficient", base, y)
    for j in range(4):
        out.fit(f"rd_zero_col{j}", "rank_deficient", np.insert(base, j, 0.0, axis=1), y)
    out.fit("rd_duplicate", "rank_deficient", np.column_stack([base, x[:, 1]]), y)
    out.fit("rd_duplicate_first", "rank_deficient", np.column_stack([x[:, 0], base]), y)
    out.fit("rd_combination", "rank_deficient",
            np.column_stack([base[:, :2], 2 * x[:, 0] - 1, x[:, 1:]]), y)
    out.fit("rd_two_combinations", "rank_deficient",
            np.column_stack([base, x[:, 0] + x[:, 1], 3 * x[:, 2] - 2, x[:, 0] - x[:, 2]]), y)
    # nearly aliased: a combination plus 2^-k times another column; dqrdc2 keeps the column
    # when its residual is above 1e-11 times its norm (k = 20, 30), drops it below (k = 43, 50)
    z = dyadic(rng.normal(size=n), 3)
    for k in (20, 30, 43, 50):
        out.fit(f"rd_near_alias_2m{k}", "rank_deficient",
                np.column_stack([base, x[:, 0] + x[:, 1] + 2.0**-k * z]), y)
    # one-hot factors with an intercept: every factor's last level is aliased
    level = np.concatenate([np.arange(5), rng.integers(0, 5, size=195)])
    yl = rng.random(200) < np.array([0.2, 0.4, 0.5, 0.6, 0.8])[level]
    out.fit("rd_onehot_one_factor", "rank_deficient",
            np.column_stack([np.ones(200), np.eye(5)[level]]), yl)
    rows, cols = rng.integers(0, 5, size=300), rng.integers(0, 5, size=300)
    y2 = rng.random(300) < 1 / (1 + np.exp(-(0.4 * rows - 0.3 * cols)))
    out.fit("rd_onehot_two_factors", "rank_deficient",
            np.column_stack([np.ones(300), np.eye(5)[rows], np.eye(5)[cols]]), y2)
    cells = rng.choice(25, size=9, replace=False)       # unvisited rows and columns: zeros
    s = rng.choice(cells, size=150)
    y3 = rng.random(150) < 0.4
    out.fit("rd_onehot_unvisited", "rank_deficient",
            np.column_stack([np.ones(150), np.eye(5)[s // 5], np.eye(5)[s % 5]]), y3)
    # fewer rows than columns: dqrdc2 tests only the first n columns
    for i, (m, p) in enumerate([(3, 5), (4, 6), (5, 5), (6, 8)]):
        X = np.column_stack([np.ones(m), dyadic(rng.normal(size=(m, p - 1)))])
        out.fit(f"rd_short{i}", "rank_deficient", X, np.arange(m) % 2)
    X = np.column_stack([np.zeros(4), np.ones(4), [0, 1, 2, 3], [1, 0, 2, 5], [2, 2, 0, 1]])
    out.fit("rd_short_zero_first", "rank_deficient", X, [0, 1, 1, 0])


def random_cases(out, rng, count=200):
    for i in range(count):
        n, p = int(rng.integers(6, 81)), int(rng.integers(1, 8))
        style = rng.choice(["normal", "normal", "normal", "integer", "binary", "scaled"])
        if style == "normal":
            F = dyadic(rng.normal(size=(n, p)), 4)
        elif style == "integer":
            F = rng.integers(-3, 4, size=(n, p)).astype(float)
        elif style == "binary":
            F = (rng.random((n, p)) < rng.uniform(0.1, 0.9)).astype(float)
        else:                                           # columns on very different scales
            F = dyadic(rng.normal(size=(n, p)), 4) * 2.0 ** rng.integers(-8, 9, size=p)
        X = np.column_stack([np.ones(n), F]) if rng.random() < 0.85 else F
        if X.shape[1] >= 3 and rng.random() < 0.2:
            a, b = rng.choice(X.shape[1], size=2, replace=False)
            X = np.column_stack([X, X[:, a] - 2 * X[:, b]])          # aliased
        if rng.random() < 0.08:
            X[:, int(rng.integers(X.shape[1]))] = 0.0                # a zero column
        scale = rng.choice([0.0, 0.5, 1.0, 2.0, 6.0])
        beta = rng.normal(size=X.shape[1]) * scale / np.sqrt(X.shape[1])
        eta = X @ beta
        y = rng.random(n) < 1 / (1 + np.exp(-np.clip(eta, -30, 30)))
        out.fit(f"random{i:03d}", "random", X, y)


def qr_cases(out, rng):
    for i in range(40):
        n, p = int(rng.integers(1, 13)), int(rng.integers(1, 9))
        X = dyadic(rng.normal(size=(n, p)), 8) * 2.0 ** rng.integers(-10, 11, size=(n, 1))
        kind = i % 5
        if kind == 1 and p > 2:
            X[:, -1] = 3 * X[:, 0] - X[:, 1]                          # aliased
        elif kind == 2:
            X[:, int(rng.integers(p))] = 0.0
        elif kind == 3 and p > 1 and n > 1:
            X[1:, 1] = 0.0                                           # zero below the diagonal
        elif kind == 4 and p > 1:
            X[:, 1] = X[:, 0] * (1 + 2.0**-25)                        # recomputed norm branch
        out.qr(f"qr{i:02d}", X)


def main(argv):
    if len(argv) != 2:
        raise SystemExit("usage: python tools/glm_cases.py CASES.txt")
    out = Cases()
    rng = np.random.default_rng(SEED)
    demo_cases(out)
    separable_cases(out, rng)
    rank_deficient_cases(out, rng)
    random_cases(out, rng)
    qr_cases(out, rng)
    Path(argv[1]).write_text("# written by tools/glm_cases.py\n" + "\n".join(out.lines) + "\n")


if __name__ == "__main__":
    main(sys.argv)
