"""Per-step cost of the Python master: CPU time (`time.thread_time`, so that other
processes on a loaded machine count less) of each part of a 10 kHz communication step, and of
the CSV trace per row, old way against new.

Usage: python python/bench_master.py DIST_DIR [--steps N] [--dlpm PATH]
(mode-1 Exp. 2 scenario at (0, -20) mm with realism on: the work of a reproduce run. `--dlpm`,
default target/release/dlpm: the tool that gives the mirror's corners for the capture metrics.)

The per-call figures are upper bounds: the timer around each group is a system call, after which
the next foreign call pays for its TLB misses (the FMUs' 34 MB tables in 4 KiB pages; with
transparent huge pages `always` the doSteps read 12 instead of 18 us). The last line, a whole
`master.run` with no timer inside, is the cost that counts (docs/cosim.md, "Caution on the
breakdown").
"""
import argparse
import ctypes
import gzip
import io
import os
import pathlib
import sys
import time
import zlib

import numpy as np
from isal import isal_zlib

from dlpm_cosim import experiments, master
from dlpm_cosim import csvfast  # noqa: E402
from dlpm_cosim.csvfast import format_rows, format_rows_numpy  # noqa: E402

CHOICE = {"x_m": 0.0, "y_m": -0.02, "frequency_hz": 226.5, "amplifier": 11}


def pair(dist, pp, cp):
    # process time: the plant's set-up runs work on other threads too
    c0 = time.process_time()
    plant = master.Unit(dist / "DLPMPlant.fmu", "plant")
    ctrl = master.Unit(dist / "DLPMController.fmu", "controller")
    for u, p in ((plant, pp), (ctrl, cp)):
        u.fmu.setupExperiment(startTime=0.0, stopTime=100.0)
        u.set_parameters(p)
        u.fmu.enterInitializationMode()
    plant.fmu.exitInitializationMode()
    ctrl.fmu.exitInitializationMode()
    plant.initialized = ctrl.initialized = True
    return plant, ctrl, time.process_time() - c0


def breakdown(plant, ctrl, n):
    """The loop of master.run, call for call, with a CPU timer around each group."""
    rec = master.RECORDED
    p_names = [v for _, u, names in rec if u == "plant" for v in names]
    c_names = [v for _, u, names in rec if u == "controller" for v in names]
    width = len(p_names) + len(c_names)
    table = np.empty((n + 1, width))
    get_p, get_c = plant.raw("fmi2GetReal"), ctrl.raw("fmi2GetReal")
    geti_c, seti_p = ctrl.raw("fmi2GetInteger"), plant.raw("fmi2SetInteger")
    setr_c, setr_p = ctrl.raw("fmi2SetReal"), plant.raw("fmi2SetReal")
    step_c, step_p = ctrl.raw("fmi2DoStep", master._DO_STEP), plant.raw("fmi2DoStep", master._DO_STEP)
    vr = {k: u.vrs(v) for k, (u, v) in {
        "p": (plant, p_names), "c": (ctrl, c_names), "cy": (ctrl, master.indexed("y", 9)),
        "pi": (plant, master.indexed("i", 40)), "csel": (ctrl, master.indexed("sel", 40)),
        "psel": (plant, master.indexed("sel", 40))}.items()}
    a = {k: ctypes.addressof(v) for k, v in vr.items()}
    sel = (ctypes.c_int * 40)()
    a_sel = ctypes.addressof(sel)
    pc, cc = (u.c if isinstance(u.c, int) else u.c.value for u in (plant, ctrl))
    base, row = table.ctypes.data, table.strides[0]
    a_c = base + 8 * len(p_names)
    a_i = base + 8 * (width - 40)
    tt = time.thread_time
    acc = np.zeros(5)
    # timer cost, subtracted
    t0 = tt()
    for _ in range(1000):
        tt()
    timer = (tt() - t0) / 1000
    h = 1e-4
    for k in range(n):
        t, off = k * h, k * row
        x0 = tt()
        s = get_p(pc, a["p"], len(p_names), base + off) | get_c(cc, a["c"], len(c_names), a_c + off)
        x1 = tt()
        s |= geti_c(cc, a["csel"], 40, a_sel) | setr_c(cc, a["cy"], 9, base + off)
        s |= setr_p(pc, a["pi"], 40, a_i + off) | seti_p(pc, a["psel"], 40, a_sel)
        x2 = tt()
        s |= step_c(cc, t, h, 1)
        x3 = tt()
        s |= step_p(pc, t, h, 1)
        x4 = tt()
        if s > 1:
            raise RuntimeError(f"an FMI call failed at step {k} (status {s})")
        acc += (x1 - x0, x2 - x1, x3 - x2, x4 - x3, 0.0)
    acc -= timer * n  # one timer call per group and step
    return acc[:4] / n, table[:n]


def per_row(label, n_rows, fn, reps=3):
    c0 = time.thread_time()
    for _ in range(reps):
        out = fn()
    dt = (time.thread_time() - c0) / reps / n_rows
    print(f"  {label:<58} {dt * 1e6:7.1f} us/row")
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dist")
    ap.add_argument("--steps", type=int, default=5000)
    ap.add_argument("--dlpm", type=pathlib.Path, default=pathlib.Path("target/release/dlpm"))
    a = ap.parse_args()
    dist = pathlib.Path(a.dist)
    print(f"load: {os.popen('uptime').read().strip()}")
    pp, cp = experiments.scenario("standstill", CHOICE, "exp2", True, 2.5, 6.0)
    plant, ctrl, cold = pair(dist, pp, cp)
    p2, c2, warm = pair(dist, pp, cp)  # first still loaded: as master.run's `keep`
    plant.close()
    ctrl.close()
    print(f"set-up of a pair (CPU, all threads): first in the process {cold:.2f} s, with the previous pair loaded {warm:.2f} s")
    (g, x, sc, sp), table = breakdown(p2, c2, a.steps)
    p2.close()
    c2.close()
    print(f"per step, CPU time ({a.steps} steps):")
    print(f"  controller fmi2DoStep                                      {sc * 1e6:7.1f} us")
    print(f"  plant fmi2DoStep                                           {sp * 1e6:7.1f} us")
    print(f"  2 fmi2GetReal (all recorded + exchanged reals, into the table) {g * 1e6:5.1f} us")
    print(f"  exchange: get sel, set y, set i, set sel                   {x * 1e6:7.1f} us")
    n = min(len(table), 2000)
    rows = np.column_stack([np.arange(n) * 1e-4, table[-n:]])
    cols64 = 1 + sum(len(v) for k, _, v in master.RECORDED if k in master.CSV_DEFAULT)

    def savetxt(r):
        s = io.StringIO()
        np.savetxt(s, r, fmt="%.9g", delimiter=",")
        return s.getvalue().encode()

    print(f"CSV trace per row, CPU time ({n} rows of this run):")
    text = per_row(f"np.savetxt %.9g, {rows.shape[1]} columns (the old master)", n, lambda: savetxt(rows))
    per_row("gzip level 9 of that (the old master)", n, lambda: gzip.compress(text, 9), reps=1)
    r64 = np.ascontiguousarray(rows[:, :cols64])
    text = per_row(f"csvfast.format_rows, {cols64} columns (default, no currents; {csvfast.BACKEND})", n,
                   lambda: format_rows(r64))
    per_row(f"csvfast.format_rows_numpy, {cols64} columns (the fallback)", n, lambda: format_rows_numpy(r64))
    per_row("zlib level 1 of that (the master before ISA-L)", n, lambda: zlib.compress(text, 1))
    per_row("ISA-L gzip level 1 of that (the master)", n, lambda: isal_zlib.compress(text, 1))
    per_row(f"csvfast.format_rows, {rows.shape[1]} columns (with the currents)", n, lambda: format_rows(rows))
    master.run(dist, 1e-4, pp, cp)  # loads the pair that the next run finds (keep=True)
    # a run's fixed cost: instantiating the pair next to the kept one, initialising, 10 steps,
    # the Result (the reproduction makes about 60 runs)
    fixed = []
    for _ in range(7):
        c0 = time.process_time()
        master.run(dist, 1e-3, pp, cp)
        fixed.append(time.process_time() - c0)
    print(f"master.run of 10 steps after a first (a run's fixed cost), CPU: median {np.median(fixed) * 1e3:.1f} ms "
          f"(min {min(fixed) * 1e3:.1f}, max {max(fixed) * 1e3:.1f}, 7 runs)")
    # the Python loop and the compiled one (crate master-loop, when built), alternating
    loops = [False] + ([True] if master._compiled_steps() else [])
    for compiled in loops * 2:
        t0, c0 = time.perf_counter(), time.process_time()
        r = master.run(dist, a.steps * 1e-4, pp, cp, compiled=compiled)
        print(f"master.run of {a.steps} steps without a trace, after a first run, "
              f"{'compiled' if compiled else 'Python'} loop: "
              f"{(time.process_time() - c0) / a.steps * 1e6:.1f} us CPU per step including its set-up "
              f"({time.perf_counter() - t0:.2f} s wall), error {r.error}")
    # what a reproduction's worker does with each run after it (e_l2, maps, tracking, corners)
    corners = experiments.mirror_corners(a.dlpm) if a.dlpm.is_file() else None
    took = []
    for _ in range(5):
        c0 = time.process_time()
        experiments.capture_metrics(r, 0.0, corners)
        took.append(time.process_time() - c0)
    print(f"capture metrics of that run ({len(r.t)} rows{'' if corners else ', no mirror corners: no --dlpm'}), "
          f"CPU: median {np.median(took) * 1e3:.1f} ms of 5 (a reproduction's run has 60 001 rows)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
