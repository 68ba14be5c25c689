"""A plain Python co-simulation master for DLPMPlant + DLPMController on fmpy's FMU2Slave.

Connections (DESIGN.md section 5): plant y[1..9] -> controller y[1..9]; controller i[1..40] ->
plant i[1..40]; controller sel[1..40] -> plant sel[1..40].

Communication order (Jacobi): at every communication point t_k the master reads both FMUs'
outputs, hands each the other's, then steps both over [t_k, t_k + h]. The controller's outputs
at t_k were computed from y(t_{k-1}) during its previous step, so the currents the plant holds
over [t_k, t_{k+1}] are based on the measurement one sample old: exactly one sample of delay,
the computational delay of a real-time controller (DESIGN.md section 3.7), independent of the
step order.

Speed: value references are batched, one call per direction and type per step, into ctypes
arrays allocated once (fmpy's getReal/setReal would rebuild them each call).

No data lost: `TraceWriter` appends rows to a CSV file as the run goes (flushed every
`flush_every` rows); a run stopped by an FMU error keeps every row up to the error and ends the
file with a comment line saying when and why it stopped.
"""
import ctypes
import pathlib
import shutil
import tempfile
import time

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2Integer,
    fmi2Real,
    fmi2ValueReference,
)

STATUS = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"]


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


class Unit:
    """One extracted, instantiated FMU with a recording logger."""

    def __init__(self, fmu_path, name, echo=None):
        self.name = name
        self.dir = tempfile.mkdtemp(prefix=f"{name}-")
        extract(str(fmu_path), self.dir)
        self.md = read_model_description(str(fmu_path))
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
        try:
            self.fmu.terminate()
        except Exception:
            pass
        try:
            self.fmu.freeInstance()
        except Exception:
            pass
        shutil.rmtree(self.dir, ignore_errors=True)


class Block:
    """A batch of variables of one type: value references and a value buffer, both ctypes,
    viewed as a numpy array."""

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


# What a run records, per communication point: (name in the result, FMU, variables).
RECORDED = [
    ("y", "plant", indexed("y", 9)),
    ("zaux", "plant", indexed("zaux", 25)),
    ("q", "plant", indexed("q", 6)),
    ("qf", "plant", indexed("qf", 9)),
    ("gap", "plant", ["gap"]),
    ("qhat", "controller", indexed("qhat", 6)),
    ("r", "controller", indexed("r", 6)),
    ("i", "controller", indexed("i", 40)),
]


class TraceWriter:
    """CSV (gzip-compressed when the name ends in .gz) of the recorded rows, appended in blocks
    of `flush_every` rows as the run goes (9 significant digits: 1e-9 relative, far below the
    noise), so that a run stopped by an error keeps every row up to the error."""

    def __init__(self, path, flush_every=2000):
        import gzip

        self.path = pathlib.Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        opener = gzip.open if self.path.suffix == ".gz" else open
        self.f = opener(self.path, "wt")
        cols = ["t"]
        for key, _, names in RECORDED:
            cols += names if len(names) > 1 else [key]
        self.f.write(",".join(cols) + "\n")
        self.flush_every = flush_every
        self.rows = 0

    def rows_done(self, times, table, upto):
        """Writes rows [self.rows, upto) when a block is full (or at the end, `final`)."""
        if upto - self.rows >= self.flush_every:
            self._write(times, table, upto)

    def _write(self, times, table, upto):
        if upto > self.rows:
            block = np.column_stack([times[self.rows : upto], table[self.rows : upto]])
            np.savetxt(self.f, block, fmt="%.9g", delimiter=",")
            self.f.flush()
            self.rows = upto

    def close(self, times, table, upto, stopped=None):
        self._write(times, table, upto)
        if stopped is not None:
            self.f.write(f"# stopped at t = {stopped[0]!r} s: {stopped[1]}\n")
        else:
            self.f.write(f"# complete: {self.rows} rows\n")
        self.f.close()


class Result:
    def __init__(self, data, t, error, wall_s, messages):
        self.data = data
        self.t = t
        self.error = error
        self.wall_s = wall_s
        self.messages = messages

    def __getitem__(self, key):
        return self.data[key]


def run(
    dist_dir,
    stop_time,
    plant_params=None,
    controller_params=None,
    step=1e-4,
    csv_path=None,
    progress=None,
    echo=None,
):
    """Runs the assembled system from 0 to `stop_time` with communication step `step`.
    Returns a Result with the recorded arrays (rows at t = 0, h, 2h, ... up to the last valid
    point) and `error` (None, or the FmuError that stopped the run)."""
    dist_dir = pathlib.Path(dist_dir)
    plant = Unit(dist_dir / "DLPMPlant.fmu", "plant", echo)
    ctrl = Unit(dist_dir / "DLPMController.fmu", "controller", echo)
    units = {"plant": plant, "controller": ctrl}
    writer = TraceWriter(csv_path) if csv_path else None
    n_steps = int(round(stop_time / step))
    rec = [(key, Block(units[u], names, "Real")) for key, u, names in RECORDED]
    width = sum(b.n for _, b in rec)
    table = np.full((n_steps + 1, width), np.nan)
    times = np.arange(n_steps + 1) * step
    error = None
    done = 0
    completed = False
    t0 = time.perf_counter()
    try:
        for u, p in ((plant, plant_params or {}), (ctrl, controller_params or {})):
            u.fmu.setupExperiment(startTime=0.0, stopTime=stop_time)
            u.set_parameters(p)
            u.fmu.enterInitializationMode()
        p_y = Block(plant, indexed("y", 9), "Real")
        c_y = Block(ctrl, indexed("y", 9), "Real")
        p_i = Block(plant, indexed("i", 40), "Real")
        c_sel = Block(ctrl, indexed("sel", 40), "Integer")
        p_sel = Block(plant, indexed("sel", 40), "Integer")
        # initial values: the controller starts from the plant's first readings
        plant.fmu.exitInitializationMode()
        p_y.get(0.0)
        c_y.set_from(p_y, 0.0)
        completed = False
        ctrl.fmu.exitInitializationMode()
        do_p, do_c = plant.dll.fmi2DoStep, ctrl.dll.fmi2DoStep
        y_rec, i_rec = rec_block(rec, "y"), rec_block(rec, "i")
        for k in range(n_steps + 1):
            t = k * step
            # outputs at t_k (both FMUs), recorded
            col = 0
            for _, b in rec:
                table[k, col : col + b.n] = b.get(t)
                col += b.n
            done = k + 1
            if writer:
                writer.rows_done(times, table, k + 1)
            if k == n_steps:
                break
            # exchange (Jacobi: everything read above, at t_k)
            c_y.set_from(y_rec, t)
            p_i.set_from(i_rec, t)
            c_sel.get(t)
            p_sel.set_from(c_sel, t)
            ctrl.check("fmi2DoStep", do_c(ctrl.c, ctypes.c_double(t), ctypes.c_double(step), 1), t)
            plant.check("fmi2DoStep", do_p(plant.c, ctypes.c_double(t), ctypes.c_double(step), 1), t)
            if progress and k % 1000 == 0:
                progress(k, n_steps)
        completed = True
    except FmuError as e:
        error = e
    finally:
        if writer:
            reason = None
            if not completed:
                reason = str(error) if error is not None else "interrupted (exception in the master)"
            stop = None if reason is None else (float(times[max(done - 1, 0)]), reason)
            writer.close(times, table, done, stop)
        messages = {"plant": plant.messages, "controller": ctrl.messages}
        plant.close()
        ctrl.close()
    data = {}
    col = 0
    for key, b in rec:
        data[key] = table[:done, col : col + b.n]
        col += b.n
    return Result(data, times[:done], error, time.perf_counter() - t0, messages)


def rec_block(rec, key):
    for k, b in rec:
        if k == key:
            return b
    raise KeyError(key)
