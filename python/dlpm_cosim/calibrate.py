"""Calibrates the plant's uncertain magnitudes on the paper's Table II (standstill) only.

`dlpm-cosim calibrate [options]`, `cargo xtask calibrate [options]` or `python -m
dlpm_cosim.calibrate`. The same experiments as `reproduce` (Exp. 1-3 of modes 1 and 2 at
standstill, the disturbance at the controller model's frequency, docs/design.md section 6) run
through the FMUs for each trial of a few scalars (`PARAMETERS`, each inside the physical range
stated beside it); a bounded least-squares fit (scipy's trust-region reflective) on
log(e_l2 / paper) of the six Table II entries sets them. It writes `calibration.json`: the
values, their ranges and evidence, the targets used (Table II only: Table III stays a
prediction), the residuals, every trial, and the plant `config` that `reproduce --realism
calibrated` and the plant FMU's `config` parameter read.
"""
import argparse
import json
import math
import pathlib
import sys
import time

import numpy as np

from . import analysis, artefacts, experiments

# The calibration the package ships (what `reproduce --realism calibrated` reads by default).
SHIPPED = pathlib.Path(__file__).with_name("calibration.json")


class Parameter:
    """One fitted scalar: its plant `config` key (dotted), its physical range and why."""

    def __init__(self, name, key, low, high, start, unit, evidence):
        self.name, self.key, self.low, self.high, self.start = name, key, low, high, start
        self.unit, self.evidence = unit, evidence

    # the fit works on log(value) (every range is of one sign and spans a factor): the
    # finite-difference steps are then relative, as the physics' sensitivities are
    def to_x(self, v):
        return math.log(v)

    def from_x(self, x):
        return min(max(math.exp(x), self.low), self.high)

    def config_value(self, v):
        """What the plant's config key gets for the value `v`."""
        return float(v)


class BondRatio(Parameter):
    """The magnet layer's stiffness at one edge of the planform over the opposite edge, r: the
    plate's key is the gradient g = (r - 1) / (r + 1) (stiffness 1 + g·η, η in [-1, 1]), whose
    sign the log scale of r keeps apart."""

    def config_value(self, v):
        return (float(v) - 1.0) / (float(v) + 1.0)


PARAMETERS = (
    Parameter("modulus_factor", "realism.modulus_factor", 0.70, 1.05, 0.84, "1",
              "the FE model's stiffness error: Table I is the ANSYS model's, and the paper identifies no "
              "frequency on the rig; a bonded magnet array's FE stiffness is uncertain by 10-30 % "
              "(docs/plate.md: the updating had to bring the model's twist mode from 367.5 to 226.5 Hz)"),
    Parameter("magnet_shear_factor", "realism.magnet_shear_factor", 0.05, 1.0, 0.2, "1",
              "the 281 blocks are glued to each other and to the carrier; the joints carry in-plane shear "
              "(the twisting curvature's membrane strain) worse than the smeared layer: it lowers the twist "
              "mode (mode 1) most and changes its shape (Table I's f2/f1 = 2.41 against the model's 1.43). "
              "1 is the model's layer (25 % of solid NdFeB, G = 16 GPa); the lower bound 0.05 (0.8 GPa) is "
              "an epoxy joint's own shear modulus (about 1 GPa): the glue alone carrying the shear"),
    Parameter("noise_rms_m", "sensors.noise_rms_m", 0.03e-9, 2.0e-9, 0.5e-9, "m",
              "white noise per interferometer sample. The two Exp. 1 floors of Table II (0.07 and 0.82 nm, "
              "runs of identical settings but for the position) bound it from both sides: the model's floor "
              "is 0.47x the noise per sample (0.15 nm gives 0.071 nm), so 0.15-1.7 nm; heterodyne "
              "interferometers in air resolve 0.1-1 nm at 10 kHz"),
    BondRatio("magnet_bond_ratio_y", "realism.magnet_bond_gradient[1]", 0.25, 4.0, 2.333, "1",
              "the glue joints' stiffness is not uniform over the 325 x 350 mm array (joint thickness and "
              "cure vary across a bonded plate): the magnet layer's stiffness at the +y edge over the -y "
              "edge, varying linearly between. It moves modes 1, 2 and 4 by < 0.6 % and mode 3 by 2.5 % (the "
              "gradient averages out) and changes the shapes, mode 2's most, which the controller's model keeps uniform. "
              "0.25-4: joints up to twice as thick, or half as cured, on one side as on the other, each way. "
              "Along y, not x: with the calibrated values otherwise, r = 2.33 along x gave mode 2's Exp. 3 "
              "4.58 nm, along y 6.99 nm (uniform 4.23)"),
)

# Table II of the paper: the fit's only targets (mode, experiment) -> e_l2 [nm].
TARGETS = {(m, f"exp{k}"): experiments.PAPER["standstill"][f"mode{m}"][k - 1] for m in (1, 2) for k in (1, 2, 3)}


def _set(d, dotted, value):
    """d[a][b]... = value for the key "a.b..."; a last part "name[i]" sets entry i of a list of
    zeros (the plant's two-entry keys such as `magnet_bond_gradient`)."""
    *path, last = dotted.split(".")
    for p in path:
        d = d.setdefault(p, {})
    name, _, index = last.partition("[")
    if index:
        i = int(index.rstrip("]"))
        entries = d.setdefault(name, [0.0] * (i + 1))
        entries[i] = value
    else:
        d[last] = value


def plant_config(values):
    """The plant `config` (dict) of the fitted `values` (name -> value)."""
    cfg = {}
    for p in PARAMETERS:
        if p.name in values:
            _set(cfg, p.key, p.config_value(values[p.name]))
    return cfg


def table2(values, dist_dir, dlpm_bin, work_dir, workers=2, settle_s=2.5, capture_s=6.0):
    """Exp. 1-3 of modes 1 and 2 at standstill (`experiments.run_all`, the model's frequency) with
    the plant `config` of `values`: {(mode, exp): e_l2 nm}; RuntimeError naming a failed run."""
    work_dir = pathlib.Path(work_dir)
    work_dir.mkdir(parents=True, exist_ok=True)
    cfg_path = work_dir / "plant_config.json"
    cfg_path.write_text(json.dumps(plant_config(values), indent=2))
    _, results = experiments.run_all(dist_dir, dlpm_bin, work_dir, realism=str(cfg_path), settle_s=settle_s,
                                     capture_s=capture_s, workers=workers, kinds=("standstill",), modes=(1, 2),
                                     exps=("exp1", "exp2", "exp3"), learn_trials=0, traces=False, identify=False,
                                     progress=lambda line: None)
    out = {}
    for (m, e) in TARGETS:
        r = results[f"standstill_mode{m}_{e}"]
        if r["error"]:
            raise RuntimeError(f"standstill mode {m} {e}: {r['error']}")
        out[(m, e)] = r["e_l2_nm"]
    return out


def parser(prog="python -m dlpm_cosim.calibrate"):
    ap = argparse.ArgumentParser(prog=prog, description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="out/calibration", help="work folder and calibration.json (default %(default)s)")
    ap.add_argument("--max-trials", type=int, default=40,
                    help="at most this many evaluations of Table II (default %(default)s; each ~20-40 s on 2 cores)")
    ap.add_argument("--workers", type=int, default=2, help="worker processes of each evaluation (default %(default)s)")
    ap.add_argument("--capture", type=float, default=6.0, help="recorded seconds per run (default %(default)g, the paper's)")
    ap.add_argument("--settle", type=float, default=2.5, help="seconds before recording (default %(default)g)")
    ap.add_argument("--start", action="append", default=[], metavar="NAME=VALUE",
                    help=f"a start value, repeatable (default: {', '.join(f'{p.name}={p.start:g}' for p in PARAMETERS)})")
    ap.add_argument("--eval", action="store_true", help="evaluate the start values once, no fit")
    ap.add_argument("--finish", action="store_true",
                    help="write calibration.json from the trials of a fit stopped early (OUT/trials.json), no runs")
    ap.add_argument("--dist", default=None, help=argparse.SUPPRESS)
    ap.add_argument("--dlpm", default=None, help=argparse.SUPPRESS)
    return ap


def _format(values):
    return ", ".join(f"{p.name} {values[p.name]:.4g}" for p in PARAMETERS)


def _row(e):
    return "  ".join(f"mode {m}: {e[(m, 'exp1')]:.3f} / {e[(m, 'exp2')]:.2f} / {e[(m, 'exp3')]:.2f} nm, "
                     f"{analysis.relative_reduction_pct(e[(m, 'exp1')], e[(m, 'exp2')], e[(m, 'exp3')]):.1f} %" for m in (1, 2))


def main(argv=None, prog=None):
    from scipy.optimize import least_squares

    a = (parser(prog) if prog else parser()).parse_args(argv)
    found = artefacts.tools(a, "calibrate")
    if found is None:
        return 2
    dist, dlpm_bin = found
    start = {p.name: p.start for p in PARAMETERS}
    for kv in a.start:
        k, _, v = kv.partition("=")
        if k not in start:
            print(f"calibrate: error: --start {kv}: expected one of {list(start)}", file=sys.stderr)
            return 2
        start[k] = float(v)
    out = pathlib.Path(a.out)
    print(f"targets (Table II only, e_l2 nm): {', '.join(f'mode {m} {e} {v}' for (m, e), v in TARGETS.items())}")
    print("fitted: " + "; ".join(f"{p.name} in [{p.low:g}, {p.high:g}] {p.unit}" for p in PARAMETERS))
    trials = []
    t0 = time.perf_counter()

    def evaluate(x):
        values = {p.name: p.from_x(xi) for p, xi in zip(PARAMETERS, x)}
        t1 = time.perf_counter()
        e = table2(values, dist, dlpm_bin, out / "work", a.workers, a.settle, a.capture)
        res = np.array([math.log(e[k] / v) for k, v in TARGETS.items()])
        trials.append({"values": values, "e_l2_nm": {f"mode{m}_{x}": v for (m, x), v in e.items()},
                       "cost": float(0.5 * res @ res)})
        print(f"trial {len(trials)}: {_format(values)} -> {_row(e)}; cost {trials[-1]['cost']:.4f} "
              f"({time.perf_counter() - t1:.0f} s, at {time.perf_counter() - t0:.0f} s)", flush=True)
        # every trial on disk at once: a fit stopped early keeps what it learned
        (out / "trials.json").write_text(json.dumps(trials, indent=2))
        return res

    x0 = np.array([p.to_x(start[p.name]) for p in PARAMETERS])
    if a.eval:
        evaluate(x0)
        return 0
    settings = {"settle_s": a.settle, "capture_s": a.capture, "drive": "model", "seed": 1}
    if a.finish:
        trials = json.loads((out / "trials.json").read_text())
        optimizer = {"message": f"stopped after {len(trials)} trials; the best of them (`--finish`)"}
    else:
        lo = np.array([p.to_x(p.low) for p in PARAMETERS])
        hi = np.array([p.to_x(p.high) for p in PARAMETERS])
        # ftol 1e-3: a relative change of the cost below 0.1 % is not worth another minute of runs
        fit = least_squares(evaluate, np.clip(x0, lo, hi), bounds=(lo, hi), diff_step=0.03, x_scale=1.0,
                            max_nfev=a.max_trials, method="trf", ftol=1e-3, xtol=1e-3)
        optimizer = {"status": int(fit.status), "message": fit.message}
    path = write_report(out, trials, start, settings, optimizer)
    best = min(trials, key=lambda t: t["cost"])
    print(f"fitted: {_format(best['values'])} (cost {best['cost']:.4f}, {len(trials)} trials, {optimizer['message']})")
    print(f"wrote {path}; `reproduce --realism calibrated --calibration {path}` uses it "
          f"(the package's own: {SHIPPED})")
    return 0


def write_report(out, trials, start, settings, optimizer):
    """OUT/calibration.json of a fit's `trials`: the best trial's values are the fitted ones."""
    best = min(trials, key=lambda t: t["cost"])
    values = best["values"]
    report = {
        "fitted": values,
        "parameters": {p.name: {"config_key": p.key, "range": [p.low, p.high], "unit": p.unit,
                                "start": start[p.name], "evidence": p.evidence} for p in PARAMETERS},
        "targets": {"source": "Table II of the paper (standstill) only; Table III is predicted, never fitted",
                    "e_l2_nm": {f"mode{m}_{e}": v for (m, e), v in TARGETS.items()}},
        "objective": "least squares on log(e_l2 model / e_l2 paper), scipy.optimize.least_squares (trf, bounds)",
        "e_l2_nm": best["e_l2_nm"],
        "residuals_log": {f"mode{m}_{e}": math.log(best["e_l2_nm"][f"mode{m}_{e}"] / v) for (m, e), v in TARGETS.items()},
        "cost": best["cost"],
        "optimizer": dict(optimizer, evaluations=len(trials)),
        "settings": settings,
        "trials": trials,
        "plant_config": plant_config(values),
    }
    out.mkdir(parents=True, exist_ok=True)
    path = out / "calibration.json"
    path.write_text(json.dumps(report, indent=2))
    return path


if __name__ == "__main__":
    sys.exit(main())
