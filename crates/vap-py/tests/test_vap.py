"""Tests of the Python package `vap` against the `vap` command line and the method's invariants.

The command line is found as $VAP_CLI (scripts/python-check.sh builds it and sets it), else
`cargo run -q -p vap-cli --` from the repository root. LASA tests run when the data set is in
its cache (~/.cache/vap-studio/lasa, as the Rust LASA tests leave it) and are skipped otherwise.
"""

import json
import math
import os
import shlex
import subprocess
import threading
from pathlib import Path

import numpy as np
import pytest

import vap

ROOT = Path(__file__).resolve().parents[3]
EXAMPLES = sorted((ROOT / "assets" / "examples").glob("*.csv"))
LASA = Path.home() / ".cache" / "vap-studio" / "lasa" / "DataSet"
REL = 1e-12


def cli(*args):
    """The parsed JSON that `vap ARGS --json` prints."""
    base = shlex.split(os.environ["VAP_CLI"]) if "VAP_CLI" in os.environ else [
        "cargo", "run", "-q", "-p", "vap-cli", "--"]
    out = subprocess.run(base + [str(a) for a in args] + ["--json"], cwd=ROOT,
                         check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def cli_error(*args):
    """The one line `vap ARGS` prints on stderr when it fails (without `vap: `)."""
    base = shlex.split(os.environ["VAP_CLI"]) if "VAP_CLI" in os.environ else [
        "cargo", "run", "-q", "-p", "vap-cli", "--"]
    out = subprocess.run(base + [str(a) for a in args], cwd=ROOT, capture_output=True, text=True)
    assert out.returncode == 1, out
    line = out.stderr.strip().splitlines()[-1]
    assert line.startswith("vap: "), line
    return line[len("vap: "):]


def close(a, b, rel=REL, what=""):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape, f"{what}: shapes {a.shape} vs {b.shape}"
    scale = max(np.max(np.abs(b)), 1e-300)
    err = np.max(np.abs(a - b)) / scale if a.size else 0.0
    assert err <= rel, f"{what}: relative difference {err:.3g} > {rel:g}\n{a}\nvs\n{b}"


def wave(m=200, d=2):
    t = np.linspace(0.0, 2.0, m)
    cols = [np.sin(1.5 * t + k) * (k + 1) + 0.3 * np.abs(t - 1.0) for k in range(d)]
    return t, np.stack(cols, axis=1)


# ----- the command line's numbers -----


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_encode_matches_the_cli_on_the_bundled_examples(path):
    want = cli("encode", path)
    [demo] = vap.load(path)
    for enc in (vap.encode(demo), vap.encode(demo.X, t=demo.t, dims=demo.dims)):
        close(enc.points, want["points"], what=f"{path.name} points")
        close(enc.delta, want["delta"], what=f"{path.name} delta")
        for k in ("l2", "rmse", "max"):
            close(enc.error[k], want["error"][k], what=f"{path.name} error {k}")
        close(enc.manipulability, want["manipulability"], what=f"{path.name} μ")
        close(enc.reach, want["reach"], what=f"{path.name} reach")
        assert enc.dims == want["dims"] and len(demo) == want["samples"]
        assert enc.basis == want["basis"] == "nbernstein" and enc.order == want["order"] == 20
        assert enc.fit == want["fit"] and enc.delta_auto


@pytest.mark.parametrize("opts,flags", [
    (dict(order=8, basis="bernstein"), ["--order", 8, "--basis", "bernstein"]),
    (dict(order=12, delta=55.5, endpoints="paper"),
     ["--order", 12, "--delta", 55.5, "--endpoints", "paper"]),
    (dict(order=15, fit="near", reach=0.05), ["--order", 15, "--fit", "near", "--reach", 0.05]),
    (dict(order=6, basis="power"), ["--order", 6, "--basis", "power"]),
])
def test_encode_options_match_the_cli(opts, flags):
    path = ROOT / "assets" / "examples" / "sharp-turn.csv"
    want = cli("encode", path, *flags)
    enc = vap.encode(vap.load(path)[0], **opts)
    close(enc.points, want["points"], what=f"{opts} points")
    close(enc.error["l2"], want["error"]["l2"], what=f"{opts} l2")
    assert enc.delta == want["delta"] or math.isclose(enc.delta, want["delta"], rel_tol=REL)
    assert enc.reach_limit == want.get("reach_limit")


def test_clone_matches_the_cli():
    path = ROOT / "assets" / "examples" / "passage.csv"
    for method in ("shape", "cosine", "ramp"):
        want = cli("clone", path, "--sink", "1.5,-0.25", "--method", method)
        c = vap.clone(vap.encode(vap.load(path)[0]), [1.5, -0.25], method=method)
        close(c.points, want["points"], what=f"{method} points")
        np.testing.assert_array_equal(c.points[-1], [1.5, -0.25])
        info = c.clone_info
        assert info["method"] == method
        close(info["loss"], want["clone"]["loss"], what=f"{method} loss")
        doc = json.loads(c.to_document())
        assert doc["name"] == want["name"] and doc["clone"]["method"] == method
        close(doc["trajectory"]["positions"], want["trajectory"]["positions"], what="curve")


def test_manipulability_and_dmp_match_the_cli():
    for basis, order, delta in (("nbernstein", 20, 100.0), ("bernstein", 10, None),
                                ("power", 6, None), ("dmp", 20, None)):
        flags = ["--basis", basis, "--order", order] + (["--delta", delta] if delta else [])
        want = cli("manipulability", *flags)["mu"]
        close(vap.manipulability(basis, order, delta), want, what=f"μ {basis}")
    path = ROOT / "assets" / "examples" / "tremor.csv"
    want = cli("dmp", path, "--weights", 15)
    fitted = vap.dmp(vap.load(path)[0], weights=15)
    for k in ("l2", "rmse", "max"):
        close(fitted.error[k], want["error"][k], what=f"dmp {k}")
    assert fitted.weights.shape == (2, 15) and fitted.unscaled_dims == want["unscaled_dims"]
    close(fitted.rollout()[-1], fitted.goal, rel=0.05, what="rollout end")


def test_features_and_embeddings_match_the_cli():
    files = [p for p in EXAMPLES if p.name != "loop-3d.csv"]
    demos = [vap.load(p)[0] for p in files]
    want = cli("features", *files, "--order", 12)
    got = vap.features(demos, order=12)
    assert got.names == want["names"] and len(got) == len(files)
    assert got.values.shape == (len(files), len(want["names"]))
    assert set(got.groups) == {"deviation", "kappa-range", "kappa-spectrum"}
    for row, w in zip(got.values, want["rows"]):
        close(row, w["values"], what=f"features of {w['file']}")
    for method, flags in (("pca", []), ("tsne", ["--seed", 7, "--iterations", 300])):
        pts = cli("features", *files, "--order", 12, "--embed", method, *flags)
        kwargs = dict(seed=7, iterations=300) if method == "tsne" else {}
        coords = got.embed(method, **kwargs)
        close(coords, [[p["x"], p["y"]] for p in pts], rel=1e-9, what=method)
    only = vap.features(demos, order=12, feature_groups=["kappa_spectrum"])
    assert all(n.startswith("log_kappa_fft_") for n in only.names)
    with pytest.raises(ValueError, match=r"^demos\[1\]|dims"):
        vap.features([demos[0], np.zeros((50, 3))], order=5)
    with pytest.raises(ValueError, match=r"Fourier bins"):
        vap.features(demos, fft_bins=40)


def test_optimize_matches_the_cli():
    files = [ROOT / "assets" / "examples" / n for n in ("passage.csv", "reach.csv", "sharp-turn.csv")]
    want = cli("optimize", *files, "--order", 10, "--max-iterations", 40)
    got = vap.optimize([vap.load(p)[0] for p in files], order=10, max_iterations=40)
    close(got["points"], want["points"], what="optimum points")
    close(got["encoding"].points, want["points"], what="optimum encoding")
    for k in ("recons", "iterations", "evaluations", "samples", "delta"):
        close(got[k], want[k], what=k)
    for k in ("demos_mean", "optimized", "reduction_pct"):
        close(got["energy"][k], want["energy"][k], what=f"energy {k}")
        close(got["max_curvature"][k], want["max_curvature"][k], what=f"max κ {k}")
    assert got["stop"] == want["stop"] and got["converged"] == want["converged"]
    with pytest.raises(ValueError, match=r"power"):
        vap.optimize([vap.load(files[0])[0]], basis="power")
    # The optimum as a VAP document, as the editor saves an optimised set: its points are the
    # optimum and its samples the mean of the cloned demonstrations on the common grid.
    doc = json.loads(got["encoding"].to_document())
    assert doc["name"] == "optimum" and len(doc["demonstration"]["t"]) == got["samples"]
    back = vap.Encoding.from_document(got["encoding"].to_document())
    np.testing.assert_array_equal(back.points, got["encoding"].points)


# ----- arrays in and out -----


def test_shapes_and_dtypes():
    t, X = wave(150, 3)
    enc = vap.encode(X, t=t, order=10)
    assert enc.points.shape == (11, 3) and enc.points.dtype == np.float64
    assert enc.dims == ["x", "y", "z"] and enc.start == 0.0 and enc.duration == 2.0
    np.testing.assert_array_equal(enc.points[0], X[0])
    np.testing.assert_array_equal(enc.points[-1], X[-1])
    p = enc.decode()
    assert p.shape == (150, 3) and p.dtype == np.float64
    p, v = enc.decode(t[:7], derivatives=1)
    assert p.shape == v.shape == (7, 3)
    p, v, a = enc.decode([0.0, 1.0, 2.0], derivatives=2)
    assert a.shape == (3, 3)
    assert vap.encode(X[:, 0], order=5).points.shape == (6, 1)
    assert vap.encode(X, order=np.int64(7)).order == 7
    demo = vap.Demonstration(X, t=t, dims=["a", "b", "c"], name="w")
    assert demo.X.shape == (150, 3) and demo.t.shape == (150,) and demo.name == "w"
    assert vap.encode(demo).dims == ["a", "b", "c"]


def test_non_contiguous_float32_and_list_input_give_the_same_encoding():
    t, X = wave(120, 2)
    base = vap.encode(X, t=t, order=9)
    fortran = X.T.copy().T
    assert not fortran.flags["C_CONTIGUOUS"]
    np.testing.assert_array_equal(vap.encode(fortran, t=t, order=9).points, base.points)
    reversed_cols = X[:, ::-1]
    np.testing.assert_array_equal(
        vap.encode(reversed_cols, t=t, order=9).points, base.points[:, ::-1])
    strided = np.repeat(X, 2, axis=0)[::2]
    np.testing.assert_array_equal(vap.encode(strided, t=t[::1], order=9).points, base.points)
    np.testing.assert_array_equal(vap.encode(X.tolist(), t=list(t), order=9).points, base.points)
    x32 = X.astype(np.float32)
    np.testing.assert_array_equal(
        vap.encode(x32, t=t, order=9).points, vap.encode(x32.astype(np.float64), t=t, order=9).points)
    # Times default to uniform on [0, 1] s; a rate gives j/rate.
    u = vap.encode(X, order=9)
    assert u.duration == 1.0
    r = vap.encode(X, rate=50.0, order=9)
    assert math.isclose(r.duration, 119 / 50.0)
    np.testing.assert_allclose(u.points, r.points, rtol=1e-12, atol=1e-12)


def test_decode_derivatives_match_finite_differences_and_the_document_trajectory():
    t, X = wave(300, 2)
    enc = vap.encode(X, t=t, order=14)
    h = 1e-5
    p, v, a = enc.decode([1.3 - h, 1.3, 1.3 + h], derivatives=2)
    np.testing.assert_allclose((p[2] - p[0]) / (2 * h), v[1], rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose((v[2] - v[0]) / (2 * h), a[1], rtol=1e-5, atol=1e-5)
    doc = json.loads(enc.to_document())
    np.testing.assert_allclose(enc.decode(), doc["trajectory"]["positions"], rtol=0, atol=1e-15)
    at = enc.decode(rate=100.0)
    assert at.shape == (201, 2), "0 to 2 s at 100 Hz, both ends"
    np.testing.assert_allclose(at[-1], X[-1], atol=1e-12)


def test_documents_round_trip_and_the_cli_reads_them(tmp_path):
    t, X = wave(250, 2)
    enc = vap.encode(X, t=t + 3.0, order=12, name="wave")
    text = enc.to_document()
    doc = json.loads(text)
    assert doc["format"] == "vap-document" and doc["basis"]["order"] == 12
    assert doc["fit"]["kind"] == "free" and doc["editor"]["delta_auto"] is True
    back = vap.Encoding.from_document(text)
    np.testing.assert_array_equal(back.points, enc.points)
    assert back.delta == enc.delta and back.start == 3.0 and back.duration == enc.duration
    close(back.error["l2"], enc.error["l2"], what="l2 after reading back")
    assert back.to_document() == text
    np.testing.assert_array_equal(back.decode(rate=10.0), enc.decode(rate=10.0))
    path = tmp_path / "wave.json"
    path.write_text(text)
    want = cli("encode", path, "--order", 12)
    close(enc.points, want["points"], what="the CLI on the document's samples")
    [again] = vap.load(path)
    np.testing.assert_array_equal(again.X, X)
    with pytest.raises(ValueError, match=r"^document: invalid VAP document: .*points"):
        vap.Encoding.from_document(text.replace('"order": 12', '"order": 11'))
    with pytest.raises(ValueError, match=r"^doc\.json: "):
        vap.Encoding.from_document("{", name="doc.json")


def test_encode_all_equals_one_by_one():
    t, X = wave(200, 2)
    demos = [X * (1 + 0.05 * k) + 0.01 * k * np.sin(7 * X) for k in range(8)]
    batch = vap.encode_all(demos, order=10)
    for k, (b, x) in enumerate(zip(batch, demos)):
        alone = vap.encode(x, order=10)
        close(b.error["l2"], alone.error["l2"], rel=1e-9, what=f"demo {k}")
        close(b.points, alone.points, rel=1e-6, what=f"demo {k} points")
    with pytest.raises(ValueError, match=r"^demos\[1\]: X: "):
        vap.encode_all([X, X[:, :0]], order=10)


def test_threads_can_encode_at_once():
    t, X = wave(400, 2)
    want = vap.encode(X, t=t).points
    got = [None] * 4

    def work(k):
        got[k] = vap.encode(X, t=t).points

    threads = [threading.Thread(target=work, args=(k,)) for k in range(4)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    for g in got:
        np.testing.assert_array_equal(g, want)


# ----- bad input: ValueError with the command line's messages -----


def test_bad_input_raises_value_error_with_the_message():
    t, X = wave(40, 2)
    bad = X.copy()
    bad[3, 1] = np.nan
    cases = [
        (lambda: vap.encode(bad, t=t), r"^X: position must be finite: sample 3 is NaN$"),
        (lambda: vap.encode(np.zeros((4, 3, 2))),
         r"^X: must be a 2-D array \(m samples × d dims\), got shape \(4, 3, 2\)$"),
        (lambda: vap.encode(X, t=t[::-1]),
         r"^t: time must strictly increase: sample 1 has t = "),
        (lambda: vap.encode(X, t=t[:-1]), r"^t: has 39 times but X has 40 samples"),
        (lambda: vap.encode(X, t=t, rate=10.0), r"^give t or rate, not both$"),
        (lambda: vap.encode(X[:10], order=30),
         r"^X: order 30 needs at least 31 samples \(order \+ 1\), got 10$"),
        (lambda: vap.encode(X, order=0), r"^order must be from 1 to 1000, got 0$"),
        (lambda: vap.encode(X, order=10**30), r"^order must be from 1 to 1000, got 10{30}$"),
        (lambda: vap.encode(X, order=2.5), r"^order must be a whole number from 1 to 1000: 2.5$"),
        (lambda: vap.encode(X, order=True), r"^order must be a whole number from 1 to 1000: True$"),
        (lambda: vap.encode(X, basis="spline"), r"^basis: must be .*got \"spline\"$"),
        (lambda: vap.encode(X, delta=-1.0), r"^delta must be positive and finite, got -1$"),
        (lambda: vap.encode(X, delta="wide"), r"^delta must be `auto` or a positive number"),
        (lambda: vap.encode(X, basis="bernstein", delta=5.0),
         r"^delta applies only to basis=\"nbernstein\"$"),
        (lambda: vap.encode(X, reach=float("nan")), r"^reach must be finite and at least 0"),
        (lambda: vap.encode([[1.0, "a"], [2.0, 3.0]]), r"^X: must be an array of real numbers"),
        (lambda: vap.encode(X + 1j), r"^X: must be an array of real numbers, got dtype complex128$"),
        (lambda: vap.encode([[1.0, 2.0], [3.0]]), r"^X: must be an array of numbers: "),
        (lambda: vap.encode(X, t=np.linspace(0, 1e-300, 40), order=5).decode(derivatives=2),
         r"^t: the derivatives overflow f64 over a movement of 1e-300 s$"),
        (lambda: vap.encode(X[:1]), r"^X: a demonstration needs at least 2 samples"),
        (lambda: vap.encode(X, t=np.array([0.0, np.inf] * 20)), r"^t: "),
        (lambda: vap.encode(X, dims=["a"]), r"^dims: has 1 names but X has 2 dims"),
        (lambda: vap.encode(X).decode([0.5, 7.0]), r"^t: time 2 of 2 is 7 s, outside"),
        (lambda: vap.encode(X).decode(derivatives=3), r"^derivatives must be 0, 1 or 2, got 3$"),
        (lambda: vap.clone(vap.encode(X), [1.0]),
         r"^sink: has 1 coordinate but the encoding has 2 dims \(x, y\)$"),
        (lambda: vap.clone(vap.encode(X), [1.0, 2.0], method="warp"), r"^method: must be"),
        (lambda: vap.manipulability("nbernstein", 20), r"needs delta"),
        (lambda: vap.manipulability("bernstein", 20, samples=10),
         r"^order 20: order 20 needs at least 21 samples"),
        (lambda: vap.load("no/such/file.csv"), r"^no/such/file.csv: cannot read: "),
        (lambda: vap.encode(X, timing="bent"),
         r"^timing: must be \"uniform\" or \"warped\", got \"bent\"$"),
        (lambda: vap.encode_all([X], timing="bent"), r"^timing: must be"),
        (lambda: vap.encode_periodic(X, period=-1), r"^period must be positive and finite, got -1$"),
        (lambda: vap.encode_periodic(X, period="sometimes"),
         r"^period must be `auto` or a number of seconds: \"sometimes\"$"),
        (lambda: vap.encode_periodic(X, period=True),
         r"^period must be `auto` or a number of seconds: True$"),
        (lambda: vap.encode_periodic(X, period="auto"),
         r"^X: period=\"auto\" found no repetition in the samples \(one cycle\? then leave "
         r"period out: the whole recording is taken as one cycle\)$"),
        (lambda: vap.encode_periodic(X, order=50),
         r"^X: order 50 needs at least 50 samples, the data has 40$"),
        (lambda: vap.encode_periodic(X, order=0), r"^order must be from 1 to 1000, got 0$"),
        (lambda: vap.encode_periodic(X, order=2), r"^X: .*at least 3 points for a closed polygon"),
        (lambda: vap.encode_periodic(X, delta=0.0), r"^delta must be positive and finite, got 0$"),
        (lambda: vap.encode_periodic(X).decode(until=5.0), r"^until applies only with rate"),
        (lambda: vap.encode_periodic(X).decode(rate=10.0, until=-1.0),
         r"^until: must be after the start, 0, got -1$"),
        (lambda: vap.encode_periodic(X).decode(rate=1e300, until=1e300),
         r"^rate: .* times from 0 to 1e300: at most 2000000$"),
        (lambda: vap.encode_periodic(X).decode([0.5, np.nan]), r"^t: time must be finite"),
        (lambda: vap.encode_periodic(X).decode(derivatives=3),
         r"^derivatives must be 0, 1 or 2, got 3$"),
    ]
    for call, pattern in cases:
        with pytest.raises(ValueError, match=pattern):
            call()


@pytest.mark.parametrize("content,name", [
    ("t,x\n0,1\n1,abc\n", "bad.csv"),
    ("t,x\n0,1\n0,2\n", "unsorted.csv"),
    ("t,x\n0,1\n1,nan\n", "nan.csv"),
])
def test_file_errors_are_the_clis(tmp_path, content, name):
    path = tmp_path / name
    path.write_text(content)
    want = cli_error("encode", path)
    with pytest.raises(ValueError) as e:
        vap.encode(vap.load(path)[0])
    assert str(e.value) == want


def test_order_too_large_for_a_file_is_the_clis_message(tmp_path):
    path = tmp_path / "short.csv"
    path.write_text("t,x,y\n" + "".join(f"{j / 10},{j},{j * j}\n" for j in range(10)))
    want = cli_error("encode", path, "--order", 30)
    with pytest.raises(ValueError) as e:
        vap.encode(vap.load(path)[0], order=30)
    assert str(e.value) == want


# ----- loading -----


@pytest.mark.skipif(not LASA.is_dir(), reason="LASA is not in ~/.cache/vap-studio/lasa")
def test_lasa_files_hold_seven_demonstrations():
    path = LASA / "Sharpc.mat"
    demos = vap.load(path)
    assert len(demos) == 7 and [d.index for d in demos] == list(range(1, 8))
    assert all(d.X.shape == (1000, 2) and d.file == str(path) for d in demos)
    want = cli("encode", path, "--demo", 3)
    close(vap.encode(demos[2]).points, want["points"], what="Sharpc demo 3")


def test_jigsaws_arm_and_group(tmp_path):
    frame = lambda k: " ".join(str(c + k) for c in range(76))  # noqa: E731
    path = tmp_path / "Suturing_B001.txt"
    path.write_text("\n".join(frame(k) for k in range(5)) + "\n")
    [right] = vap.load(path)
    assert right.dims[0] == "slave_right_x" and right.X.shape == (5, 3)
    [grip] = vap.load(path, arm="master-left", group="gripper")
    assert grip.X.shape == (5, 1) and grip.dims[0].startswith("master_left")
    with pytest.raises(ValueError, match=r"^arm: must be"):
        vap.load(path, arm="left")


def rotation_about(axis, angle):
    """Rodrigues' formula."""
    a = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k


def pose_truth(s):
    """1.5 turns about a wandering axis (where rotation vectors fail, docs/method.md §15)."""
    axis = [0.4 * math.sin(2 * s), 0.3, 1.0]
    return (np.array([0.04 * s, 0.015 * math.sin(3 * s), -0.008 * s * s]),
            rotation_about(axis, 0.3 + 3 * math.pi * s))


def test_a_pose_decodes_to_rotations_and_clones_to_a_new_end_orientation(tmp_path):
    frames = 300
    lines = []
    for j in range(frames):
        p, r = pose_truth(j / (frames - 1))
        f = np.zeros(76)
        for arm in range(4):
            f[19 * arm + 3:19 * arm + 12] = np.eye(3).ravel()
        f[57:60], f[60:69] = p, r.ravel()
        lines.append(" ".join(f"{v:.6f}" for v in f))
    path = tmp_path / "Suturing_B001.txt"
    path.write_text("\n".join(lines) + "\n")
    [demo] = vap.load(path, group="pose")
    assert demo.dims[3:] == [f"slave_right_{c}" for c in ("qw", "qx", "qy", "qz")]
    enc = vap.encode(demo, order=20)
    o = enc.orientation
    assert o["chart"] == "quaternion" and o["dims"] == demo.dims[3:]
    np.testing.assert_allclose(o["reference"], pose_truth(0.0)[1], atol=2e-6)

    r, w = enc.rotations(derivatives=1)
    assert r.shape == (frames, 3, 3) and w.shape == (frames, 3)
    eye = np.broadcast_to(np.eye(3), r.shape)
    assert np.abs(np.transpose(r, (0, 2, 1)) @ r - eye).max() < 1e-12
    assert np.abs(np.linalg.det(r) - 1).max() < 1e-12
    truth = np.array([pose_truth(j / (frames - 1))[1] for j in range(frames)])
    # The angle between each decoded rotation and the truth: ‖A − B‖_F = 2√2 sin(θ/2).
    chord = np.linalg.norm(r - truth, axis=(1, 2)) / (2 * math.sqrt(2))
    angles = 2 * np.arcsin(np.minimum(chord, 1))
    assert angles.max() < 5e-3
    # The angular velocity against central differences of the true rotations (30 Hz).
    for j in (40, 150, 260):
        d = (truth[j + 1] - truth[j - 1]) * 15.0 @ truth[j].T
        want = np.array([d[2, 1], d[0, 2], d[1, 0]])
        assert np.linalg.norm(w[j] - want) < 0.02 * np.linalg.norm(want), j
    # The document round trip keeps the orientation, and decodes the same rotations.
    back = vap.Encoding.from_document(enc.to_document())
    np.testing.assert_allclose(back.rotations(rate=30.0), enc.rotations(rate=30.0),
                               rtol=0, atol=1e-15)

    # A clone to a new end pose: the end orientation turned 0.4 rad more about y.
    end_p, end_r = pose_truth(1.0)
    target = end_r @ rotation_about([0, 1, 0], 0.4)
    c = vap.clone(enc, end_p + [0.01, 0, -0.005], sink_rotation=target)
    rc = c.rotations()
    assert np.abs(rc[-1] - target).max() < 1e-12
    assert np.abs(rc[0] - truth[0]).max() < 2e-6
    assert np.abs(c.decode()[-1, :3] - (end_p + [0.01, 0, -0.005])).max() < 1e-12
    with pytest.raises(ValueError, match=r"^sink: with sink_rotation, give the dims other than"):
        vap.clone(enc, np.zeros(7), sink_rotation=target)
    with pytest.raises(ValueError, match=r"^sink_rotation: is not a rotation"):
        vap.clone(enc, end_p, sink_rotation=1.5 * target)
    plain = vap.encode(vap.load(EXAMPLES[0])[0])
    assert plain.orientation is None
    with pytest.raises(ValueError, match=r"has no orientation"):
        plain.rotations()


def test_the_package_ships_its_type_stubs():
    root = Path(vap.__file__).parent
    assert (root / "py.typed").is_file()
    assert any((root / n).is_file() for n in ("__init__.pyi", "vap.pyi"))
    assert vap.encode.__doc__ and "vap encode" in vap.encode.__doc__


@pytest.mark.parametrize("path", EXAMPLES[:2], ids=lambda p: p.name)
def test_to_document_is_what_vap_encode_document_prints(path):
    want = cli_document("encode", path, "--order", 12)
    got = json.loads(vap.encode(vap.load(path)[0], order=12).to_document())
    assert got == want
    decoded = vap.Encoding.from_document(json.dumps(want)).decode(rate=50.0, derivatives=1)
    assert decoded[0].shape == decoded[1].shape


def cli_document(*args):
    """The VAP document that `vap ARGS --document` prints."""
    base = shlex.split(os.environ["VAP_CLI"]) if "VAP_CLI" in os.environ else [
        "cargo", "run", "-q", "-p", "vap-cli", "--"]
    out = subprocess.run(base + [str(a) for a in args] + ["--document"], cwd=ROOT,
                         check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def test_vap_decode_npy_is_what_encoding_decode_gives(tmp_path):
    path = ROOT / "assets" / "examples" / "reach.csv"
    enc = vap.encode(vap.load(path)[0], order=14)
    doc = tmp_path / "reach.json"
    doc.write_text(enc.to_document())
    out = tmp_path / "reach.npy"
    base = shlex.split(os.environ["VAP_CLI"]) if "VAP_CLI" in os.environ else [
        "cargo", "run", "-q", "-p", "vap-cli", "--"]
    subprocess.run(base + ["decode", str(doc), "--rate", "40", "--derivatives", "2",
                           "--format", "npy", "--output", str(out)], cwd=ROOT, check=True)
    table = np.load(out)
    p, v, a = enc.decode(rate=40.0, derivatives=2)
    np.testing.assert_array_equal(table[:, 0], enc.start + np.arange(len(p)) / 40.0)
    np.testing.assert_allclose(table[:, 1:], np.hstack([p, v, a]), rtol=1e-12, atol=1e-12)


# ----- periodic encodings (docs/method.md §17) -----

SUTURE = ROOT / "assets" / "examples" / "suture-loops.csv"


@pytest.mark.parametrize("opts,flags", [
    (dict(), []),
    (dict(period=2.0), ["--period", 2.0]),
    (dict(period="auto"), ["--period", "auto"]),
    (dict(order=9, delta=300.0, period=" 2 "), ["--delta", 300.0, "--period", 2]),
], ids=["whole", "given", "auto", "fixed-delta"])
def test_encode_periodic_matches_the_cli(opts, flags):
    flags = ["--periodic", "--order", opts.get("order", 15), *flags]
    want = cli("encode", SUTURE, *flags)
    [demo] = vap.load(SUTURE)
    enc = vap.encode_periodic(demo, **opts)
    assert want["basis"] == "periodic" and enc.order == want["order"]
    assert enc.points.shape == (want["order"], 2)
    close(enc.points, want["points"], what=f"{opts} points")
    close(enc.delta, want["delta"], what=f"{opts} delta")
    close(enc.period, want["period_secs"], what=f"{opts} period")
    close(enc.cycles, want["cycles"], what=f"{opts} cycles")
    for k in ("l2", "rmse", "max"):
        close(enc.error[k], want["error"][k], what=f"{opts} error {k}")
    assert enc.period_source == want["period"] and enc.delta_auto == want["delta_auto"]
    assert enc.dims == want["dims"] and enc.start == 0.0 and enc.duration == 6.0
    doc = json.loads(enc.to_document())
    assert doc == cli_document("encode", SUTURE, *flags)
    assert doc["basis"]["kind"] == "periodic" and doc["endpoints"] == "closed"
    # The same from arrays.
    again = vap.encode_periodic(demo.X, t=demo.t, **opts)
    np.testing.assert_array_equal(again.points, enc.points)


def noisy_circle(cycles=4, period=1.25, rate=80.0, noise=0.01, seed=3):
    rng = np.random.default_rng(seed)
    t = np.arange(int(cycles * period * rate) + 1) / rate
    phase = 2 * np.pi * t / period
    X = np.stack([np.cos(phase) + 0.3 * np.cos(2 * phase), np.sin(phase)], axis=1)
    return t, X + noise * rng.standard_normal(X.shape)


def test_period_auto_finds_the_period_of_a_noisy_circle():
    t, X = noisy_circle()
    enc = vap.encode_periodic(X, t=t + 10.0, period="auto", order=12)
    assert enc.period_source == "estimated" and abs(enc.period - 1.25) < 5e-3
    assert enc.start == 10.0 and enc.error["rmse"] < 0.02
    whole = vap.encode_periodic(X, t=t, order=12)
    assert whole.period_source == "whole" and whole.period == t[-1]
    assert "PeriodicEncoding(order=12" in repr(enc) and "(estimated)" in repr(enc)


def test_a_periodic_encoding_decodes_at_any_time_and_round_trips(tmp_path):
    [demo] = vap.load(SUTURE)
    enc = vap.encode_periodic(demo, period="auto")
    T = enc.period
    # Past the end of the recording (6 s) the movement repeats.
    t = np.linspace(-3.0, 25.0, 701)
    p, v, a = enc.decode(t, derivatives=2)
    for k in (1, 7):
        q, w, b = enc.decode(t + k * T, derivatives=2)
        np.testing.assert_allclose(q, p, rtol=0, atol=1e-9 * np.abs(p).max())
        np.testing.assert_allclose(w, v, rtol=0, atol=1e-9 * np.abs(v).max())
        np.testing.assert_allclose(b, a, rtol=0, atol=1e-8 * np.abs(a).max())
    h = 1e-5
    for at in (0.3, 5.9, 17.2):
        p, v, a = enc.decode([at - h, at, at + h], derivatives=2)
        np.testing.assert_allclose((p[2] - p[0]) / (2 * h), v[1], rtol=1e-6, atol=1e-5)
        np.testing.assert_allclose((v[2] - v[0]) / (2 * h), a[1], rtol=1e-5, atol=1e-3)
    assert enc.decode().shape == (len(demo), 2)
    at = enc.decode(rate=20.0)
    assert at.shape == (121, 2), "0 to 6 s at 20 Hz, both ends"
    long, vel = enc.decode(rate=20.0, until=15.0, derivatives=1)
    assert long.shape == vel.shape == (301, 2)
    np.testing.assert_array_equal(long[:121], at)
    # The document reads back to the same encoding, and `vap decode` decodes it the same.
    text = enc.to_document()
    back = vap.PeriodicEncoding.from_document(text)
    np.testing.assert_array_equal(back.points, enc.points)
    assert (back.delta, back.period, back.start, back.period_source) == (
        enc.delta, enc.period, enc.start, "estimated")
    for k in ("l2", "rmse", "max"):
        close(back.error[k], enc.error[k], rel=1e-12, what=f"error {k} read back")
    assert back.to_document() == text
    np.testing.assert_array_equal(back.decode(rate=20.0, until=15.0), long)
    path = tmp_path / "loops.json"
    path.write_text(text)
    base = shlex.split(os.environ["VAP_CLI"]) if "VAP_CLI" in os.environ else [
        "cargo", "run", "-q", "-p", "vap-cli", "--"]
    out = subprocess.run(base + ["decode", str(path), "--rate", "20", "--until", "15",
                                 "--derivatives", "1", "--format", "json"],
                         cwd=ROOT, check=True, capture_output=True, text=True)
    want = json.loads(out.stdout)
    np.testing.assert_array_equal(want["t"], 0.0 + np.arange(301) / 20.0)
    close(long, want["positions"], what="vap decode positions")
    close(vel, want["velocities"], what="vap decode velocities")
    # Each class reads its own kind of document, and says which one to use for the other.
    with pytest.raises(ValueError, match=r"^document: is a periodic document .*"
                                         r"vap\.PeriodicEncoding\.from_document$"):
        vap.Encoding.from_document(text)
    with pytest.raises(ValueError, match=r"^open\.json: is not a periodic document .*"
                                         r"vap\.Encoding\.from_document$"):
        vap.PeriodicEncoding.from_document(vap.encode(demo).to_document(), name="open.json")


# ----- warped attention timing (docs/method.md §16) -----


@pytest.mark.parametrize("opts,flags", [
    (dict(), []),
    (dict(fit="near", reach=0.02), ["--fit", "near", "--reach", 0.02]),
    (dict(basis="bernstein"), ["--basis", "bernstein"]),
], ids=["free", "near", "bernstein"])
def test_warped_timing_matches_the_cli(opts, flags):
    path = ROOT / "assets" / "examples" / "sharp-turn.csv"
    flags = ["--order", 12, "--timing", "warped", *flags]
    want = cli("encode", path, *flags)
    [demo] = vap.load(path)
    enc = vap.encode(demo, order=12, timing="warped", **opts)
    close(enc.points, want["points"], what=f"{opts} points")
    for k in ("l2", "rmse", "max"):
        close(enc.error[k], want["error"][k], what=f"{opts} error {k}")
    close(enc.reach, want["reach"], what=f"{opts} reach")
    timing = enc.timing
    assert timing["kind"] == want["timing"]["kind"] == "warped"
    for k in ("skew", "ends", "attention_times"):
        close(timing[k], want["timing"][k], what=f"{opts} timing {k}")
    assert len(timing["attention_times"]) == 13 and "timing='warped'" in repr(enc)
    uniform = vap.encode(demo, order=12, **opts)
    assert uniform.timing == {"kind": "uniform", "skew": None, "ends": None,
                              "attention_times": [i / 12 for i in range(13)]}
    assert enc.error["l2"] <= uniform.error["l2"]
    text = enc.to_document()
    assert json.loads(text) == cli_document("encode", path, *flags)
    back = vap.Encoding.from_document(text)
    assert back.timing == timing and back.to_document() == text
    np.testing.assert_array_equal(back.decode(rate=50.0, derivatives=2)[2],
                                  enc.decode(rate=50.0, derivatives=2)[2])
    close(back.error["l2"], enc.error["l2"], rel=1e-12, what="l2 read back")


def test_warped_timing_in_batches_and_clones():
    t, X = wave(200, 2)
    demos = [X * (1 + 0.05 * k) for k in range(7)]
    for b, x in zip(vap.encode_all(demos, order=10, timing="warped"), demos):
        alone = vap.encode(x, order=10, timing="warped")
        np.testing.assert_array_equal(b.points, alone.points)
        assert b.timing == alone.timing
    path = ROOT / "assets" / "examples" / "passage.csv"
    want = cli("clone", path, "--order", 12, "--timing", "warped", "--sink", "1.5,-0.25")
    c = vap.clone(vap.encode(vap.load(path)[0], order=12, timing="warped"), [1.5, -0.25])
    close(c.points, want["points"], what="clone points")
    assert json.loads(c.to_document())["timing"] == want["timing"]
