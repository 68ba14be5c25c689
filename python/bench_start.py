"""Start-up cost of the plant and controller FMUs: instantiate → exitInitializationMode in a
fresh process, as every reproduction or sweep worker, fmusim or fmuCheck run and fuzz input
pays it; two builds side by side, alternating, so that both see the same machine.

Usage: python python/bench_start.py DIST_DIR [DIST_DIR_2] [--rounds N]

Each measurement is a new Python process that extracts the FMU (timed apart: that is the
master's work, not the FMU's), loads the library, then times with `time.perf_counter`
instantiate, setupExperiment + enterInitializationMode, and exitInitializationMode, where the
FMU builds its models. Cases: the plant with realism off (the nominal plate and the shipped
tables), the plant with `realism` = true (the typical realism: its own plate and tables, from
the cache directory once they are there), and the controller. Medians over the rounds (the
first round of each build warms the cache directory and the page cache and is left out).
"""
import argparse
import json
import pathlib
import statistics
import subprocess
import sys

CHILD = r"""
import json, shutil, sys, tempfile, time
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
fmu, params = sys.argv[1], json.loads(sys.argv[2])
t0 = time.perf_counter()
d = tempfile.mkdtemp(prefix="bench-start-")
extract(fmu, d)
md = read_model_description(fmu)
t1 = time.perf_counter()
s = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
              instanceName="bench")
s.instantiate()
t2 = time.perf_counter()
s.setupExperiment(startTime=0.0)
vr = {v.name: v.valueReference for v in md.modelVariables}
for k, v in params.items():
    (s.setBoolean if isinstance(v, bool) else s.setReal)([vr[k]], [v])
s.enterInitializationMode()
t3 = time.perf_counter()
s.exitInitializationMode()
t4 = time.perf_counter()
s.terminate(); s.freeInstance()
shutil.rmtree(d, ignore_errors=True)
print(json.dumps({"extract": t1 - t0, "instantiate": t2 - t1, "enter": t3 - t2,
                  "exit": t4 - t3, "start": t4 - t1}))
"""

CASES = [
    ("plant, realism off", "DLPMPlant.fmu", {}),
    ("plant, realism on", "DLPMPlant.fmu", {"realism": True}),
    ("controller", "DLPMController.fmu", {}),
]


def once(dist, fmu, params):
    out = subprocess.run([sys.executable, "-c", CHILD, str(dist / fmu), json.dumps(params)],
                         check=True, capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("dists", nargs="+", type=pathlib.Path, help="folders with the FMUs")
    ap.add_argument("--rounds", type=int, default=7, help="measured rounds per build (default 7)")
    a = ap.parse_args()
    res = {(str(d), c[0]): [] for d in a.dists for c in CASES}
    for r in range(a.rounds + 1):
        for name, fmu, params in CASES:
            for d in a.dists:
                t = once(d, fmu, params)
                if r > 0:
                    res[(str(d), name)].append(t)
        print(f"round {r} of {a.rounds} done", file=sys.stderr, flush=True)
    print(f"{'case':<20} {'build':<40} {'start s':>8} {'(min':>7} {'max)':>6} "
          f"{'instantiate':>11} {'enter':>6} {'exit':>6} {'extract':>8}")
    for name, _, _ in CASES:
        for d in a.dists:
            ts = res[(str(d), name)]
            med = {k: statistics.median(t[k] for t in ts) for k in ts[0]}
            starts = [t["start"] for t in ts]
            print(f"{name:<20} {str(d)[-40:]:<40} {med['start']:8.3f} {min(starts):7.3f} "
                  f"{max(starts):6.3f} {med['instantiate']:11.3f} {med['enter']:6.3f} "
                  f"{med['exit']:6.3f} {med['extract']:8.3f}")


if __name__ == "__main__":
    main()
