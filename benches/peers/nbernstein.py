"""N-Bernstein encoding with automatic δ, written from docs/method.md §2–3 with numpy/scipy.

What a researcher would write: the basis in log space (ln C(n,i) from gammaln, log-sum-exp),
the pinned least squares of docs/method.md §3 by numpy.linalg.lstsq (LAPACK, SVD-based), and the δ search
of docs/method.md §3: a 22-point log-grid over [1e-2, 1e5], then scipy's bounded Brent
(minimize_scalar) on log10 δ in the cells around the best grid point.

    python nbernstein.py [--order N] [--jobs J]     → one JSON line of timings
"""

import argparse
import os
import sys

import numpy as np
from scipy.optimize import minimize_scalar
from scipy.special import gammaln

sys.path.insert(0, os.path.dirname(__file__))
import common  # noqa: E402


def basis(n, delta, t):
    """m × (n+1): z_i(t_j) = softmax_i(ln C(n,i) + i(ln t − ln(1−t)) − δ(i/n − t)²/2)."""
    i = np.arange(n + 1)
    log_binom = gammaln(n + 1) - gammaln(i + 1) - gammaln(n - i + 1)
    inner = (t > 0) & (t < 1)
    ti = t[inner][:, None]
    s = log_binom + i * (np.log(ti) - np.log1p(-ti)) - 0.5 * delta * (i / n - ti) ** 2
    s -= s.max(axis=1, keepdims=True)
    z = np.exp(s)
    z /= z.sum(axis=1, keepdims=True)
    out = np.zeros((t.size, n + 1))
    out[inner] = z
    out[t <= 0, 0] = 1.0
    out[t >= 1, n] = 1.0
    return out


def fit(n, delta, t, pos):
    """Pinned encoding (docs/method.md §3): σ, ζ the end samples, inner points by least squares."""
    a = basis(n, delta, t)
    sigma, zeta = pos[:, 0], pos[:, -1]
    rhs = pos.T - sigma - np.outer(a[:, n], zeta - sigma)
    inner, _, _, _ = np.linalg.lstsq(a[:, 1:n], rhs, rcond=None)
    resid = rhs - a[:, 1:n] @ inner
    return np.sqrt(np.sum(resid * resid)), inner


def auto_delta(n, t, pos, grid=22):
    xs = np.linspace(-2.0, 5.0, grid)
    ys = np.array([fit(n, 10.0**x, t, pos)[0] for x in xs])
    b = int(np.argmin(ys))
    lo, hi = xs[max(b - 1, 0)], xs[min(b + 1, grid - 1)]
    res = minimize_scalar(
        lambda x: fit(n, 10.0**x, t, pos)[0],
        bounds=(lo, hi),
        method="bounded",
        options={"xatol": 2e-4},
    )
    x, y = (res.x, res.fun) if res.fun < ys[b] else (xs[b], ys[b])
    return 10.0**x, y, grid + res.nfev


ORDER = 20


def work(demo):
    _, t, pos = demo
    tn = (t - t[0]) / (t[-1] - t[0])
    delta, l2, evals = auto_delta(ORDER, tn, pos)
    return {"l2": l2, "evals": evals, "log10_delta": np.log10(delta)}


def main():
    global ORDER
    p = argparse.ArgumentParser()
    p.add_argument("--order", type=int, default=20)
    p.add_argument("--jobs", type=int, default=1)
    args = p.parse_args()
    ORDER = args.order
    demos = common.load_demos()
    common.run(f"nbernstein-auto n={ORDER}", work, demos, args.jobs)


if __name__ == "__main__":
    main()
