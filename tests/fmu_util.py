"""Helpers for driving the FMUs with fmpy's low-level FMU2Slave, with a logger that records."""
import ctypes
import pathlib
import shutil
import tempfile
import weakref

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE


class Recorder:
    """fmi2CallbackFunctions whose logger appends (status, category, message) to `messages`."""

    def __init__(self):
        self.messages = []

        def log(env, name, status, category, message):
            # The layer passes the message as the format with '%' doubled and no arguments.
            text = message.decode("utf-8", "replace").replace("%%", "%")
            self.messages.append((status, category.decode(), text))

        self._logger = fmi2CallbackLoggerTYPE(log)
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = self._logger

    def last(self):
        return self.messages[-1][2] if self.messages else ""

    def clear(self):
        self.messages.clear()


class Slave:
    """An extracted FMU with an instantiated FMU2Slave; `vr[name]` maps names to value refs."""

    def __init__(self, fmu_path, instance_name="instance"):
        self.dir = tempfile.mkdtemp(prefix="fmu-")
        # removed at close(), or when the slave is collected or the process exits: a test that
        # never closes it (a failure, a deliberate misuse) leaves no extracted FMU (52 MB) behind
        self._remove_dir = weakref.finalize(self, shutil.rmtree, self.dir, ignore_errors=True)
        extract(str(fmu_path), self.dir)
        self.md = read_model_description(str(fmu_path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.var = {v.name: v for v in self.md.modelVariables}
        self.rec = Recorder()
        self.fmu = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self.dir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=instance_name,
        )
        self.fmu.instantiate(callbacks=self.rec.callbacks)

    def init(self, start=0.0, **start_values):
        self.fmu.setupExperiment(startTime=start)
        for name, value in start_values.items():
            self.set(name, value)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def set(self, name, value):
        t = self.var[name].type
        if t == "Real":
            self.fmu.setReal([self.vr[name]], [value])
        elif t == "Integer":
            self.fmu.setInteger([self.vr[name]], [value])
        elif t == "Boolean":
            self.fmu.setBoolean([self.vr[name]], [value])
        else:
            self.fmu.setString([self.vr[name]], [value])

    def real(self, name):
        return self.fmu.getReal([self.vr[name]])[0]

    def close(self):
        try:
            self.fmu.terminate()
        except Exception:
            pass
        self.fmu.freeInstance()
        self._remove_dir()


def raw_call(slave, name, *args):
    """Call an FMI function without fmpy's status check; returns the status."""
    f = getattr(slave.fmu.dll, name)
    f.restype = ctypes.c_int
    return f(slave.fmu.component, *args)


class Recorder3:
    """The FMI 3.0 logger (not variadic, no instance name): appends (status, category, message)."""

    def __init__(self):
        from fmpy.fmi3 import fmi3LogMessageCallback

        self.messages = []

        def log(env, status, category, message):
            self.messages.append((status, category.decode(), message.decode("utf-8", "replace")))

        self.callback = log
        self._keep = fmi3LogMessageCallback(log)

    def last(self):
        return self.messages[-1][2] if self.messages else ""


class Slave3:
    """An extracted FMI 3.0 FMU with an instantiated FMU3Slave; `vr[name]` maps names (arrays by
    their name, `i`, `y`, ...) to value references, `size[name]` to their number of values."""

    def __init__(self, fmu_path, instance_name="instance"):
        from fmpy.fmi3 import FMU3Slave

        self.dir = tempfile.mkdtemp(prefix="fmu3-")
        self._remove_dir = weakref.finalize(self, shutil.rmtree, self.dir, ignore_errors=True)  # as Slave's
        extract(str(fmu_path), self.dir)
        self.md = read_model_description(str(fmu_path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.var = {v.name: v for v in self.md.modelVariables}
        self.size = {v.name: (int(v.dimensions[0].start) if v.dimensions else 1) for v in self.md.modelVariables}
        self.rec = Recorder3()
        self.fmu = FMU3Slave(
            guid=self.md.guid,
            unzipDirectory=self.dir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=instance_name,
        )
        self.fmu.instantiate(logMessage=self.rec.callback)

    def set(self, name, value):
        values = list(value) if isinstance(value, (list, tuple)) else [value]
        t = self.var[name].type
        setter = {"Float64": self.fmu.setFloat64, "Int32": self.fmu.setInt32,
                  "Boolean": self.fmu.setBoolean, "String": self.fmu.setString}[t]
        setter([self.vr[name]], values)

    def get(self, name):
        t = self.var[name].type
        getter = {"Float64": self.fmu.getFloat64, "Int32": self.fmu.getInt32,
                  "Boolean": self.fmu.getBoolean, "String": self.fmu.getString}[t]
        return getter([self.vr[name]], self.size[name])

    def init(self, start=0.0, **start_values):
        for name, value in start_values.items():
            self.set(name, value)
        self.fmu.enterInitializationMode(startTime=start)
        self.fmu.exitInitializationMode()

    def close(self):
        try:
            self.fmu.terminate()
        except Exception:
            pass
        self.fmu.freeInstance()
        self._remove_dir()
