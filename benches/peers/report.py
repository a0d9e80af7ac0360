"""Summarises scripts/bench.sh's raw timings: medians, ratios (peer / ours), throughput against
the scalar multiply-add rate; writes results.json and sweep.svg into the output folder."""

import json
import os
import platform
import statistics
import sys


def cpu_model():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def load_lines(path):
    with open(path) as f:
        return [json.loads(l) for l in f if l.strip()]


def svg_sweep(rows, path):
    """Two log-log panels: time over m (n = 30) and over n (m = 1000)."""
    import math

    w, h, pad = 360, 260, 48
    panels = [
        ("m (n = 30, d = 2, fixed δ)", [(r["m"], r["s"]) for r in rows if r["n"] == 30], "m"),
        ("n (m = 1000, d = 2, fixed δ)", [(r["n"], r["s"]) for r in rows if r["m"] == 1000], "n"),
    ]
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{2 * w}" height="{h}" font-family="sans-serif" font-size="11">']
    for k, (title, pts, _) in enumerate(panels):
        pts = sorted(dict(pts).items())  # one point per x (m = 1000, n = 30 is in both sweeps)
        xs = [math.log10(p[0]) for p in pts]
        ys = [math.log10(p[1]) for p in pts]
        x0, x1 = min(xs), max(xs)
        y0, y1 = math.floor(min(ys)), math.ceil(max(ys))
        ox = k * w

        def px(x):
            return ox + pad + (x - x0) / (x1 - x0 or 1) * (w - 1.5 * pad)

        def py(y):
            return h - pad + -(y - y0) / (y1 - y0 or 1) * (h - 1.7 * pad)

        out.append(f'<text x="{ox + w / 2}" y="14" text-anchor="middle">time per encoding vs {title}</text>')
        out.append(f'<rect x="{ox + pad}" y="{py(y1)}" width="{w - 1.5 * pad}" height="{py(y0) - py(y1)}" fill="none" stroke="#888"/>')
        for e in range(y0, y1 + 1):
            label = {-6: "1 µs", -5: "10 µs", -4: "100 µs", -3: "1 ms", -2: "10 ms", -1: "100 ms", 0: "1 s", 1: "10 s"}.get(e, f"1e{e} s")
            out.append(f'<line x1="{ox + pad}" x2="{ox + w - pad / 2}" y1="{py(e)}" y2="{py(e)}" stroke="#ddd"/>')
            out.append(f'<text x="{ox + pad - 4}" y="{py(e) + 4}" text-anchor="end">{label}</text>')
        for (xv, _), x in zip(pts, xs):
            out.append(f'<text x="{px(x)}" y="{h - pad + 14}" text-anchor="middle">{xv:g}</text>')
        path_d = " ".join(f"{'M' if i == 0 else 'L'}{px(x):.1f},{py(y):.1f}" for i, (x, y) in enumerate(zip(xs, ys)))
        out.append(f'<path d="{path_d}" fill="none" stroke="#0072b2" stroke-width="2"/>')
        for x, y in zip(xs, ys):
            out.append(f'<circle cx="{px(x):.1f}" cy="{py(y):.1f}" r="3" fill="#0072b2"/>')
        # Linear-in-m (or quadratic-in-n) reference through the first point.
        slope = 1.0 if k == 0 else 2.0
        ref = f"M{px(xs[0]):.1f},{py(ys[0]):.1f} L{px(xs[-1]):.1f},{py(ys[0] + slope * (xs[-1] - xs[0])):.1f}"
        out.append(f'<path d="{ref}" fill="none" stroke="#d55e00" stroke-dasharray="4 3"/>')
        out.append(f'<text x="{ox + pad + 6}" y="{py(y1) + 14}" fill="#d55e00">dashed: ∝ {"m" if k == 0 else "n²"}</text>')
    out.append("</svg>")
    with open(path, "w") as f:
        f.write("\n".join(out) + "\n")


def main():
    out_dir = sys.argv[1]
    raw = load_lines(os.path.join(out_dir, "raw.jsonl"))
    kernel = load_lines(os.path.join(out_dir, "kernel.jsonl"))
    with open(os.path.join(out_dir, "fma.json")) as f:
        fma = json.load(f)["scalar_madd_per_s"]
    with open(os.path.join(out_dir, "sweep.json")) as f:
        sweep = json.load(f)
    med = statistics.median
    table = []
    for bench in ("encode", "dmp"):
        for threads in sorted({r["threads"] for r in raw}):
            rows = [r for r in raw if r["bench"] == bench and r["threads"] == threads]
            ours = [r for r in rows if r["side"] == "ours"]
            peer = [r for r in rows if r["side"] == "peer"]
            if not ours or not peer:
                continue
            entry = {
                "bench": bench,
                "task": ours[0]["out"]["task"],
                "peer_task": peer[0]["out"]["task"],
                "threads": threads,
                "repeats": len(ours),
                "ours_process_s": med(r["process_s"] for r in ours),
                "peer_process_s": med(r["process_s"] for r in peer),
                "ours_compute_s": med(r["out"]["compute_s"] for r in ours),
                "peer_compute_s": med(r["out"]["compute_s"] for r in peer),
                "ours_sum_l2": ours[0]["out"]["sum_l2"],
                "peer_sum_l2": peer[0]["out"]["sum_l2"],
            }
            entry["ratio_process"] = entry["peer_process_s"] / entry["ours_process_s"]
            entry["ratio_compute"] = entry["peer_compute_s"] / entry["ours_compute_s"]
            table.append(entry)
    k = {key: med(r[key] for r in kernel) for key in ("fixed_s", "auto_s", "basis_s")}
    k["auto_evals"] = kernel[0]["auto_evals"]
    m, n = 1000, 30
    # Samples × basis functions per second at fixed δ, and what it costs in multiply-adds: a
    # Householder QR of the m × (n − 1 + d) system is ≈ 2m(n − 1)(n − 1 + d) − … multiply-adds.
    sb = m * (n + 1)
    k["fixed_samples_x_basis_per_s"] = sb / k["fixed_s"]
    k["basis_samples_x_basis_per_s"] = sb / k["basis_s"]
    qr_madds = sum(2 * (m - c) * (n - 1 + 2 - c) for c in range(n - 1))
    k["fixed_qr_madds"] = qr_madds
    k["fixed_madd_per_s"] = qr_madds / k["fixed_s"]
    # The fit itself runs the Krylov path (vap_core::linalg::krylov_least_squares): per sample
    # and Lanczos step ≈ 6 multiply-adds plus 2 per dim (projection and its update), and the
    # residual check d per column: ≈ m(n − 1)(6 + 3d) in all.
    krylov_madds = m * (n - 1) * (6 + 3 * 2)
    k["fixed_krylov_madds"] = krylov_madds
    k["fixed_krylov_madd_per_s"] = krylov_madds / k["fixed_s"]
    result = {
        "machine": {"nproc": os.cpu_count(), "cpu": cpu_model(), "load_avg": os.getloadavg()},
        "scalar_madd_per_s": fma,
        "kernel_m1000_n30_d2": k,
        "peers": table,
        "sweep": sweep,
    }
    with open(os.path.join(out_dir, "results.json"), "w") as f:
        json.dump(result, f, indent=1)
    svg_sweep(sweep, os.path.join(out_dir, "sweep.svg"))
    print(f"machine: {result['machine']['cpu']}, {result['machine']['nproc']} cores, load {result['machine']['load_avg'][0]:.2f}")
    print(f"{'task':34} {'threads':>7} {'ours proc s':>11} {'peer proc s':>11} {'ratio':>7} {'ours comp s':>11} {'peer comp s':>11} {'ratio':>7}")
    for e in table:
        print(
            f"{e['task'] + ' vs ' + e['bench']:34} {e['threads']:7} {e['ours_process_s']:11.3f} {e['peer_process_s']:11.3f} "
            f"{e['ratio_process']:7.1f} {e['ours_compute_s']:11.4f} {e['peer_compute_s']:11.4f} {e['ratio_compute']:7.1f}"
        )
    print(
        f"kernel m=1000 n=30 d=2: fixed δ {k['fixed_s'] * 1e6:.1f} µs (basis {k['basis_s'] * 1e6:.1f} µs), "
        f"auto δ {k['auto_s'] * 1e3:.3f} ms ({k['auto_evals']} evaluations)"
    )
    print(
        f"throughput: {k['fixed_samples_x_basis_per_s']:.3e} samples×basis/s fixed δ "
        f"({k['basis_samples_x_basis_per_s']:.3e} basis alone); scalar f64 multiply-add rate "
        f"{fma:.3e}/s; a Householder QR's {qr_madds / 1e6:.2f} M madd in the fixed-δ time: "
        f"{k['fixed_madd_per_s']:.3e}/s ({k['fixed_madd_per_s'] / fma:.2f}× scalar); the Krylov "
        f"fit's own {krylov_madds / 1e6:.2f} M: {k['fixed_krylov_madd_per_s']:.3e}/s "
        f"({k['fixed_krylov_madd_per_s'] / fma:.2f}×)"
    )


if __name__ == "__main__":
    main()
