"""The reproduction's wall time beside the stepping anchor, measured in one run: fmpy's
`simulate_fmu` stepping a Dahlquist FMU (x' = k x, next to no work per step) as many times as
the reproduction's runs have communication steps, then the reproduction itself
(`python -m dlpm_cosim.reproduce`, the runs of `cargo xtask reproduce`), and the ratio of the
two. The figure of the speed goal "reproduce within 2x that stepping anchor".

Usage: python python/bench_reproduce.py DIST_DIR [--dahlquist FMU] [--out DIR] [REPRODUCE ARGS...]

DIST_DIR holds the release FMUs (`cargo xtask dist --with-test-model` also writes
dist/Dahlquist.fmu, the default anchor). The steps of the anchor: every run of the reproduction
(experiments x modes x kinds, `experiments.PAPER_EXPS`, `experiments.MODES`) times its
settle + capture at 10 kHz; the stepped sines and the learning trials come on top in the
reproduction and are not counted in the anchor (they are printed beside it). The traces are
written (as `cargo xtask reproduce` does) unless --no-traces is passed on.

The anchor runs before and after the reproduction, and the ratio is to their mean: on a shared
machine the speed of the same code drifts by tens of percent within minutes, and an anchor
taken on one side only moved the ratio by as much (the ratios to each are printed too).
"""
import argparse
import os
import pathlib
import subprocess
import sys
import tempfile
import time

from fmpy import simulate_fmu

from dlpm_cosim import experiments


def anchor_steps(settle_s=2.5, capture_s=6.0, exps=experiments.PAPER_EXPS):
    runs = sum(len(experiments.MODES[kind]) * len(exps) for kind in ("standstill", "motion"))
    return runs, runs * int(round((settle_s + capture_s) / experiments.TS))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dist", type=pathlib.Path, help="folder with the release FMUs")
    ap.add_argument("--dahlquist", type=pathlib.Path, default=None, help="the anchor FMU (default DIST/Dahlquist.fmu)")
    ap.add_argument("--out", type=pathlib.Path, default=None, help="the reproduction's output folder (default a temporary one)")
    a, rest = ap.parse_known_args(argv)
    fmu = a.dahlquist or a.dist / "Dahlquist.fmu"
    if not fmu.is_file():
        print(f"bench_reproduce: no {fmu} (`cargo xtask dist --with-test-model` writes it)", file=sys.stderr)
        return 2
    beyond = "--beyond" in rest
    runs, steps = anchor_steps(exps=experiments.PAPER_EXPS + (("exp4",) if beyond else ()))
    print(f"load: {os.getloadavg()}", flush=True)

    def anchor(when):
        t0 = time.perf_counter()
        simulate_fmu(str(fmu), stop_time=steps * experiments.TS, step_size=experiments.TS,
                     output_interval=experiments.TS, fmi_type="CoSimulation")
        took = time.perf_counter() - t0
        print(f"anchor {when}: fmpy simulate_fmu, {fmu.name}, {steps} steps ({runs} runs x 8.5 s at 10 kHz): "
              f"{took:.1f} s", flush=True)
        return took
    before = anchor("before")
    out = a.out or pathlib.Path(tempfile.mkdtemp(prefix="bench-reproduce-"))
    cmd = [sys.executable, "-m", "dlpm_cosim.reproduce", "--dist", str(a.dist), "--out", str(out)] + rest
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if r.returncode != 0:
        print(r.stdout[-2000:], r.stderr[-2000:], file=sys.stderr)
        print(f"bench_reproduce: the reproduction failed ({r.returncode})", file=sys.stderr)
        return 1
    line = next((s for s in r.stdout.splitlines() if s.startswith("wall time of the experiments")), "")
    print(f"reproduction ({' '.join(rest) or 'defaults'}): {wall:.1f} s wall in all; {line}", flush=True)
    after = anchor("after")
    mean = 0.5 * (before + after)
    print(f"ratio reproduction / anchor: {wall / mean:.2f} (the goal: <= 2; to the anchor before "
          f"{wall / before:.2f}, after {wall / after:.2f})")
    print(f"load: {os.getloadavg()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
