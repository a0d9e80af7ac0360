"""Encoding the 210 LASA demonstrations from Python: `vap` against numpy/scipy.

The reference is what a researcher would write from docs/method.md with numpy and scipy: the
N-Bernstein basis in log space (ln C(n,i) from gammaln, log-sum-exp), the pinned least squares
(source and sink the end samples, the inner points by numpy.linalg.lstsq), and δ searched as
the core's search starts: a log-grid over [1e-2, 1e5] (22 points), then scipy's bounded Brent
(minimize_scalar, xatol 2e-4 in log₁₀ δ) in the cells around the best grid point. The core
refines further (two basins, a subsample grid, slopes; crates/vap-core/src/delta.rs) and finds
the same or lower errors; both sums of l2 are printed.

Both sides run on one thread (OMP/OpenBLAS/MKL threads set to 1 before numpy loads; `vap`
encodes on the calling thread). Times are compute only (the .mat files are read once, by
vap.load, before timing), best of --rounds, the three run in turn in each round.

    python crates/vap-py/bench/bench_lasa.py [--order 20] [--rounds 3] [--data DIR]
"""

import os

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[var] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from scipy.optimize import minimize_scalar  # noqa: E402
from scipy.special import gammaln  # noqa: E402

import vap  # noqa: E402

# The reference's basis is the numpy/scipy peer's (benches/peers/nbernstein.py), the same code
# `scripts/bench.sh` times against the core.
sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "benches" / "peers"))
from nbernstein import basis  # noqa: E402


def fit(n, delta, t, x):
    """Pinned fit of x (m, d): ‖F − P·A‖_F and the points (n+1, d)."""
    a = basis(n, delta, t)
    sigma, zeta = x[0], x[-1]
    rhs = x - sigma - np.outer(a[:, n], zeta - sigma)
    inner, _, _, _ = np.linalg.lstsq(a[:, 1:n], rhs, rcond=None)
    resid = rhs - a[:, 1:n] @ inner
    return float(np.sqrt(np.sum(resid * resid))), np.vstack([sigma, inner, zeta])


def encode_reference(n, t, x, grid=22):
    """δ* by a log-grid and bounded Brent on log₁₀ δ; returns (δ, l2, points)."""
    xs = np.linspace(-2.0, 5.0, grid)
    ys = np.array([fit(n, 10.0**v, t, x)[0] for v in xs])
    b = int(np.argmin(ys))
    lo, hi = xs[max(b - 1, 0)], xs[min(b + 1, grid - 1)]
    res = minimize_scalar(lambda v: fit(n, 10.0**v, t, x)[0], bounds=(lo, hi),
                          method="bounded", options={"xatol": 2e-4})
    best = res.x if res.fun < ys[b] else xs[b]
    l2, points = fit(n, 10.0**best, t, x)
    return 10.0**best, l2, points


def alternating(rounds, works):
    """Best time and last result of each work, the works run in turn in every round so that
    a busy machine slows all of them alike."""
    best = [float("inf")] * len(works)
    outs = [None] * len(works)
    for _ in range(rounds):
        for k, work in enumerate(works):
            start = time.perf_counter()
            outs[k] = work()
            best[k] = min(best[k], time.perf_counter() - start)
    return best, outs


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--order", type=int, default=20)
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--data", type=Path,
                   default=Path.home() / ".cache" / "vap-studio" / "lasa" / "DataSet")
    args = p.parse_args()
    files = sorted(args.data.glob("*.mat"))
    if not files:
        raise SystemExit(f"no .mat files in {args.data}: run the LASA tests once to fetch them")
    demos = [d for f in files for d in vap.load(f)]
    n = args.order
    prepared = [((d.t - d.t[0]) / (d.t[-1] - d.t[0]), d.X) for d in demos]

    (t_ref, t_one, t_all), (ref, one, batch) = alternating(args.rounds, [
        lambda: [encode_reference(n, t, x) for t, x in prepared],
        lambda: [vap.encode(d, order=n) for d in demos],
        lambda: vap.encode_all(demos, order=n),
    ])

    sum_ref = sum(r[1] for r in ref)
    sum_one = sum(e.error["l2"] for e in one)
    sum_all = sum(e.error["l2"] for e in batch)
    result = {
        "demos": len(demos), "order": n, "rounds": args.rounds,
        "numpy_scipy_s": t_ref, "vap_encode_s": t_one, "vap_encode_all_s": t_all,
        "ratio_encode": t_ref / t_one, "ratio_encode_all": t_ref / t_all,
        "sum_l2_numpy_scipy": sum_ref, "sum_l2_vap": sum_one, "sum_l2_vap_all": sum_all,
        "numpy": np.__version__, "vap": vap.__version__,
    }
    print(f"{len(demos)} LASA demos, order {n}, one thread, best of {args.rounds}:")
    print(f"  numpy/scipy reference      {t_ref:8.3f} s   Σ l2 = {sum_ref:.4f}")
    print(f"  vap.encode, one by one     {t_one:8.3f} s   Σ l2 = {sum_one:.4f}"
          f"   {t_ref / t_one:5.1f}× faster")
    print(f"  vap.encode_all (a batch)   {t_all:8.3f} s   Σ l2 = {sum_all:.4f}"
          f"   {t_ref / t_all:5.1f}× faster")
    print(json.dumps(result))


if __name__ == "__main__":
    main()
