"""CPU time of drawing the reproduction's Figures 6 (standstill, 4 modes x 2 maps) and 7 (motion,
the reference trajectory and 2 modes x 2 maps), `experiments.figure`, on synthetic maps (25 beam
values each, Exp. 2 in the thousands of nm and Exp. 3 below ten, the widest colorbar labels) in
a temporary folder. The first of each kind pays for matplotlib's imports and font cache; the
rounds after it are the figure's own cost.

Usage: python python/bench_figures.py [--rounds N] [--keep DIR]
"""
import argparse
import pathlib
import sys
import tempfile
import time

import numpy as np

from dlpm_cosim import experiments


def synthetic(seed=1):
    rng = np.random.default_rng(seed)
    choices = {m: dict(x_m=0.0, y_m=-0.02 * m, frequency_hz=200.0 * m, amplifier=3) for m in (1, 2, 3, 4)}
    results = {}
    for kind, modes in (("standstill", (1, 2, 3, 4)), ("motion", (1, 2))):
        for m in modes:
            for exp, scale in (("exp1", 1.0), ("exp2", 15000.0), ("exp3", 10.0), ("rigid", 1.0)):
                results[f"{kind}_mode{m}_{exp}"] = {"worst_map_nm": list(rng.uniform(0, scale, 25)), "error": None}
    t = np.arange(6000) * 1e-3
    results["motion_mode1_exp1"].update(t=list(t), r_x=list(0.05 * np.tanh(t - 3.0)))
    return choices, results


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3, help="rounds of both figures (default 3)")
    ap.add_argument("--keep", type=pathlib.Path, help="write the figures there (default a temporary folder)")
    a = ap.parse_args(argv)
    out = a.keep or pathlib.Path(tempfile.mkdtemp(prefix="bench-figures-"))
    out.mkdir(parents=True, exist_ok=True)
    choices, results = synthetic()
    for r in range(a.rounds):
        for kind in ("standstill", "motion"):
            c0 = time.process_time()
            experiments.figure(kind, choices, results, out)
            print(f"round {r + 1} {kind:<10} {time.process_time() - c0:.2f} s CPU"
                  + (" (with the imports)" if r == 0 and kind == "standstill" else ""), flush=True)
    print(f"figures in {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
