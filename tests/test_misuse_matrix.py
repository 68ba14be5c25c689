"""Every FMI 2.0 function called in every reachable state where the standard does not allow it,
on both DLPM FMUs and the layer's test model, through the real shared library (ctypes, no
fmpy in between). The allowed-state table below is transcribed independently from the FMI 2.0
standard (section 4.2.4, co-simulation state table), so it checks the layer's own mask table.

Each case must return fmi2Error, log a message naming the function and the state, leave the
instance in the state it was in (a probe call valid only there still succeeds) and keep the
process alive."""
import ctypes
from ctypes import POINTER, byref, c_char_p, c_double, c_int, c_size_t, c_uint, c_void_p
import shutil
import tempfile
import weakref
import zipfile

import pytest
from fmpy import read_model_description

INST, INIT, STEP, TERM = "instantiated", "initializationMode", "stepComplete", "terminated"
REACHABLE = [INST, INIT, STEP, TERM]
GET = {INIT, STEP, TERM}
SET = {INST, INIT, STEP}
STATUS = {STEP, TERM}
ALLOWED = {
    "fmi2SetDebugLogging": set(REACHABLE),
    "fmi2SetupExperiment": {INST},
    "fmi2EnterInitializationMode": {INST},
    "fmi2ExitInitializationMode": {INIT},
    "fmi2Terminate": {STEP},
    "fmi2GetReal": GET, "fmi2GetInteger": GET, "fmi2GetBoolean": GET, "fmi2GetString": GET,
    "fmi2SetReal": SET, "fmi2SetInteger": SET, "fmi2SetBoolean": SET, "fmi2SetString": SET,
    "fmi2GetDirectionalDerivative": GET,
    "fmi2SetRealInputDerivatives": SET,
    "fmi2GetRealOutputDerivatives": STATUS,
    "fmi2DoStep": {STEP},
    "fmi2CancelStep": set(),
    "fmi2GetStatus": STATUS, "fmi2GetRealStatus": STATUS, "fmi2GetIntegerStatus": STATUS,
    "fmi2GetBooleanStatus": STATUS, "fmi2GetStringStatus": STATUS,
}

LOGGER = ctypes.CFUNCTYPE(None, c_void_p, c_char_p, c_int, c_char_p, c_char_p)


class Callbacks(ctypes.Structure):
    _fields_ = [("logger", LOGGER), ("allocateMemory", c_void_p), ("freeMemory", c_void_p),
                ("stepFinished", c_void_p), ("componentEnvironment", c_void_p)]


class Lib:
    def __init__(self, fmu_path, name):
        self.dir = tempfile.mkdtemp()
        # the extracted FMU goes when this object does (or at exit): nothing left in the temp dir
        weakref.finalize(self, shutil.rmtree, self.dir, ignore_errors=True)
        with zipfile.ZipFile(fmu_path) as z:
            z.extractall(self.dir)
        self.dll = ctypes.CDLL(f"{self.dir}/binaries/linux64/{name}.so")
        self.md = read_model_description(str(fmu_path))
        self.dll.fmi2Instantiate.restype = c_void_p
        self.dll.fmi2Instantiate.argtypes = [c_char_p, c_int, c_char_p, c_char_p, c_void_p, c_int, c_int]
        self.dll.fmi2FreeInstance.argtypes = [c_void_p]
        self.dll.fmi2DoStep.argtypes = [c_void_p, c_double, c_double, c_int]
        self.dll.fmi2SetupExperiment.argtypes = [c_void_p, c_int, c_double, c_double, c_int, c_double]
        self.log = []
        self._logger = LOGGER(lambda env, inst, status, cat, msg: self.log.append(msg.decode().replace("%%", "%")))
        self.cb = Callbacks(logger=self._logger)
        first = {}
        for v in self.md.modelVariables:
            first.setdefault(v.type, v.valueReference)
        self.vr = first

    def new(self):
        c = self.dll.fmi2Instantiate(b"m", 1, self.md.guid.encode(), None, ctypes.addressof(self.cb), 0, 0)
        assert c
        return c_void_p(c)

    def drive(self, c, state):
        d = self.dll
        if state in (INIT, STEP, TERM):
            assert d.fmi2EnterInitializationMode(c) == 0
        if state in (STEP, TERM):
            assert d.fmi2ExitInitializationMode(c) == 0
        if state == TERM:
            assert d.fmi2Terminate(c) == 0

    def probe(self, c, state):
        """A call valid only in `state` succeeds, so the refused call changed nothing."""
        d = self.dll
        if state == INST:
            return d.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) == 0
        if state == INIT:
            return d.fmi2ExitInitializationMode(c) == 0
        if state == STEP:
            return d.fmi2DoStep(c, 0.0, 1e-4, 0) == 0
        out = c_double()
        vr = (c_uint * 1)(self.vr["Real"])
        return d.fmi2GetReal(c, vr, 1, byref(out)) == 0 and d.fmi2DoStep(c, 0.0, 1e-4, 0) == 3

    def call(self, c, name):
        d = self.dll
        vr = lambda t: (c_uint * 1)(self.vr[t])
        real, integer, out_s = c_double(0.0), c_int(1), c_char_p()
        kind = c_int(0)
        calls = {
            "fmi2SetDebugLogging": lambda: d.fmi2SetDebugLogging(c, 0, c_size_t(0), None),
            "fmi2SetupExperiment": lambda: d.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0),
            "fmi2EnterInitializationMode": lambda: d.fmi2EnterInitializationMode(c),
            "fmi2ExitInitializationMode": lambda: d.fmi2ExitInitializationMode(c),
            "fmi2Terminate": lambda: d.fmi2Terminate(c),
            "fmi2GetReal": lambda: d.fmi2GetReal(c, vr("Real"), c_size_t(1), byref(real)),
            "fmi2GetInteger": lambda: d.fmi2GetInteger(c, vr("Integer"), c_size_t(1), byref(integer)),
            "fmi2GetBoolean": lambda: d.fmi2GetBoolean(c, vr("Boolean"), c_size_t(1), byref(integer)),
            "fmi2GetString": lambda: d.fmi2GetString(c, vr("String"), c_size_t(1), byref(out_s)),
            "fmi2SetReal": lambda: d.fmi2SetReal(c, vr("Real"), c_size_t(1), byref(real)),
            "fmi2SetInteger": lambda: d.fmi2SetInteger(c, vr("Integer"), c_size_t(1), byref(integer)),
            "fmi2SetBoolean": lambda: d.fmi2SetBoolean(c, vr("Boolean"), c_size_t(1), byref(integer)),
            "fmi2SetString": lambda: d.fmi2SetString(c, vr("String"), c_size_t(1), byref(c_char_p(b""))),
            "fmi2GetDirectionalDerivative": lambda: d.fmi2GetDirectionalDerivative(
                c, vr("Real"), c_size_t(1), vr("Real"), c_size_t(1), byref(c_double(1.0)), byref(real)),
            "fmi2SetRealInputDerivatives": lambda: d.fmi2SetRealInputDerivatives(
                c, vr("Real"), c_size_t(1), byref(c_int(1)), byref(real)),
            "fmi2GetRealOutputDerivatives": lambda: d.fmi2GetRealOutputDerivatives(
                c, vr("Real"), c_size_t(1), byref(c_int(1)), byref(real)),
            "fmi2DoStep": lambda: d.fmi2DoStep(c, 0.0, 1e-4, 0),
            "fmi2CancelStep": lambda: d.fmi2CancelStep(c),
            "fmi2GetStatus": lambda: d.fmi2GetStatus(c, kind, byref(integer)),
            "fmi2GetRealStatus": lambda: d.fmi2GetRealStatus(c, c_int(2), byref(real)),
            "fmi2GetIntegerStatus": lambda: d.fmi2GetIntegerStatus(c, kind, byref(integer)),
            "fmi2GetBooleanStatus": lambda: d.fmi2GetBooleanStatus(c, c_int(3), byref(integer)),
            "fmi2GetStringStatus": lambda: d.fmi2GetStringStatus(c, c_int(1), byref(out_s)),
        }
        return calls[name]()


CASES = [(f, s) for f, allowed in ALLOWED.items() for s in REACHABLE if s not in allowed]


@pytest.mark.parametrize("name", ["DLPMPlant", "DLPMController", "Dahlquist"])
def test_every_call_in_a_state_where_it_is_not_allowed_is_refused(dist_dir, name):
    lib = Lib(dist_dir / f"{name}.fmu", name)
    # Each FMU has variables of all four types, so every get/set function is exercised.
    assert set(lib.vr) >= {"Real", "Integer", "Boolean", "String"}
    for func, state in CASES:
        c = lib.new()
        lib.drive(c, state)
        lib.log.clear()
        status = lib.call(c, func)
        assert status == 3, (func, state, status)
        assert any(func in m and f"state {state}" in m for m in lib.log), (func, state, lib.log)
        assert lib.probe(c, state), (func, state, lib.log)
        lib.dll.fmi2FreeInstance(c)
    # And a normal run afterwards.
    c = lib.new()
    lib.drive(c, STEP)
    for k in range(10):
        assert lib.dll.fmi2DoStep(c, k * 1e-4, 1e-4, 0) == 0
    lib.dll.fmi2FreeInstance(c)
    print(f"{name}: {len(CASES)} misuse cases refused as the standard requires")


def test_the_case_list_covers_every_function_that_has_a_forbidden_reachable_state():
    # 41 = the standard's table restricted to the four reachable states; guards the list itself.
    assert len(CASES) == 41
    assert {f for f, _ in CASES} == {f for f, a in ALLOWED.items() if set(REACHABLE) - a}
