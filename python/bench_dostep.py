"""Per-doStep cost of the plant and the controller FMU beside a Dahlquist FMU, all three stepped
in one fmpy loop: the figure of the "speed" goal (each doStep within 4x the Dahlquist doStep
measured in the same loop).

Usage: python python/bench_dostep.py DIST_DIR [--dahlquist FMU] [--steps N] [--warm-up N]
       [--rounds R]

The FMUs are instantiated by fmpy (`FMU2Slave`, through `dlpm_cosim.master.Unit`) and then
called the way `master.run` calls them: raw ctypes prototypes of the FMI 2.0 functions taking
plain addresses (`Unit.raw`), no fmpy wrapper per call. Each step: the plant's 9 readings into
the controller, the controller's 40 currents and 40 quadrants into the plant, then the
controller doStep, the plant doStep and one doStep of the Dahlquist FMU (x' = k x, the test
model of the FMI layer, `fmu-dahlquist`: an FMU that does next to nothing, so its doStep is
the cost of the call through ctypes and the layer). Every doStep is timed on its own with
`time.perf_counter_ns` (wall clock; the ~60 ns of the two timer calls is in all three).
Medians over `--steps` steps after `--warm-up` steps, scenario: the reproduce's Exp. 2 at
(0, -20) mm, disturbance amplifier 11 at 226.5 Hz, realism off and on (the plant's; the
controller has none). With `--rounds` > 1 the pair of scenarios is repeated and every
round printed (the machine is shared: figures swing).

The Dahlquist FMU is ours, not the Reference-FMUs' one (`cargo xtask dist --with-test-model`
writes dist/Dahlquist.fmu); its doStep here is the in-loop anchor of the ratios.
"""
import argparse
import array
import ctypes
import gc
import os
import pathlib
import statistics
import sys
import time

import numpy as np

from dlpm_cosim import experiments, master

CHOICE = {"x_m": 0.0, "y_m": -0.02, "frequency_hz": 226.5, "amplifier": 11}
H = 1e-4


def start(unit, params, stop):
    unit.fmu.setupExperiment(startTime=0.0, stopTime=stop)
    unit.set_parameters(params)
    unit.fmu.enterInitializationMode()


def measure(dist, dahlquist, realism, warm_up, steps):
    """Medians (ns) of the controller, plant and Dahlquist doSteps over `steps` steps."""
    pp, cp = experiments.scenario("standstill", CHOICE, "exp2", realism, 2.5, 6.0)
    n = warm_up + steps
    stop = (n + 1) * H
    plant = master.Unit(dist / "DLPMPlant.fmu", "plant")
    ctrl = master.Unit(dist / "DLPMController.fmu", "controller")
    dahl = master.Unit(dahlquist, "dahlquist")
    try:
        start(plant, pp, stop)
        start(ctrl, cp, stop)
        start(dahl, {}, stop)
        plant.fmu.exitInitializationMode()
        y = (ctypes.c_double * 9)()
        plant.raw("fmi2GetReal")(plant.c, ctypes.addressof(plant.vrs(master.indexed("y", 9))), 9,
                                 ctypes.addressof(y))
        vr_cy = ctrl.vrs(master.indexed("y", 9))
        ctrl.raw("fmi2SetReal")(ctrl.c, ctypes.addressof(vr_cy), 9, ctypes.addressof(y))
        ctrl.fmu.exitInitializationMode()
        dahl.fmu.exitInitializationMode()
        pc, cc, dc = (u.c if isinstance(u.c, int) else u.c.value for u in (plant, ctrl, dahl))
        get_p, get_c = plant.raw("fmi2GetReal"), ctrl.raw("fmi2GetReal")
        geti_c, seti_p = ctrl.raw("fmi2GetInteger"), plant.raw("fmi2SetInteger")
        setr_c, setr_p = ctrl.raw("fmi2SetReal"), plant.raw("fmi2SetReal")
        step_c = ctrl.raw("fmi2DoStep", master._DO_STEP)
        step_p = plant.raw("fmi2DoStep", master._DO_STEP)
        step_d = dahl.raw("fmi2DoStep", master._DO_STEP)
        keep = [plant.vrs(master.indexed("y", 9)), vr_cy, ctrl.vrs(master.indexed("i", 40)),
                plant.vrs(master.indexed("i", 40)), ctrl.vrs(master.indexed("sel", 40)),
                plant.vrs(master.indexed("sel", 40))]
        a_py, a_cy, a_ci, a_pi, a_cs, a_ps = (ctypes.addressof(v) for v in keep)
        buf_y, buf_i, buf_s = (ctypes.c_double * 9)(), (ctypes.c_double * 40)(), (ctypes.c_int * 40)()
        b_y, b_i, b_s = (ctypes.addressof(b) for b in (buf_y, buf_i, buf_s))
        tc, tp, td = (array.array("q", bytes(8 * n)) for _ in range(3))
        clock = time.perf_counter_ns
        gc_was_on = gc.isenabled()
        gc.disable()
        try:
            for k in range(n):
                t = k * H
                s = get_p(pc, a_py, 9, b_y) | get_c(cc, a_ci, 40, b_i) | geti_c(cc, a_cs, 40, b_s)
                s |= setr_c(cc, a_cy, 9, b_y) | setr_p(pc, a_pi, 40, b_i) | seti_p(pc, a_ps, 40, b_s)
                c0 = clock()
                s |= step_c(cc, t, H, 1)
                c1 = clock()
                s |= step_p(pc, t, H, 1)
                c2 = clock()
                s |= step_d(dc, t, H, 1)
                c3 = clock()
                if s > 1:
                    raise RuntimeError(f"an FMI call failed at step {k} (status {s}): "
                                       f"{(plant.messages + ctrl.messages + dahl.messages)[-3:]}")
                tc[k], tp[k], td[k] = c1 - c0, c2 - c1, c3 - c2
        finally:
            if gc_was_on:
                gc.enable()
        return tuple(statistics.median(a[warm_up:]) for a in (tc, tp, td))
    finally:
        for u in (plant, ctrl, dahl):
            u.close()


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("dist", type=pathlib.Path)
    ap.add_argument("--dahlquist", type=pathlib.Path, help="default: DIST/Dahlquist.fmu")
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--warm-up", type=int, default=2000)
    ap.add_argument("--rounds", type=int, default=1)
    a = ap.parse_args()
    dahlquist = a.dahlquist or a.dist / "Dahlquist.fmu"
    if not dahlquist.is_file():
        sys.exit(f"no Dahlquist FMU at {dahlquist} (`cargo xtask dist --with-test-model`, or --dahlquist)")
    print(f"load before: {os.popen('uptime').read().strip()}")
    print(f"medians of {a.steps} doSteps after {a.warm_up} (wall time, perf_counter_ns), "
          f"fmpy FMU2Slave instances called through raw ctypes prototypes as in master.run")
    print(f"{'round':>5} {'realism':>7} {'controller':>11} {'plant':>9} {'Dahlquist':>10} "
          f"{'ctrl/Dahl':>9} {'plant/Dahl':>10}")
    for r in range(a.rounds):
        for realism in (False, True):
            c, p, d = measure(a.dist, dahlquist, realism, a.warm_up, a.steps)
            print(f"{r + 1:>5} {'on' if realism else 'off':>7} {c / 1e3:8.2f} us {p / 1e3:6.2f} us "
                  f"{d / 1e3:7.3f} us {c / d:9.2f} {p / d:10.2f}", flush=True)
    print(f"load after: {os.popen('uptime').read().strip()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
