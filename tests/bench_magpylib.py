"""Times magpylib 6.3 on the work of the criterion benchmark `direct_force` and prints the ratio.

The work: M^M (3*281 x 40), the force per ampere of each of the 40 active coils on each of the
281 magnets, at the pose nominal(0.013, -0.021) (the one `dlpm/benches/direct_force.rs` uses).

Two magpylib timings:
  1. "same evaluations": magpylib computes B for exactly as many (magnet, point) pairs as the
     Rust adaptive rule does for M^M (the count comes from `dlpm force --json`), points spread
     over the 40 active coils, plus the numpy J x B sums: the per-evaluation speed ratio.
  2. "same accuracy": magpylib with the two-level Gauss-Legendre rule of tests/test_magpylib.py
     (which agrees with dlpm to < 0.1 % of the pair peak), i.e. what a user of magpylib would
     run to get M^M at that accuracy.

Usage:  .venv/bin/python tests/bench_magpylib.py [--run-cargo]
  --run-cargo first runs `cargo bench -p dlpm --bench direct_force` (same run), then reads the
  criterion medians from target/criterion.
"""
import json
import os
import pathlib
import subprocess
import sys
import time

import numpy as np
import magpylib as magpy

sys.path.insert(0, str(pathlib.Path(__file__).parent))
from test_magpylib import coil_points, magnet_forces, posed_magnets  # noqa: E402

REPO = pathlib.Path(__file__).resolve().parent.parent
BIN = pathlib.Path(os.environ.get("DLPM_BIN", REPO / "target" / "debug" / "dlpm"))


def dlpm(*args):
    out = subprocess.run([str(BIN), *args, "--json"], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def criterion_median_s(name):
    p = REPO / "target" / "criterion" / "direct" / name / "new" / "estimates.json"
    if not p.exists():
        return None
    return json.loads(p.read_text())["median"]["point_estimate"] * 1e-9


def main():
    if "--run-cargo" in sys.argv:
        subprocess.run(["cargo", "bench", "-p", "dlpm", "--bench", "direct_force"], cwd=REPO, check=True)
    z0 = dlpm("geometry")["pose"][2]
    pose = [0.013, -0.021, z0, 0.0, 0.0, 0.0]
    ptxt = ",".join(f"{v:.17g}" for v in pose)
    geo = dlpm("geometry", "--pose", ptxt)
    coils = {c["id"]: c for c in geo["coils"]}
    active = geo["active_coils"]
    n_rust = sum(dlpm("force", "--pose", ptxt, "--coil", str(c), "--direct")["field_evaluations"] for c in active)

    # 1. same number of field evaluations: every magnet at n_rust/281 points of the coils
    mags, _ = posed_magnets(geo)
    per_magnet = int(np.ceil(n_rust / len(mags)))
    pts, els = [], []
    for c in active:
        p, e = coil_points(coils[c], 0.02, 3)
        pts.append(p)
        els.append(e)
    pts, els = np.concatenate(pts), np.concatenate(els)
    reps = int(np.ceil(per_magnet / len(pts)))
    pts = np.tile(pts, (reps, 1))[:per_magnet]
    els = np.tile(els, (reps, 1))[:per_magnet]
    t0 = time.perf_counter()
    b = magpy.getB(mags, pts, squeeze=False)[:, 0, 0]
    _ = -np.cross(els[None], b).sum(axis=1)
    t_same_evals = time.perf_counter() - t0
    n_evals_1 = per_magnet * len(mags)

    # 2. same accuracy: the two-level rule of the pytest, all 40 coils
    t0 = time.perf_counter()
    mm = np.zeros((3 * len(mags), len(active)))
    for k, c in enumerate(active):
        f, _ = magnet_forces(geo, coils[c])
        mm[:, k] = f.ravel()
    t_same_acc = time.perf_counter() - t0

    rust_1 = criterion_median_s("mm_40_coils_281_magnets_1_thread")
    rust_n = criterion_median_s("mm_40_coils_281_magnets_all_threads")
    print(f"pose {pose}")
    print(f"dlpm adaptive rule: {n_rust} field evaluations for M^M (40 coils x 281 magnets)")
    print(f"magpylib, same evaluations ({n_evals_1}): {t_same_evals:.3f} s "
          f"({t_same_evals / n_evals_1 * 1e9:.0f} ns per evaluation)")
    print(f"magpylib, same accuracy (two-level rule of test_magpylib.py): {t_same_acc:.3f} s")
    if rust_1 is None:
        print("no criterion results in target/criterion: run with --run-cargo for the ratios")
        return
    print(f"dlpm criterion median: {rust_1:.3f} s (1 thread), {rust_n:.3f} s (all threads)")
    print(f"ratio magpylib/dlpm, same evaluations, 1 thread: {t_same_evals / rust_1:.1f}")
    print(f"ratio magpylib/dlpm, same accuracy, 1 thread: {t_same_acc / rust_1:.1f}")
    print(f"ratio magpylib/dlpm, same accuracy, all threads: {t_same_acc / rust_n:.1f}")


if __name__ == "__main__":
    main()
