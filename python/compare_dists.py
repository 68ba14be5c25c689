"""Whether two builds of the FMU pair give the same closed loop, bit for bit: the check that a
speed change left the numbers alone (docs/engineering/performance.md).

Usage: python python/compare_dists.py DIST_A DIST_B [--duration S]

Runs `master.run` with each pair (DLPMPlant.fmu, DLPMController.fmu of each directory) on the
reproduce's Exp. 2 scenario at (0, -20) mm (disturbance amplifier 11 at 226.5 Hz), realism off
and on, and on the Exp. 3 motion scenario with realism on, and compares every recorded output
of every step (readings, pose, modal coordinates, wrench, currents, switching, ...) as bit
patterns. Prints the first difference per scenario, if any; exit status 1 when any differs.
"""
import argparse
import pathlib
import sys

import numpy as np

from dlpm_cosim import experiments, master

CHOICE = {"x_m": 0.0, "y_m": -0.02, "frequency_hz": 226.5, "amplifier": 11}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("a", type=pathlib.Path)
    ap.add_argument("b", type=pathlib.Path)
    ap.add_argument("--duration", type=float, default=0.5)
    a = ap.parse_args()
    scenarios = [("standstill", "exp2", False), ("standstill", "exp2", True), ("motion", "exp3", True)]
    differ = False
    for kind, exp, realism in scenarios:
        pp, cp = experiments.scenario(kind, CHOICE, exp, realism, 0.0, a.duration, motion_start_s=0.05)
        ra = master.run(a.a, a.duration, pp, cp)
        rb = master.run(a.b, a.duration, pp, cp)
        name = f"{kind} {exp} realism {'on' if realism else 'off'}"
        if (ra.error is None) != (rb.error is None) or len(ra.t) != len(rb.t):
            print(f"{name}: runs differ in length or error: {ra.error} / {rb.error}")
            differ = True
            continue
        first = None
        for key in ra.data:
            x, y = np.ascontiguousarray(ra[key]), np.ascontiguousarray(rb[key])
            same = x.shape == y.shape and np.array_equal(x.view(np.uint8), y.view(np.uint8))
            if not same:
                rows = np.nonzero((x != y).reshape(len(x), -1).any(axis=1))[0]
                first = (key, int(rows[0]) if len(rows) else -1)
                break
        n = len(ra.t)
        if first is None:
            print(f"{name}: {n} steps, all {len(ra.data)} recorded outputs bit-identical")
        else:
            differ = True
            print(f"{name}: {first[0]} differs first at step {first[1]} of {n}")
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
