"""A plain Python co-simulation master for DLPMPlant + DLPMController on fmpy's FMU2Slave.

    from dlpm_cosim import master
    r = master.run("dist", 0.3, plant_params={"y0": -0.02}, controller_params={"y_ref": -0.02})
    r["q"][-1], r["gap"][-1]          # the true pose (m, rad) and air gap (m) at 0.3 s

Connections (docs/design.md section 5): plant y[1..9] -> controller y[1..9]; controller i[1..40] ->
plant i[1..40]; controller sel[1..40] -> plant sel[1..40]; and, when both FMUs have it and
`offset_reading` is on (the default), plant offset_meas[1..6] -> controller offset_meas[1..6]
(the eddy-current reading of the metrology offset, which the controller commutates with). Any pair of FMUs with these
variables runs (`run(plant=..., controller=...)`, e.g. a controller of your own: docs/guide.md,
"Your own controller"); of the other recorded variables (RECORDED) a run keeps those the FMUs
have.

Communication order (Jacobi): at every communication point t_k the master reads both FMUs'
outputs, hands each the other's, then steps both over [t_k, t_k + h]. The controller's outputs
at t_k were computed from y(t_{k-1}) during its previous step, so the currents the plant holds
over [t_k, t_{k+1}] are based on the measurement one sample old: exactly one sample of delay,
the computational delay of a real-time controller (docs/design.md section 3.7), independent of the
step order.

Compiled loop. When its library is there (crate master-loop, `libmaster_loop.so`: in the
wheel, or a checkout's target/; `artefacts.master_loop_library`) `run` makes the calls of each
step below from compiled code (`dlpm_master_steps`, in chunks of 1000 steps, the trace and the
progress between chunks): the same calls with the same arguments in the same order, so the same
table and trace bit for bit (tests/test_master_loop.py), without the interpreter and ctypes
between the calls: 34.0-34.3 against 40.9-42.8 us of CPU per step, the two alternating
(`python python/bench_master.py dist --steps 20000`, 2026-12-17, idle AMD EPYC VM);
`run(..., compiled=False)` forces the Python loop.

Speed. CPU time per 10 kHz step (`python python/bench_master.py dist`, machine shared,
load 4-7): the FMUs' doSteps cost 25-35 us (controller) + 42-65 us (plant). The
master that came before this one added ~57 us (8 gets and 4 sets, each through a Python
wrapper, and the copies into the table) and, above all, its CSV trace: np.savetxt (%.9g, 103
columns) ~60 us and gzip at the default level 9 ~330-430 us per row. Now:
- 8 foreign calls per step and nothing else, 11-20 us (about 1-1.5 us of ctypes overhead
  per call, the floor without a compiled extension): ONE fmi2GetReal per FMU for all its recorded
  and exchanged reals (value references concatenated in table-column order) written straight
  into row k of the result table; the controller's sel into a fixed buffer; the three sets read
  from that same row (no copies); the two doSteps. The C prototypes take plain addresses
  (argtypes/restype set once, no fmpy wrapper); the statuses are checked by one integer compare
  of their OR (any code >= 2 takes the slow path that names the call; Discard alone goes on,
  Error/Fatal raise FmuError).
- the CSV trace: `csvfast.format_rows` (6-8.5 us per 63-column row against ~35 for savetxt)
  and gzip level 1 by ISA-L (`isal.igzip`, pinned in tests/requirements.txt: standard gzip
  files that Python's gzip, zcat and pandas read; 3.1 us per 920-byte row against 10.5 for
  zlib level 1 on the same rows, ratio 5.2 against 5.6); by default without the
  40 currents `i` (63 columns instead of 103; `csv_columns` adds them) and, with `csv_from`
  (the experiments give the settling time), only the rows from there on: the settling rows stay
  in memory. A thread for the compression would not help: `cargo xtask reproduce` already
  keeps both cores busy with two runs.
- set-up: extracting an FMU happens once per process (the folder is reused while the .fmu file
  is unchanged), and the previous run's pair of instances is freed only once the next pair is
  initialised, so the libraries stay loaded and the coupling tables the FMUs share between
  instances of a process are not read again: 0.7-1.2 s of CPU for the first pair of a
  process, 0.43 s for the next ones (the plant's own set-up, partly on its threads).
  `run(..., keep=False)` frees everything at the end of the run instead.
So a reproduce run (85 000 steps, 60 000 of them written) costs ~11 s of CPU, of which the FMUs
~8.5 s, the master ~1.7 s, the trace ~1.6 s (it was ~45 s).

No data lost: `TraceWriter` appends rows to a CSV file as the run goes (in blocks of
`flush_every` rows); a run stopped by an FMU error (or an exception in the master) keeps every
row up to the error — including the settling rows that were only in memory, when it stopped
before any later row was written — and ends the file with a comment line saying when and why it
stopped; a complete run ends with `# complete: N rows, t = a .. b s`.
"""
import atexit
import ctypes
import gc
import io
import os
import pathlib
import shutil
import tempfile
import time

import numpy as np
from isal import igzip
from fmpy import extract, read_model_description
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2Integer,
    fmi2Real,
    fmi2ValueReference,
)
from fmpy.fmi1 import FMICallException

from . import artefacts
from .csvfast import format_rows

STATUS = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"]

# Raw C prototypes: addresses in, status out (no fmpy wrapper, no ctypes pointer objects).
_GET_SET = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t, ctypes.c_void_p)
_DO_STEP = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int)


def indexed(base, n):
    return [f"{base}[{k}]" for k in range(1, n + 1)]


class FmuError(RuntimeError):
    """An FMI call returned Error or Fatal; `time` is the communication point."""

    def __init__(self, which, function, status, time_s, messages):
        last = messages[-1][2] if messages else ""
        super().__init__(f"{which}: {function} returned {STATUS[status]} at t = {time_s:.6g} s: {last}")
        self.which = which
        self.time = time_s
        self.messages = messages


# fmu path -> ((size, mtime_ns), folder): extracted once per process
_EXTRACTED = {}
# fmu path -> ((size, mtime_ns), ModelDescription): parsed once per process (a run after
# another at a few ms apiece: fmpy reads it from the zip and checks it against the schema)
_DESCRIBED = {}
# the last run's units (kept loaded until the next run's are initialised; see the docstring)
_WARM = []


def _file_key(fmu_path):
    p = pathlib.Path(fmu_path).resolve()
    st = p.stat()
    return p, (st.st_size, st.st_mtime_ns)


def model_description(fmu_path):
    """fmpy's ModelDescription of `fmu_path`, read once per process and version of the file
    (shared: read it, do not change it)."""
    p, key = _file_key(fmu_path)
    hit = _DESCRIBED.get(p)
    if hit and hit[0] == key:
        return hit[1]
    md = read_model_description(str(p))
    _DESCRIBED[p] = (key, md)
    return md


def _extracted(fmu_path):
    p, key = _file_key(fmu_path)
    hit = _EXTRACTED.get(p)
    if hit and hit[0] == key and os.path.isdir(hit[1]):
        return hit[1]
    d = tempfile.mkdtemp(prefix=f"{p.stem}-")
    extract(str(p), d)
    # a folder of an older version stays until exit: a live instance may still use its library
    _EXTRACTED[p] = (key, d)
    return d


def _release_warm():
    while _WARM:
        _WARM.pop().close()


@atexit.register
def _cleanup():
    _release_warm()
    for _, d in _EXTRACTED.values():
        shutil.rmtree(d, ignore_errors=True)
    _EXTRACTED.clear()


class Unit:
    """One instantiated FMU (from the process's extracted copy) with a recording logger."""

    def __init__(self, fmu_path, name, echo=None, md=None):
        self.name = name
        self.dir = _extracted(fmu_path)
        self.md = md or model_description(fmu_path)
        self.var = {v.name: v for v in self.md.modelVariables}
        self.messages = []
        self.echo = echo

        def log(env, inst, status, category, message):
            text = message.decode("utf-8", "replace").replace("%%", "%")
            self.messages.append((status, category.decode(), text))
            if self.echo is not None and status >= 1:
                self.echo(f"[{name}] {STATUS[status]}: {text}")

        self._logger = fmi2CallbackLoggerTYPE(log)
        cb = fmi2CallbackFunctions()
        cb.logger = self._logger
        self._callbacks = cb
        self.fmu = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self.dir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.fmu.instantiate(callbacks=cb)
        self.c = self.fmu.component
        self.dll = self.fmu.dll
        self._closed = False
        self.initialized = False  # True after fmi2ExitInitializationMode

    def raw(self, function, proto=_GET_SET):
        """The FMI function `function` of this library as a C prototype taking addresses."""
        return proto(ctypes.cast(getattr(self.dll, function), ctypes.c_void_p).value)

    def vrs(self, names):
        missing = [n for n in names if n not in self.var]
        if missing:
            raise KeyError(f"{self.name}: no variables {missing}")
        return (fmi2ValueReference * len(names))(*[self.var[n].valueReference for n in names])

    def set_parameters(self, params):
        for name, value in params.items():
            if name not in self.var:
                raise KeyError(f"{self.name}: no parameter {name!r}")
            v = self.var[name]
            vr = [v.valueReference]
            if v.type == "Real":
                self.fmu.setReal(vr, [float(value)])
            elif v.type == "Integer":
                self.fmu.setInteger(vr, [int(value)])
            elif v.type == "Boolean":
                self.fmu.setBoolean(vr, [bool(value)])
            else:
                self.fmu.setString(vr, [str(value)])

    def check(self, function, status, t):
        if status >= 3:
            raise FmuError(self.name, function, status, t, self.messages)

    def close(self):
        if self._closed:
            return
        self._closed = True
        if self.initialized:  # fmi2Terminate is allowed only after initialisation
            try:
                self.fmu.terminate()
            except Exception:
                pass
        try:
            self.fmu.freeInstance()
        except Exception:
            pass


class Block:
    """A batch of variables of one type: value references and a value buffer, both ctypes,
    viewed as a numpy array (for the set-up exchanges; the loop of `run` uses addresses)."""

    def __init__(self, unit, names, kind):
        self.unit, self.n = unit, len(names)
        self.vr = unit.vrs(names)
        self.kind = kind
        ctype = fmi2Real if kind == "Real" else fmi2Integer
        self.buf = (ctype * self.n)()
        self.array = np.ctypeslib.as_array(self.buf)
        self.get_fn = getattr(unit.dll, f"fmi2Get{kind}")
        self.set_fn = getattr(unit.dll, f"fmi2Set{kind}")

    def get(self, t):
        self.unit.check(f"fmi2Get{self.kind}", self.get_fn(self.unit.c, self.vr, self.n, self.buf), t)
        return self.array

    def set_from(self, other, t):
        ctypes.memmove(self.buf, other.buf, ctypes.sizeof(self.buf))
        self.unit.check(f"fmi2Set{self.kind}", self.set_fn(self.unit.c, self.vr, self.n, self.buf), t)


# What a run records, per communication point: (name in the result, FMU, variables). The
# plant's entries come first, then the controller's: each FMU's are one contiguous run of
# table columns, read by one fmi2GetReal. The exchanged ones (plant y, controller i) every pair
# has; the others only when the FMU has all of that entry's variables as Real outputs.
RECORDED = [
    ("y", "plant", indexed("y", 9)),
    ("zaux", "plant", indexed("zaux", 25)),
    ("q", "plant", indexed("q", 6)),
    ("qf", "plant", indexed("qf", 9)),
    ("gap", "plant", ["gap"]),
    ("offset_meas", "plant", indexed("offset_meas", 6)),
    ("qm", "plant", indexed("qm", 6)),
    ("W", "plant", indexed("W", 6)),
    ("qhat", "controller", indexed("qhat", 6)),
    ("r", "controller", indexed("r", 6)),
    ("qfhat", "controller", indexed("qfhat", 3)),
    ("Wpred", "controller", indexed("Wpred", 6)),
    ("i", "controller", indexed("i", 40)),
]
# What the CSV trace holds by default (the currents only when asked: 40 of the 124 columns; the estimated modes, the
# offset reading, qm and the wrenches neither).
CSV_DEFAULT = ("y", "zaux", "q", "qf", "gap", "qhat", "r")


# The contract a pair must keep (docs/design.md section 5): per FMU, variable base name ->
# (count, causality, type). A controller of your own needs exactly the controller's part.
CONTRACT = {
    "plant": {"y": (9, "output", "Real"), "i": (40, "input", "Real"), "sel": (40, "input", "Integer")},
    "controller": {"y": (9, "input", "Real"), "i": (40, "output", "Real"), "sel": (40, "output", "Integer")},
}


def check_contract(which, variables, path=""):
    """Raises ValueError listing every variable of CONTRACT[which] that `variables` (name ->
    fmpy ModelVariable) lacks or has with another causality or type."""
    wrong = []
    for base, (n, causality, typ) in CONTRACT[which].items():
        for name in indexed(base, n):
            v = variables.get(name)
            if v is None:
                wrong.append(f"{name} missing")
            elif v.causality != causality or v.type != typ:
                wrong.append(f"{name} is {v.causality} {v.type}, expected {causality} {typ}")
    if wrong:
        shown = "; ".join(wrong[:6]) + (f"; and {len(wrong) - 6} more" if len(wrong) > 6 else "")
        raise ValueError(f"{which} {path}: not the DLPM {which} interface (the user guide, `dlpm-cosim docs`: \"The interface contract\"): {shown}")


# The parameters of our controller (DLPMController.fmu), name -> start value. A controller of
# your own need not have any of them: `run` sets each only when the controller declares it
# (`adapt_controller_params`); what an experiment needs of them is supplied by the master (the
# disturbance) or refused (NEEDED). tests/test_own_controller.py keeps this list and
# modelDescription/DLPMController.xml the same.
OWN_CONTROLLER_PARAMETERS = {
    "commutation": 2, "nf_ctrl": 4, "ff_oa": False, "dist_amp": 0.0, "dist_freq": 0.0, "dist_coil": 0,
    "bandwidth": 9.5, "x_ref": 0.0, "y_ref": 0.0, "z_ref": 0.007958543220431205, "traj_dx": 0.0,
    "v_max": 0.05, "a_max": 1.0, "j_max": 40.0, "s_max": 4000.0, "t_move": 0.5, "config": "",
    "switch_hysteresis": 0.0005, "nf_est": 2, "modal_damping": 0.0, "offset_filter": 10.0, "comm_delay": 1,
    "amplifier_bandwidth": 0.0,
}
# Of those, what changes the experiment itself when given a value other than its start value:
# a controller that lacks one cannot run that experiment, and the master cannot stand in for it.
NEEDED = {
    "ff_oa": "the overactuation feedforward of the disturbance (eq. (13), Exp. 3)",
    "commutation": "the choice of commutation (commutation=1: the rigid-body baseline)",
    "modal_damping": "modal damping by feedback of the estimated modes (Exp. 4)",
    "traj_dx": "the move along x (the motion experiments)",
    "config": "a config file (e.g. the learned feedforward of the motion runs)",
}
# The disturbance generator (i_d = dist_amp sin(2 pi dist_freq t) on amplifier dist_coil, Exp. 2
# and 3): when the controller lacks it, the master adds i_d to the current the plant receives.
DISTURBANCE = ("dist_amp", "dist_freq", "dist_coil")


class Adapted:
    """What `run` makes of `controller_params` for a given controller (`adapt_controller_params`):
    `params` the ones it declares (set), `skipped` our controller's parameters it lacks (not set),
    `disturbance` (amplitude A, frequency Hz, amplifier 1..40) when the master supplies the
    disturbance generator, else None; `refused` {name: what it is} of NEEDED it lacks."""

    def __init__(self, params, skipped, disturbance, refused):
        self.params, self.skipped, self.disturbance, self.refused = params, skipped, disturbance, refused


def adapt_controller_params(variables, params):
    """Splits `params` (name -> value) for a controller with `variables` (name -> fmpy
    ModelVariable): an `Adapted`. Names that are neither the controller's nor ours stay in
    `params` (`run` reports them as unknown)."""
    kept, skipped, refused = {}, [], {}
    for name, value in params.items():
        if name in variables or name not in OWN_CONTROLLER_PARAMETERS:
            kept[name] = value
        elif name in NEEDED and value != OWN_CONTROLLER_PARAMETERS[name]:
            refused[name] = f"{name}={value!r}: {NEEDED[name]}"
        else:
            skipped.append(name)
    disturbance = None
    amp = float(params.get("dist_amp", 0.0))
    if amp != 0.0 and "dist_amp" not in variables:
        coil = int(params.get("dist_coil", 0))
        if not 1 <= coil <= 40:
            refused["dist_coil"] = f"dist_coil={coil!r}: the disturbance amplifier, expected 1..40 with dist_amp != 0"
        else:
            disturbance = (amp, float(params.get("dist_freq", 0.0)), coil)
    return Adapted(kept, skipped, disturbance, refused)


def refusal(controller, refused):
    """The one message naming everything `controller` (a path) lacks of `refused` ({name: what})."""
    return (f"controller {controller} lacks what this run needs: " + "; ".join(refused.values())
            + ". A controller of your own declares these parameters to take part (the user guide, "
            "`dlpm-cosim docs`: \"Your own controller\"); the disturbance generator (dist_amp, dist_freq, "
            "dist_coil) the master supplies on the plant side when the controller lacks it")


def check_controller(controller, param_sets):
    """Raises ValueError naming, in one message, every parameter of NEEDED that the controller
    FMU at `controller` lacks but one of `param_sets` (dicts of controller parameters, e.g. all
    the runs of an experiment) asks for. Returns the controller's variables."""
    variables = {v.name: v for v in model_description(controller).modelVariables}
    refused = {}
    for params in param_sets:
        refused.update(adapt_controller_params(variables, params).refused)
    if refused:
        raise ValueError(refusal(controller, dict(sorted(refused.items()))))
    return variables


def layout(plant_vars, ctrl_vars):
    """The RECORDED entries this pair has: those of the contract, and the others whose variables
    are all Real outputs of their FMU."""
    have = {"plant": plant_vars, "controller": ctrl_vars}
    out = []
    for key, unit, names in RECORDED:
        if key in CONTRACT[unit] or all(
            n in have[unit] and have[unit][n].causality == "output" and have[unit][n].type == "Real" for n in names
        ):
            out.append((key, unit, names))
    return out


def _columns(keys, recorded=RECORDED):
    """Table column indices and CSV header names of the recorded `keys` (those of `recorded`;
    names of RECORDED that this pair lacks are left out), in table order."""
    unknown = set(keys) - {k for k, _, _ in RECORDED}
    if unknown:
        raise KeyError(f"csv_columns: expected keys of {[k for k, _, _ in RECORDED]}, got {sorted(unknown)}")
    cols, names, col = [], [], 0
    for key, _, vars_ in recorded:
        if key in keys:
            cols += range(col, col + len(vars_))
            names += vars_ if len(vars_) > 1 else [key]
        col += len(vars_)
    return np.array(cols, dtype=np.intp), names


class TraceWriter:
    """CSV (gzip level 1 by ISA-L when the name ends in .gz) of recorded rows: the time, then the
    columns `cols` of the table, 9 significant digits (1e-9 relative, far below the noise).
    Rows from `first_row` on are appended in blocks of `flush_every` as the run goes; rows
    before it only when the run stops before any later row was written (`close`)."""

    def __init__(self, path, cols, names, first_row=0, flush_every=2000, level=1, start_row=0):
        self.path = pathlib.Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if self.path.suffix == ".gz":
            self.f = igzip.open(self.path, "wb", compresslevel=level)
        else:
            self.f = open(self.path, "wb")
        self.cols = cols
        self.f.write((",".join(["t"] + list(names)) + "\n").encode())
        self.flush_every = flush_every
        self.first_row = first_row
        self.start_row = start_row  # the run's first row (a run from a snapshot starts later)
        self.rows = first_row  # rows [first, self.rows) are in the file
        self.first_written = None

    def rows_done(self, times, table, upto):
        """Writes rows [self.rows, upto) when a block is full."""
        if upto - self.rows >= self.flush_every:
            self._write(times, table, upto)

    def _write(self, times, table, upto):
        if upto <= self.rows:
            return
        if self.first_written is None:
            self.first_written = self.rows
        block = np.column_stack([times[self.rows : upto], table[self.rows : upto][:, self.cols]])
        text = format_rows(block)
        if text is None:  # non-finite or extreme values: the slow, general way
            s = io.StringIO()
            np.savetxt(s, block, fmt="%.9g", delimiter=",")
            text = s.getvalue().encode()
        self.f.write(text)
        self.f.flush()
        self.rows = upto

    def close(self, times, table, upto, stopped=None):
        if stopped is not None and self.first_written is None:
            self.rows = self.start_row  # stopped before a row from first_row on was written: keep them all
        self._write(times, table, upto)
        n = 0 if self.first_written is None else self.rows - self.first_written
        if stopped is not None:
            self.f.write(f"# stopped at t = {stopped[0]:.9g} s: {stopped[1]}\n".encode())
        elif n:
            self.f.write(f"# complete: {n} rows, t = {times[self.first_written]:.9g} .. {times[self.rows - 1]:.9g} s\n".encode())
        else:
            self.f.write(b"# complete: 0 rows\n")
        self.f.close()


class Snapshot:
    """Both FMUs' states at communication point `k` (t = k h) of a run, serialised by the FMUs
    themselves (`fmi2SerializeFMUstate`), with the FMUs and the parameters the run had: what
    `run(start=...)` goes on from. Plain bytes and dicts, so it pickles (a worker process can
    settle once and hand the state to others)."""

    def __init__(self, k, step, paths, plant_params, controller_params, offset_reading, plant_state, controller_state):
        self.k, self.step = k, step
        self.paths = {w: str(p) for w, p in paths.items()}
        self.plant_params, self.controller_params = dict(plant_params), dict(controller_params)
        self.offset_reading = offset_reading
        self.plant_state, self.controller_state = plant_state, controller_state

    @property
    def t(self):
        return self.k * self.step


def _save_state(unit):
    st = unit.fmu.getFMUstate()
    try:
        return unit.fmu.serializeFMUstate(st)
    finally:
        unit.fmu.freeFMUstate(st)


def _restore_state(unit, data):
    st = unit.fmu.deSerializeFMUstate(data)
    try:
        unit.fmu.setFMUstate(st)
    finally:
        unit.fmu.freeFMUstate(st)


def _is_tunable(v):
    return v.causality == "parameter" and v.variability == "tunable"


def tunables(fmu):
    """The names of the tunable parameters of the FMU at `fmu` (what `run(start=...)` may change)."""
    return {v.name for v in model_description(fmu).modelVariables if _is_tunable(v)}


def _tuned(name, variables, base, wanted):
    """The parameters of `wanted` whose values differ from `base` (the snapshot's), after
    checking that each is a tunable parameter of `variables` (only those may change after
    initialisation) and that `wanted` keeps every parameter `base` set."""
    diff = {k: v for k, v in wanted.items() if k not in base or base[k] != v}
    gone = [k for k in base if k not in wanted]
    if gone:
        raise ValueError(f"run(start=...): {name} parameters {gone} of the snapshot's run are missing; "
                         "give the snapshot's parameters with the tunable ones changed")
    for k in diff:
        v = variables.get(k)
        if v is None:
            raise KeyError(f"{name}: no parameter {k!r}")
        if not _is_tunable(v):
            raise ValueError(f"run(start=...): {name} parameter {k!r} is {v.variability}, not tunable: "
                             f"it cannot change after the snapshot (snapshot {base.get(k)!r}, asked {wanted[k]!r}); "
                             "run from the start instead")
    return diff


class Result:
    """A run's recorded arrays (`r["q"]`), `t`, `error`, `wall_s`, `messages`, `snapshot`; and
    for a controller of your own `skipped` (our controller's parameters it lacks, not set) and
    `disturbance` ((A, Hz, amplifier) the master added to the plant's current, or None)."""

    def __init__(self, data, t, error, wall_s, messages, snapshot=None):
        self.data = data
        self.t = t
        self.error = error
        self.wall_s = wall_s
        self.messages = messages
        # the FMUs' states at the last row (run(save_state=True)), else None
        self.snapshot = snapshot

    def __getitem__(self, key):
        return self.data[key]


class _Loop(ctypes.Structure):
    """`Loop` of master-loop/src/lib.rs, field for field."""
    _fields_ = [(n, ctypes.c_void_p) for n in (
        "plant", "ctrl", "get_p", "get_c", "geti_c", "setr_c", "setr_p", "seti_p", "step_c", "step_p")] + [
        ("vr_p", ctypes.c_void_p), ("n_p", ctypes.c_size_t), ("vr_c", ctypes.c_void_p), ("n_c", ctypes.c_size_t),
        ("vr_cy", ctypes.c_void_p), ("vr_pi", ctypes.c_void_p), ("vr_csel", ctypes.c_void_p),
        ("vr_psel", ctypes.c_void_p), ("vr_coff", ctypes.c_void_p), ("n_off", ctypes.c_size_t),
        ("table", ctypes.c_void_p), ("row", ctypes.c_size_t), ("col_c", ctypes.c_size_t),
        ("col_i", ctypes.c_size_t), ("col_off", ctypes.c_size_t), ("sel", ctypes.c_void_p), ("h", ctypes.c_double)]


class _Stop(ctypes.Structure):
    _fields_ = [("k", ctypes.c_uint64), ("group", ctypes.c_uint32), ("status", ctypes.c_int32 * 5)]


_LOOP_FN = []


def _compiled_steps():
    """`dlpm_master_steps` of the compiled loop, or None when the library is not there."""
    if not _LOOP_FN:
        path = artefacts.master_loop_library()
        fn = None
        if path is not None:
            fn = ctypes.CDLL(str(path)).dlpm_master_steps
            fn.argtypes = [ctypes.c_void_p, ctypes.c_uint64, ctypes.c_uint64, ctypes.c_uint64, ctypes.c_void_p]
            fn.restype = ctypes.c_uint64
        _LOOP_FN.append(fn)
    return _LOOP_FN[0]


def run(
    dist_dir=None,
    stop_time=1.0,
    plant_params=None,
    controller_params=None,
    step=1e-4,
    csv_path=None,
    progress=None,
    echo=None,
    csv_from=0.0,
    csv_columns=CSV_DEFAULT,
    keep=True,
    plant=None,
    controller=None,
    offset_reading=True,
    compiled=None,
    start=None,
    save_state=False,
):
    """Runs the assembled system from 0 to `stop_time` (s) with communication step `step` (s).

    The FMUs: `plant` and `controller` (paths of any FMI 2.0 Co-Simulation FMUs that keep the
    contract, CONTRACT), each by default `DLPMPlant.fmu` / `DLPMController.fmu` of `dist_dir`
    (default `artefacts.dist_dir()`: the installed package's, else the checkout's dist/). `plant_params`, `controller_params`: parameter name ->
    value (Booleans as True/False; `config` a file path); an unknown name is a KeyError. Of our
    controller's parameters (OWN_CONTROLLER_PARAMETERS) a controller of your own gets only
    those it declares (the others are listed in `Result.skipped`); when it lacks the
    disturbance generator and `dist_amp` is not 0, the master adds dist_amp sin(2 pi dist_freq
    t_k) to the current of amplifier `dist_coil` the plant receives over [t_k, t_k + h] (in the
    Python loop); a parameter of NEEDED it lacks but is asked for is a ValueError naming all
    of them at once (`check_controller` checks a whole experiment before it starts).

    Returns a Result with the recorded arrays, `r["y"]` etc. (RECORDED; rows at t = 0, h, 2h, ...
    up to the last valid point; SI units, m and rad) and `error` (None, or the FmuError that
    stopped the run). `csv_path`: the trace file (rows from `csv_from` seconds on, the keys
    `csv_columns` of RECORDED that the pair has); `keep`: leave this run's instances loaded
    until the next run in this process (module docstring). `offset_reading`: connect the
    plant's offset_meas to the controller's (when both have it; off: the controller's input
    stays at its start value 0). `compiled`: step through the compiled loop (crate master-loop,
    the same calls in the same order: the same table bit for bit, without the interpreter
    between the calls); None: when its library is there (`artefacts.master_loop_library`),
    False: the Python loop, True: it must be there.

    Forking. `save_state=True`: `Result.snapshot` holds both FMUs' states at the last row (a
    `Snapshot`); `start=snapshot`: the run goes on from it instead of from rest, its rows from
    the snapshot's time to `stop_time` (the FMUs are instantiated with the snapshot's
    parameters, their states restored by `fmi2SetFMUstate`, then the parameters of
    `plant_params` / `controller_params` that differ from the snapshot's set: they must be
    tunable, a fixed one that differs is a ValueError). A run from a snapshot with unchanged
    parameters gives the rows of the run that was not interrupted, bit for bit. `dist_dir`,
    `plant`, `controller` and `offset_reading` default to the snapshot's."""
    if start is not None:
        plant = plant or start.paths["plant"]
        controller = controller or start.paths["controller"]
        offset_reading = start.offset_reading
        if abs(step - start.step) > 1e-15:
            raise ValueError(f"run(start=...): step {step} s differs from the snapshot's {start.step} s")
    dist_dir = pathlib.Path(dist_dir) if dist_dir is not None else artefacts.dist_dir()
    t0 = time.perf_counter()
    paths = {"plant": pathlib.Path(plant or dist_dir / "DLPMPlant.fmu"),
             "controller": pathlib.Path(controller or dist_dir / "DLPMController.fmu")}
    for which, p in paths.items():
        if not p.is_file():
            raise FileNotFoundError(f"{which}: no FMU at {p} (`cargo xtask dist` writes dist/; or pass {which}=PATH)")
    mds = {which: model_description(p) for which, p in paths.items()}
    vars_ = {which: {v.name: v for v in md.modelVariables} for which, md in mds.items()}
    for which in paths:
        check_contract(which, vars_[which], paths[which])
    recorded = layout(vars_["plant"], vars_["controller"])
    c_off = vars_["controller"].get("offset_meas[1]")
    connect_offset = bool(offset_reading) and any(k == "offset_meas" for k, _, _ in recorded) and (
        c_off is not None and c_off.causality == "input" and c_off.type == "Real")
    n_steps = int(round(stop_time / step))
    k0 = 0
    if start is not None:
        k0 = start.k
        if k0 > n_steps:
            raise ValueError(f"run(start=...): the snapshot is at {start.t} s, after stop_time {stop_time} s")
        plant_params = start.plant_params if plant_params is None else plant_params
        controller_params = start.controller_params if controller_params is None else controller_params
        base = adapt_controller_params(vars_["controller"], start.controller_params)
        adapted = adapt_controller_params(vars_["controller"], controller_params)
        tune = {"plant": _tuned("plant", vars_["plant"], start.plant_params, plant_params),
                "controller": _tuned("controller", vars_["controller"], base.params, adapted.params)}
        build = {"plant": start.plant_params, "controller": base.params}
    else:
        adapted = adapt_controller_params(vars_["controller"], controller_params or {})
        build = {"plant": plant_params or {}, "controller": adapted.params}
    if adapted.refused:
        raise ValueError(refusal(paths["controller"], adapted.refused))
    disturbance = adapted.disturbance
    if disturbance is not None and compiled:
        raise ValueError("master.run(compiled=True): the master's disturbance (a controller without dist_amp) "
                         "is added in the Python loop only")
    plant = Unit(paths["plant"], "plant", echo, mds["plant"])
    ctrl = Unit(paths["controller"], "controller", echo, mds["controller"])
    widths = {key: len(names) for key, _, names in recorded}
    offsets, col = {}, 0
    for key, _, names in recorded:
        offsets[key] = col
        col += len(names)
    width = col
    p_names = [n for _, u, names in recorded if u == "plant" for n in names]
    c_names = [n for _, u, names in recorded if u == "controller" for n in names]
    table = np.empty((n_steps + 1, width))
    times = np.arange(n_steps + 1) * step
    writer = None
    if csv_path:
        cols, names = _columns(csv_columns, recorded)
        first = min(int(round(csv_from / step)), n_steps) if csv_from > 0 else 0
        writer = TraceWriter(csv_path, cols, names, first_row=max(first, k0), start_row=k0)
    error = None
    done = k0
    snapshot = None
    completed = False
    gc_was_on = False
    try:
        unit = plant
        try:
            for unit, p in ((plant, build["plant"]), (ctrl, build["controller"])):
                unit.fmu.setupExperiment(startTime=0.0, stopTime=stop_time)
                unit.set_parameters(p)
                unit.fmu.enterInitializationMode()
            # initial values: the controller starts from the plant's first readings
            unit = plant
            plant.fmu.exitInitializationMode()
            plant.initialized = True
            p_y = Block(plant, indexed("y", 9), "Real")
            c_y = Block(ctrl, indexed("y", 9), "Real")
            p_y.get(0.0)
            c_y.set_from(p_y, 0.0)
            if connect_offset:
                p_o = Block(plant, indexed("offset_meas", 6), "Real")
                p_o.get(0.0)
                Block(ctrl, indexed("offset_meas", 6), "Real").set_from(p_o, 0.0)
            unit = ctrl
            ctrl.fmu.exitInitializationMode()
            ctrl.initialized = True
            if start is not None:
                for unit, data in ((plant, start.plant_state), (ctrl, start.controller_state)):
                    _restore_state(unit, data)
                    unit.set_parameters(tune[unit.name])
        except FMICallException as e:  # fmpy's wrappers (set-up only): the same report as the loop's
            raise FmuError(unit.name, e.function, e.status, 0.0, unit.messages) from None
        _release_warm()  # the new pair holds the libraries and tables now

        # the loop's calls, value references and addresses, all fixed
        pc, cc = (u.c if isinstance(u.c, int) else u.c.value for u in (plant, ctrl))
        get_p, get_c = plant.raw("fmi2GetReal"), ctrl.raw("fmi2GetReal")
        geti_c, seti_p = ctrl.raw("fmi2GetInteger"), plant.raw("fmi2SetInteger")
        setr_c, setr_p = ctrl.raw("fmi2SetReal"), plant.raw("fmi2SetReal")
        step_c, step_p = ctrl.raw("fmi2DoStep", _DO_STEP), plant.raw("fmi2DoStep", _DO_STEP)
        vr_p, vr_c = plant.vrs(p_names), ctrl.vrs(c_names)
        vr_cy, vr_pi = ctrl.vrs(indexed("y", 9)), plant.vrs(indexed("i", 40))
        vr_csel, vr_psel = ctrl.vrs(indexed("sel", 40)), plant.vrs(indexed("sel", 40))
        a_vr_p, a_vr_c = ctypes.addressof(vr_p), ctypes.addressof(vr_c)
        a_vr_cy, a_vr_pi = ctypes.addressof(vr_cy), ctypes.addressof(vr_pi)
        a_vr_csel, a_vr_psel = ctypes.addressof(vr_csel), ctypes.addressof(vr_psel)
        vr_coff = ctrl.vrs(indexed("offset_meas", 6) if connect_offset else [])
        a_vr_coff = ctypes.addressof(vr_coff)
        a_off = None
        n_p, n_c = len(p_names), len(c_names)
        sel = (fmi2Integer * 40)()
        a_sel = ctypes.addressof(sel)
        base = table.ctypes.data
        row = table.strides[0]
        a_p = base + 8 * offsets["y"]  # the plant's block starts with y
        a_c = base + 8 * n_p  # the controller's block follows it
        a_y = base + 8 * offsets["y"]
        a_i = base + 8 * offsets["i"]
        if connect_offset:
            a_off = base + 8 * offsets["offset_meas"]
        assert offsets["y"] == 0 and widths["i"] == 40 and width == n_p + n_c
        flush = writer.flush_every if writer else n_steps + 2
        next_flush = (writer.rows + flush) if writer else n_steps + 2
        every = 1000 if progress else n_steps + 2
        next_progress = k0 if progress else n_steps + 2
        h = float(step)
        # The loop makes no reference cycles, but each foreign call allocates an argument tuple,
        # which triggers the cyclic collector every few hundred steps to walk the whole heap
        # (numpy, scipy, fmpy: 2-3 % of a run's CPU in `perf`).
        gc_was_on = gc.isenabled()
        gc.disable()
        steps_fn = _compiled_steps() if compiled in (None, True) and disturbance is None else None
        if disturbance is not None:
            d_amp, d_w, d_col = disturbance[0], 2.0 * np.pi * disturbance[1], offsets["i"] + disturbance[2] - 1
        if compiled and steps_fn is None:
            raise FileNotFoundError("master.run(compiled=True): no libmaster_loop.so (`cargo build -p master-loop`)")
        if steps_fn is not None:
            ptr = {n: ctypes.cast(f, ctypes.c_void_p).value for n, f in (
                ("get_p", get_p), ("get_c", get_c), ("geti_c", geti_c), ("setr_c", setr_c), ("setr_p", setr_p),
                ("seti_p", seti_p), ("step_c", step_c), ("step_p", step_p))}
            lp = _Loop(plant=pc, ctrl=cc, vr_p=a_vr_p, n_p=n_p, vr_c=a_vr_c, n_c=n_c, vr_cy=a_vr_cy, vr_pi=a_vr_pi,
                       vr_csel=a_vr_csel, vr_psel=a_vr_psel, vr_coff=a_vr_coff, n_off=6 if connect_offset else 0,
                       table=base, row=width, col_c=n_p, col_i=offsets["i"],
                       col_off=offsets["offset_meas"] if connect_offset else 0, sel=a_sel, h=h, **ptr)
            stop = _Stop()
            chunk = 1000
            k = k0
            while k <= n_steps:
                # a chunk ends at the next progress point: the callback sees the rows the Python
                # loop has when it calls it (after the steps of row k)
                last = min(next_progress if progress else k + chunk - 1, n_steps)
                done = int(steps_fn(ctypes.byref(lp), k, last + 1, n_steps, ctypes.byref(stop)))
                if stop.group:
                    t, st = stop.k * h, list(stop.status)
                    if stop.group == 1:
                        plant.check("fmi2GetReal", st[0], t)
                        ctrl.check("fmi2GetReal", st[1], t)
                    elif stop.group == 2:
                        ctrl.check("fmi2SetReal", st[4], t)
                        ctrl.check("fmi2GetInteger", st[0], t)
                        ctrl.check("fmi2SetReal", st[1], t)
                        plant.check("fmi2SetReal", st[2], t)
                        plant.check("fmi2SetInteger", st[3], t)
                    else:
                        ctrl.check("fmi2DoStep", st[0], t)
                        plant.check("fmi2DoStep", st[1], t)
                    raise RuntimeError(f"compiled loop: stopped at step {stop.k} with statuses {st}")
                if done >= next_flush:
                    writer.rows_done(times, table, done)
                    next_flush = writer.rows + flush
                k = done
                if progress and last < n_steps and last >= next_progress:
                    progress(last, n_steps)
                    next_progress += every
        for k in range(k0, n_steps + 1 if steps_fn is None else k0):
            t = k * h
            off = k * row
            # outputs at t_k, straight into row k
            s1 = get_p(pc, a_vr_p, n_p, a_p + off)
            s2 = get_c(cc, a_vr_c, n_c, a_c + off)
            if (s1 | s2) > 1:
                plant.check("fmi2GetReal", s1, t)
                ctrl.check("fmi2GetReal", s2, t)
            done = k + 1
            if done >= next_flush:
                writer.rows_done(times, table, done)
                next_flush = writer.rows + flush
            if k == n_steps:
                break
            # exchange (Jacobi: everything read above, at t_k), then both steps
            s1 = geti_c(cc, a_vr_csel, 40, a_sel)
            s2 = setr_c(cc, a_vr_cy, 9, a_y + off)
            if disturbance is not None:  # added to what the plant receives (and records)
                table[k, d_col] += d_amp * np.sin(d_w * t)
            s3 = setr_p(pc, a_vr_pi, 40, a_i + off)
            s4 = seti_p(pc, a_vr_psel, 40, a_sel)
            if connect_offset:
                s5 = setr_c(cc, a_vr_coff, 6, a_off + off)
                if s5 > 1:
                    ctrl.check("fmi2SetReal", s5, t)
            if (s1 | s2 | s3 | s4) > 1:
                ctrl.check("fmi2GetInteger", s1, t)
                ctrl.check("fmi2SetReal", s2, t)
                plant.check("fmi2SetReal", s3, t)
                plant.check("fmi2SetInteger", s4, t)
            s1 = step_c(cc, t, h, 1)
            s2 = step_p(pc, t, h, 1)
            if (s1 | s2) > 1:
                ctrl.check("fmi2DoStep", s1, t)
                plant.check("fmi2DoStep", s2, t)
            if k >= next_progress:
                progress(k, n_steps)
                next_progress += every
        if save_state:
            snapshot = Snapshot(n_steps, step, paths, plant_params or {}, controller_params or {}, offset_reading,
                                _save_state(plant), _save_state(ctrl))
        completed = True
    except FmuError as e:
        error = e
    finally:
        if gc_was_on:
            gc.enable()
        if writer:
            reason = None
            if not completed:
                reason = str(error) if error is not None else "interrupted (exception in the master)"
            stop = None if reason is None else (float(times[max(done - 1, k0)]), reason)
            writer.close(times, table, done, stop)
        messages = {"plant": plant.messages, "controller": ctrl.messages}
        if keep and completed:
            _release_warm()
            _WARM.extend([plant, ctrl])
        else:
            plant.close()
            ctrl.close()
    data = {}
    for key, _, _ in recorded:
        data[key] = table[k0:done, offsets[key] : offsets[key] + widths[key]]
    res = Result(data, times[k0:done], error, time.perf_counter() - t0, messages, snapshot)
    res.skipped, res.disturbance = adapted.skipped, disturbance
    return res
