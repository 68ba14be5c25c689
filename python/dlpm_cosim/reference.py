"""Reference results beside each FMU (`fmu-plant/reference/`, `fmu-controller/reference/`), as
modelica/Reference-FMUs keeps them: per FMU an input file, the start values, and the outputs
the FMU gives when it is run alone on them; `tests/test_reference_results.py` compares against
them and `cargo xtask reference-results` regenerates them (`python -m dlpm_cosim.reference`).

The scenario is one closed-loop run of the pair (the Python master's Jacobi order): the mode-1
standstill Exp. 3 of the paper on the nominal plant. What each FMU received in it becomes its
input file: the controller's i[1..40], sel[1..40] for the plant, the plant's y[1..9] for the
controller. Each FMU replayed alone on its input file then gives back its closed-loop outputs
bit for bit (checked when generating), so either FMU can be checked, in any FMI tool, without
the other.

The currents go to the plant rounded to 9 significant digits (the precision of the project's
traces, 1e-9 relative) in the closed loop itself: that is what keeps the plant's input file
under 1 MB (40 currents per 100 us), and it leaves the file exactly what the plant saw. The
readings go to the controller unrounded (9 columns: the file stays small at 17 digits).
"""
import json
import pathlib
import sys

import numpy as np

from . import experiments, master

STEP = 1e-4
STOP = 0.1
# The reference outputs at every 10th communication point (1 ms): that keeps each file near
# 100 kB, and a change of a model shows at those points as well as in between.
THIN = 10
CURRENT_DIGITS = 9

PLANT_OUT = (master.indexed("y", 9) + master.indexed("zaux", 25) + master.indexed("q", 6)
             + master.indexed("qf", 9) + ["gap"])
CTRL_OUT = (master.indexed("qhat", 6) + master.indexed("qfhat", 2) + master.indexed("What", 6)
            + master.indexed("Ffpred", 4) + master.indexed("i", 40) + master.indexed("sel", 40))
PLANT_IN = master.indexed("i", 40) + master.indexed("sel", 40)
CTRL_IN = master.indexed("y", 9)

# Absolute tolerance of the comparison per unit of the model descriptions. The FMUs are
# deterministic Rust without fast-math: the dev-profile FMUs of `cargo xtask test` give the
# release ones' outputs bit for bit, and the dev CLI builds the same coupling tables byte for
# byte. What another machine can still change is the last bit of a libm function or of faer's
# SIMD path; `--floors` measures that floor (every input, and the plant's initial position,
# moved by one ulp): at most 3.1e-17 m, 2.7e-15 rad, 1.7e-15 m kg^0.5, 4e-13 N, 2.8e-13 N m,
# 1.4e-14 N/kg^0.5 and, for the currents, 2e-8 A (the coupling tables interpolate in f32: a
# pose one ulp off can round a window weight the other way, ~1e-7 of that coil's coupling for
# a sample). The tolerances sit 2.8 to 4.5 decades above that, the currents' 20 to 50 times (still
# 300 times below the step of a 16-bit ±10 A amplifier); the physical changes `--floors` tries
# exceed them 365 times or more (figures in the folders' README.md).
TOL_BY_UNIT = {
    "m": 1e-12,
    "rad": 1e-11,  # 1 pm over the 0.1 m lever of a mirror
    "m.kg0.5": 1e-12,  # mass-normalised: at most 0.6 pm of deflection under an auxiliary beam
    "A": 1e-6,
    "N": 1e-9,
    "N.m": 1e-9,
    "N/kg0.5": 1e-10,
}


def here(repo, model):
    sub = {"DLPMPlant": "fmu-plant", "DLPMController": "fmu-controller"}[model]
    return pathlib.Path(repo) / sub / "reference"


def quantise(values, digits=CURRENT_DIGITS):
    """The values as the input file writes them, parsed back."""
    return np.array([float(f"{v:.{digits}g}") for v in values])


def scenario(dlpm_bin):
    """(plant, controller) start values: Exp. 3 at standstill for mode 1 (the disturbance at
    the mode's frequency on the amplifier coupling most to it, and the overactuation
    feedforward (13) cancelling it), realism off. `dlpm coupling --modal-choice` picks the
    position, amplifier and frequency, as for `cargo xtask reproduce`."""
    choice = experiments.modal_choice(dlpm_bin)[1]
    plant, ctrl = experiments.scenario("standstill", choice, "exp3", realism=False, settle_s=0.0, capture_s=STOP)
    return plant, ctrl


def _unit_of(md_var, md):
    """Unit of a model variable: its own, else that of its declared type."""
    unit = getattr(md_var, "unit", None)
    if unit:
        return unit
    if md_var.declaredType is not None:
        return md_var.declaredType.unit
    return None


def units(fmu_path, names):
    """Unit per variable name (None for the integers)."""
    from fmpy import read_model_description

    md = read_model_description(str(fmu_path))
    var = {v.name: v for v in md.modelVariables}
    return [None if var[n].type == "Integer" else _unit_of(var[n], md) for n in names]


def tolerances(fmu_path, names):
    """Absolute tolerance per output name (0 for the integers: they must agree exactly)."""
    out = []
    for n, u in zip(names, units(fmu_path, names)):
        if u is not None and u not in TOL_BY_UNIT:
            raise KeyError(f"{n}: no tolerance for unit {u!r}")
        out.append(0.0 if u is None else TOL_BY_UNIT[u])
    return np.array(out)


class _Fmu:
    """An instantiated FMU with value references of the named variables split by type."""

    def __init__(self, fmu_path, name):
        self.u = master.Unit(fmu_path, name)
        self.fmu = self.u.fmu

    def vrs(self, names):
        return [self.u.var[n].valueReference for n in names]

    def is_int(self, name):
        return self.u.var[name].type == "Integer"

    def get(self, names):
        reals = [n for n in names if not self.is_int(n)]
        ints = [n for n in names if self.is_int(n)]
        vals = dict(zip(reals, self.fmu.getReal(self.vrs(reals)))) if reals else {}
        if ints:
            vals.update(zip(ints, self.fmu.getInteger(self.vrs(ints))))
        return [vals[n] for n in names]

    def set(self, names, values):
        reals = [(n, float(v)) for n, v in zip(names, values) if not self.is_int(n)]
        ints = [(n, int(v)) for n, v in zip(names, values) if self.is_int(n)]
        if reals:
            self.fmu.setReal(self.vrs([n for n, _ in reals]), [v for _, v in reals])
        if ints:
            self.fmu.setInteger(self.vrs([n for n, _ in ints]), [v for _, v in ints])

    def start(self, start_values, stop_time):
        self.fmu.setupExperiment(startTime=0.0, stopTime=stop_time)
        self.u.set_parameters(start_values)
        self.fmu.enterInitializationMode()

    def close(self):
        self.u.close()


def closed_loop(dist_dir, plant_start, ctrl_start, stop_time=STOP, step=STEP):
    """The pair in the Python master's order (`master.run`: Jacobi, the controller's first
    readings set in its initialisation), the currents handed over rounded (`quantise`).
    Returns per communication point t_k (k = 0..N, rows) the inputs each FMU was given for
    the step from t_k and its outputs at t_k: dict of arrays plant_in, plant_out, ctrl_in,
    ctrl_out (columns PLANT_IN, PLANT_OUT, CTRL_IN, CTRL_OUT)."""
    dist_dir = pathlib.Path(dist_dir)
    n = int(round(stop_time / step))
    plant = _Fmu(dist_dir / "DLPMPlant.fmu", "plant")
    ctrl = _Fmu(dist_dir / "DLPMController.fmu", "controller")
    rec = {k: np.zeros((n + 1, len(c))) for k, c in
           (("plant_in", PLANT_IN), ("plant_out", PLANT_OUT), ("ctrl_in", CTRL_IN), ("ctrl_out", CTRL_OUT))}
    try:
        plant.start(plant_start, stop_time)
        ctrl.start(ctrl_start, stop_time)
        plant.fmu.exitInitializationMode()
        plant.u.initialized = True
        ctrl.set(CTRL_IN, plant.get(CTRL_IN))
        ctrl.fmu.exitInitializationMode()
        ctrl.u.initialized = True
        i_names, sel_names = PLANT_IN[:40], PLANT_IN[40:]
        for k in range(n + 1):
            t = k * step
            rec["plant_out"][k] = plant.get(PLANT_OUT)
            rec["ctrl_out"][k] = ctrl.get(CTRL_OUT)
            y = plant.get(CTRL_IN)
            i = quantise(ctrl.get(i_names))
            sel = ctrl.get(sel_names)
            rec["ctrl_in"][k] = y
            rec["plant_in"][k, :40] = i
            rec["plant_in"][k, 40:] = sel
            if k == n:
                break
            ctrl.set(CTRL_IN, y)
            plant.set(PLANT_IN, list(i) + list(sel))
            ctrl.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=step)
            plant.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=step)
    finally:
        plant.close()
        ctrl.close()
    return rec


def replay(fmu_path, start_values, in_names, inputs, out_names, stop_time=STOP, step=STEP):
    """One FMU alone on its input table (row k: the inputs for the step from t_k = k·step):
    row 0 is set in initialisation mode too (as fmpy's simulate_fmu does, and as the master
    does for the controller), then before every step. Returns the outputs at every t_k."""
    n = int(round(stop_time / step))
    if len(inputs) != n + 1:
        raise ValueError(f"{fmu_path}: expected {n + 1} input rows, got {len(inputs)}")
    u = _Fmu(fmu_path, pathlib.Path(fmu_path).stem)
    out = np.zeros((n + 1, len(out_names)))
    try:
        u.start(start_values, stop_time)
        u.set(in_names, inputs[0])
        u.fmu.exitInitializationMode()
        u.u.initialized = True
        for k in range(n + 1):
            out[k] = u.get(out_names)
            if k == n:
                break
            u.set(in_names, inputs[k])
            u.fmu.doStep(currentCommunicationPoint=k * step, communicationStepSize=step)
    finally:
        u.close()
    return out


def _fmt(v, integer, digits=None):
    if integer:
        return str(int(v))
    if digits is not None:
        return f"{v:.{digits}g}"
    return repr(float(v))


def write_csv(path, names, times, rows, integer_cols=(), digits=None):
    """Cross-check CSV (first line `time,<names>`, then numbers; what fmpy.util.read_csv and
    the FMI cross-check tools read): times as repr of k·step, so that a tool's communication
    points k·step meet the rows exactly; integers as such; reals shortest round-trip, or
    `digits` significant digits where given (column name -> digits)."""
    digits = digits or {}
    lines = [",".join(["time"] + list(names))]
    for t, row in zip(times, rows):
        lines.append(",".join([repr(float(t))] + [_fmt(v, n in integer_cols, digits.get(n)) for n, v in zip(names, row)]))
    pathlib.Path(path).write_text("\n".join(lines) + "\n")


def read_csv(path):
    """(names, times, values) of a CSV written by `write_csv`."""
    with open(path) as f:
        names = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return names[1:], data[:, 0], data[:, 1:]


def load(repo, model):
    """The committed scenario of `model`: (scenario dict, input names, inputs, output names,
    reference times, reference outputs)."""
    d = here(repo, model)
    sc = json.loads((d / f"{model}_scenario.json").read_text())
    in_names, _, inputs = read_csv(d / sc["input"])
    out_names, t_ref, ref = read_csv(d / sc["reference"])
    return sc, in_names, inputs, out_names, t_ref, ref


def compare(fmu_path, out_names, got, ref, times=None):
    """Per output column: (name, max |got - ref|, tolerance, time of that maximum), and whether
    all are within."""
    tol = tolerances(fmu_path, out_names)
    diff = np.abs(got - ref)
    err = np.max(diff, axis=0)
    at = np.argmax(diff, axis=0)
    t = [None] * len(out_names) if times is None else [float(times[k]) for k in at]
    rows = list(zip(out_names, err, tol, t))
    return rows, bool(np.all(err <= tol))


def _ratio(row):
    e, t = row[1], row[2]
    return e / t if t > 0 else (np.inf if e > 0 else 0.0)


def worst(rows, k=5):
    """The `k` columns closest to their tolerance, as text; when some are beyond it, those
    only, with their count."""
    rel = sorted(rows, key=lambda r: -_ratio(r))
    beyond = [r for r in rel if _ratio(r) > 1]
    pick = beyond[:k] if beyond else rel[:k]

    def one(r):
        at = f" at t = {r[3]:.4g} s" if len(r) > 3 and r[3] is not None and r[1] > 0 else ""
        return f"{r[0]}: {r[1]:.3g} (tol {r[2]:.0e}){at}"

    text = ", ".join(one(r) for r in pick)
    return f"{len(beyond)} of {len(rows)} columns beyond their tolerance: {text}" if beyond else text


def _perturbed_runs(dist_dir, repo, model, start_mod=None, input_mod=None):
    """Max |output - reference| per output of `model` with its start values updated by
    `start_mod` and its input table passed through `input_mod(names, table)`."""
    sc, in_names, inputs, out_names, t_ref, ref = load(repo, model)
    fmu = pathlib.Path(dist_dir) / sc["fmu"]
    sv = dict(sc["start_values"])
    sv.update(start_mod or {})
    table = input_mod(in_names, inputs.copy()) if input_mod else inputs
    got = replay(fmu, sv, in_names, table, out_names, sc["stop_time"], sc["step_size"])
    thin = int(round(sc["reference_interval"] / sc["step_size"]))
    return out_names, np.max(np.abs(got[::thin] - ref), axis=0)


def one_ulp_floor(dist_dir, repo, model, trials=30, seed=5):
    """Largest change per output of `model` over `trials` runs of its scenario with every real
    input moved by one ulp (random direction per value) and, for the plant, its initial
    position too (a last-bit difference inside the plant, as another libm would make)."""
    from fmpy import read_model_description

    fmu = pathlib.Path(dist_dir) / f"{model}.fmu"
    var = {v.name: v for v in read_model_description(str(fmu)).modelVariables}
    start = load(repo, model)[0]["start_values"]
    rng = np.random.default_rng(seed)
    worst_d = None

    def nudge(names, table):
        real = np.array([var[n].type == "Real" for n in names])
        sign = rng.choice([-1.0, 1.0], size=table[:, real].shape)
        table[:, real] = np.nextafter(table[:, real], sign * np.inf)
        return table

    for _ in range(trials):
        sv = {}
        for key in ("x0", "y0", "z0"):
            if key in var:
                v = float(start.get(key, var[key].start))
                if v != 0.0:
                    sv[key] = float(np.nextafter(v, rng.choice([-1.0, 1.0]) * np.inf))
        names, d = _perturbed_runs(dist_dir, repo, model, sv, nudge)
        worst_d = d if worst_d is None else np.maximum(worst_d, d)
    return names, worst_d


def sensitivities(dist_dir, repo, log=print):
    """Prints what the tolerances are set against: per unit, the one-ulp floor of each FMU;
    then, per change, the output furthest beyond its tolerance: changes no physics makes
    (the plant's state a femtometre off, currents off in their 13th digit) and small physical
    ones (a new noise seed, 1 % more damping, 0.1 % more bandwidth, ...)."""
    dist_dir = pathlib.Path(dist_dir)
    for model in ("DLPMPlant", "DLPMController"):
        names, d = one_ulp_floor(dist_dir, repo, model)
        fmu = dist_dir / f"{model}.fmu"
        by_unit = {}
        for u, v in zip(units(fmu, names), d):
            by_unit[u] = max(by_unit.get(u, 0.0), v)
        log(f"{model}, one ulp of every input (and initial position), worst of 30 runs: "
            + ", ".join(f"{u or 'integer'} {v:.2g}" for u, v in by_unit.items()))
    rng = np.random.default_rng(21)

    def currents(scale):
        def f(names, table):
            table[:, :40] *= scale(table[:, :40].shape)
            return table
        return f

    z0 = 0.00780866963139961
    plant_y0 = load(repo, "DLPMPlant")[0]["start_values"]["y0"]
    cases = [
        ("DLPMPlant", "currents x (1 +- 1e-13), every sample", None,
         currents(lambda sh: 1 + 1e-13 * rng.choice([-1.0, 1.0], size=sh))),
        ("DLPMPlant", "initial y 1 fm off", {"y0": plant_y0 + 1e-15}, None),
        ("DLPMPlant", "initial y 1e-13 m off", {"y0": plant_y0 + 1e-13}, None),
        ("DLPMPlant", "noise seed 2", {"seed": 2}, None),
        ("DLPMPlant", "modal damping 0.0101", {"zeta": 0.0101}, None),
        ("DLPMPlant", "initial z 1 nm higher", {"z0": z0 + 1e-9}, None),
        ("DLPMPlant", "currents x (1 + 1e-6)", None, currents(lambda sh: 1 + 1e-6)),
        ("DLPMController", "readings 1e-15 m off, every sample", None,
         lambda n, t: t + 1e-15 * rng.choice([-1.0, 1.0], size=t.shape)),
        ("DLPMController", "readings 1 pm off", None, lambda n, t: t + 1e-12),
        ("DLPMController", "readings with another 0.3 nm of noise", None,
         lambda n, t: t + rng.normal(0.0, 3e-10, t.shape)),
        ("DLPMController", "bandwidth 0.1 % higher", {"bandwidth": 9.5095}, None),
        ("DLPMController", "disturbance 0.1 % larger", {"dist_amp": 0.3003}, None),
    ]
    # the same last-bit difference in closed loop, where it is fed back
    plant_sc, ctrl_sc = load(repo, "DLPMPlant")[0], load(repo, "DLPMController")[0]
    sv = dict(plant_sc["start_values"], y0=float(np.nextafter(plant_y0, 0.0)))
    rec = closed_loop(dist_dir, sv, ctrl_sc["start_values"], plant_sc["stop_time"], plant_sc["step_size"])
    for model, key in (("DLPMPlant", "plant"), ("DLPMController", "ctrl")):
        _, _, _, names, _, ref = load(repo, model)
        rows, _ = compare(dist_dir / f"{model}.fmu", names, rec[f"{key}_out"][::THIN], ref)
        n, e, t, _ = max(rows, key=_ratio)
        log(f"{model} in closed loop, initial y one ulp off: furthest {n} {e:.2g} = {e / t:.3g} x its tolerance")
    for model, label, sv, im in cases:
        names, d = _perturbed_runs(dist_dir, repo, model, sv, im)
        rows = list(zip(names, d, tolerances(dist_dir / f"{model}.fmu", names)))
        n, e, t = max(rows, key=_ratio)
        by_unit = {}
        for u, v in zip(units(dist_dir / f"{model}.fmu", names), d):
            by_unit[u] = max(by_unit.get(u, 0.0), v)
        log(f"{model}, {label}: furthest {n} {e:.2g} = {e / t:.3g} x its tolerance; per unit "
            + ", ".join(f"{u or 'integer'} {v:.2g}" for u, v in by_unit.items()))


def generate(dist_dir, dlpm_bin, repo, log=print):
    """Runs the closed loop, writes both folders' files, and checks that each FMU alone on its
    input file gives back its closed-loop outputs bit for bit."""
    dist_dir = pathlib.Path(dist_dir)
    plant_start, ctrl_start = scenario(dlpm_bin)
    log(f"scenario: plant {plant_start}, controller {ctrl_start}")
    rec = closed_loop(dist_dir, plant_start, ctrl_start)
    n = int(round(STOP / STEP))
    times = np.arange(n + 1) * STEP
    thin = slice(0, n + 1, THIN)
    specs = [
        ("DLPMPlant", plant_start, PLANT_IN, rec["plant_in"], PLANT_OUT, rec["plant_out"],
         {nm: CURRENT_DIGITS for nm in PLANT_IN[:40]}),
        ("DLPMController", ctrl_start, CTRL_IN, rec["ctrl_in"], CTRL_OUT, rec["ctrl_out"], {}),
    ]
    for model, start, in_names, inputs, out_names, outputs, digits in specs:
        d = here(repo, model)
        d.mkdir(parents=True, exist_ok=True)
        ints = [nm for nm in in_names + out_names if nm.startswith("sel[")]
        write_csv(d / f"{model}_in.csv", in_names, times, inputs, ints, digits)
        write_csv(d / f"{model}_ref.csv", out_names, times[thin], outputs[thin], ints)
        sc = {
            "fmu": f"{model}.fmu",
            "fmi_type": "CoSimulation",
            "start_time": 0.0,
            "stop_time": STOP,
            "step_size": STEP,
            "reference_interval": STEP * THIN,
            "start_values": start,
            "input": f"{model}_in.csv",
            "reference": f"{model}_ref.csv",
            "generated_by": "cargo xtask reference-results (python -m dlpm_cosim.reference), release FMUs",
        }
        (d / f"{model}_scenario.json").write_text(json.dumps(sc, indent=2) + "\n")
        # the files as written, replayed alone
        sc2, in_n, inp, out_n, t_ref, ref = load(repo, model)
        if not np.array_equal(inp, inputs):
            raise AssertionError(f"{model}: the input file does not parse back to what the closed loop gave it")
        got = replay(dist_dir / sc2["fmu"], sc2["start_values"], in_n, inp, out_n, sc2["stop_time"], sc2["step_size"])
        if not np.array_equal(got, outputs):
            diff = np.max(np.abs(got - outputs), axis=0)
            raise AssertionError(f"{model}: alone on its input file it does not reproduce the closed loop: "
                                 f"max differences {dict(zip(out_n, diff))}")
        if not np.array_equal(got[thin], ref):
            raise AssertionError(f"{model}: the reference file does not parse back to the replay")
        sizes = ", ".join(f"{p.name} {p.stat().st_size / 1e3:.1f} kB" for p in sorted(d.glob(f"{model}_*")))
        log(f"{model}: alone on its input file = the closed loop, bit for bit; wrote {sizes}")
    # the rounding of the currents against the project's master (full-precision hand-over)
    r = master.run(dist_dir, STOP, plant_params=plant_start, controller_params=ctrl_start, keep=False)
    if r.error is not None:
        raise AssertionError(f"master.run: {r.error}")
    dy = np.max(np.abs(r["y"] - rec["plant_out"][:, :9]))
    dz = np.max(np.abs(r["zaux"] - rec["plant_out"][:, 9:34]))
    log(f"the 9-digit hand-over of the currents against master.run: max |dy| {dy:.3g} m, max |dzaux| {dz:.3g} m")


def main(argv=None):
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("dist", help="folder with DLPMPlant.fmu and DLPMController.fmu")
    ap.add_argument("dlpm_bin", nargs="?", help="the dlpm CLI (for the modal choice); not needed with --floors")
    ap.add_argument("repo", nargs="?", default=str(pathlib.Path(__file__).resolve().parents[2]))
    ap.add_argument("--floors", action="store_true",
                    help="instead of generating: what the tolerances are set against (floating-point floor, "
                         "smallest changes caught)")
    ap.add_argument("--compare", metavar="DIST2",
                    help="instead of generating: replay both scenarios on DIST and on DIST2 and print the differences")
    a = ap.parse_args(argv)
    if a.floors:
        sensitivities(a.dist, a.repo)
        return 0
    if a.compare:
        for model in ("DLPMPlant", "DLPMController"):
            sc, in_names, inputs, out_names, _, _ = load(a.repo, model)
            g = [replay(pathlib.Path(dd) / sc["fmu"], sc["start_values"], in_names, inputs, out_names,
                        sc["stop_time"], sc["step_size"]) for dd in (a.dist, a.compare)]
            rows, _ = compare(pathlib.Path(a.dist) / sc["fmu"], out_names, g[1], g[0])
            print(f"{model}: bit-identical: {np.array_equal(g[0], g[1])}; worst: {worst(rows)}")
        return 0
    if not a.dlpm_bin:
        ap.error("dlpm_bin is needed to generate")
    generate(a.dist, a.dlpm_bin, a.repo)
    return 0


if __name__ == "__main__":
    sys.exit(main())
