"""Every FMI 3.0 function called in every state a co-simulation instance of ours reaches
(instantiated, initializationMode, stepMode, terminated), on both DLPM FMUs and the layer's test
model, through the real shared library (ctypes, no fmpy in between). The allowed-state table
below is transcribed independently from the FMI 3.0 standard (Co-Simulation, no event mode, no
clocks, no structural parameters), so it checks the layer's own mask table
(fmi3/src/state_machine.rs).

A call the standard does not allow in the state must return fmi3Error, log a message naming the
function and the state, and leave the instance in its state (a probe: a call never allowed logs
the state it found). A call allowed in the state but of a capability the description says is
off (directional derivatives, event mode, ...) must return fmi3Error saying "not provided". An
allowed, provided call must succeed."""
import ctypes
from ctypes import POINTER, byref, c_bool, c_char_p, c_double, c_int, c_size_t, c_uint32, c_uint64, c_void_p
import shutil
import tempfile
import weakref
import zipfile

import pytest
from fmpy import read_model_description

INST, INIT, STEP, TERM = "instantiated", "initializationMode", "stepMode", "terminated"
REACHABLE = [INST, INIT, STEP, TERM]
GET = {INIT, STEP, TERM}
SET = {INST, INIT, STEP}
LIVE = set(REACHABLE)
DERIV = {INIT, STEP, TERM}
TYPES = "Float32 Float64 Int8 UInt8 Int16 UInt16 Int32 UInt32 Int64 UInt64 Boolean String Binary".split()

# (allowed states, provided): from the standard's Co-Simulation state machine
ALLOWED = {
    "SetDebugLogging": (LIVE, True),
    "EnterInitializationMode": ({INST}, True),
    "ExitInitializationMode": ({INIT}, True),
    "EnterEventMode": ({STEP}, False),
    "Terminate": ({STEP}, True),
    "Reset": (LIVE, True),
    **{f"Get{t}": (GET, True) for t in TYPES},
    **{f"Set{t}": (SET, True) for t in TYPES},
    "GetClock": (set(), False), "SetClock": (set(), False),
    "GetNumberOfVariableDependencies": (DERIV, False),
    "GetVariableDependencies": (DERIV, False),
    "GetFMUState": (LIVE, True), "SetFMUState": (LIVE, True), "FreeFMUState": (LIVE, True),
    "SerializedFMUStateSize": (LIVE, True), "SerializeFMUState": (LIVE, True),
    "DeserializeFMUState": (LIVE, True),
    "GetDirectionalDerivative": (DERIV, False), "GetAdjointDerivative": (DERIV, False),
    "EnterConfigurationMode": ({INST, STEP}, False),
    "ExitConfigurationMode": (set(), False),
    **{f: (set(), False) for f in ["GetIntervalDecimal", "GetIntervalFraction", "GetShiftDecimal",
                                   "GetShiftFraction", "SetIntervalDecimal", "SetIntervalFraction",
                                   "SetShiftDecimal", "SetShiftFraction"]},
    "EvaluateDiscreteStates": (set(), False), "UpdateDiscreteStates": (set(), False),
    # Model Exchange and Scheduled Execution: no state of a co-simulation instance
    **{f: (set(), False) for f in ["EnterContinuousTimeMode", "CompletedIntegratorStep", "SetTime",
                                   "SetContinuousStates", "GetContinuousStateDerivatives",
                                   "GetEventIndicators", "GetContinuousStates",
                                   "GetNominalsOfContinuousStates", "GetNumberOfEventIndicators",
                                   "GetNumberOfContinuousStates", "ActivateModelPartition"]},
    "EnterStepMode": (set(), False),
    "GetOutputDerivatives": ({STEP, TERM}, False),
    "DoStep": ({STEP}, True),
}
# allowed, provided calls that move the instance to another state: each on an instance of its own
MOVES = {"EnterInitializationMode", "ExitInitializationMode", "Terminate", "Reset", "DoStep"}

LOGGER = ctypes.CFUNCTYPE(None, c_void_p, c_int, c_char_p, c_char_p)
FMI3_TYPES = {"Float64": c_double, "Int32": ctypes.c_int32, "Boolean": c_bool, "String": c_char_p}


class Lib:
    def __init__(self, fmu_path, name):
        self.dir = tempfile.mkdtemp()
        # the extracted FMU goes when this object does (or at exit): nothing left in the temp dir
        weakref.finalize(self, shutil.rmtree, self.dir, ignore_errors=True)
        with zipfile.ZipFile(fmu_path) as z:
            z.extractall(self.dir)
        self.dll = ctypes.CDLL(f"{self.dir}/binaries/x86_64-linux/{name}.so")
        self.md = read_model_description(str(fmu_path))
        d = self.dll
        d.fmi3InstantiateCoSimulation.restype = c_void_p
        d.fmi3InstantiateCoSimulation.argtypes = [c_char_p, c_char_p, c_char_p, c_bool, c_bool, c_bool, c_bool,
                                                  c_void_p, c_size_t, c_void_p, LOGGER, c_void_p]
        d.fmi3FreeInstance.argtypes = [c_void_p]
        d.fmi3EnterInitializationMode.argtypes = [c_void_p, c_bool, c_double, c_double, c_bool, c_double]
        d.fmi3DoStep.argtypes = [c_void_p, c_double, c_double, c_bool, POINTER(c_bool), POINTER(c_bool),
                                 POINTER(c_bool), POINTER(c_double)]
        d.fmi3SetTime.argtypes = [c_void_p, c_double]
        d.fmi3ActivateModelPartition.argtypes = [c_void_p, c_uint32, c_double]
        d.fmi3CompletedIntegratorStep.argtypes = [c_void_p, c_bool, POINTER(c_bool), POINTER(c_bool)]
        self.log = []
        self._logger = LOGGER(lambda env, status, cat, msg: self.log.append(msg.decode()))
        # per type: a variable settable in instantiated, initialization and step mode (an input or
        # a tunable parameter), with its size and start values
        self.settable = {}
        self.readable = {}
        for v in self.md.modelVariables:
            n = int(v.dimensions[0].start) if v.dimensions else 1
            self.readable.setdefault(v.type, (v.valueReference, n))
            if v.causality == "input" or (v.causality == "parameter" and v.variability == "tunable"):
                start = v.start.split() if isinstance(v.start, str) and v.type != "String" else [v.start]
                self.settable.setdefault(v.type, (v.valueReference, n, start))

    def new(self):
        c = self.dll.fmi3InstantiateCoSimulation(b"m", self.md.guid.encode(), f"{self.dir}/resources/".encode(),
                                                 False, False, False, False, None, 0, None, self._logger, None)
        assert c, self.log
        return c_void_p(c)

    def drive(self, c, state):
        d = self.dll
        if state in (INIT, STEP, TERM):
            assert d.fmi3EnterInitializationMode(c, False, 0.0, 0.0, False, 0.0) == 0, self.log
        if state in (STEP, TERM):
            assert d.fmi3ExitInitializationMode(c) == 0, self.log
        if state == TERM:
            assert d.fmi3Terminate(c) == 0, self.log

    def state_of(self, c):
        """The state the instance is in, from the refusal of a call no state allows."""
        self.log.clear()
        assert self.dll.fmi3ExitConfigurationMode(c) == 3
        msg = self.log[-1]
        return msg.split("not allowed in state ")[1].split(" ")[0]

    def call(self, c, name):
        d = self.dll
        f = getattr(d, "fmi3" + name)
        f.restype = c_int
        buf = (c_double * 64)()
        b = (c_bool * 4)()
        sizes = (c_size_t * 4)()
        u64 = (c_uint64 * 4)()
        ints = (c_int * 4)()
        vr0 = (c_uint32 * 1)(0)
        if name.startswith(("Get", "Set")) and name[3:] in TYPES:
            t = name[3:]
            setting = name.startswith("Set")
            if t in FMI3_TYPES and (t in self.settable if setting else t in self.readable):
                if setting:
                    vr, n, start = self.settable[t]
                    conv = {"Float64": float, "Int32": int, "Boolean": lambda s: s in ("true", "1", True),
                            "String": lambda s: (s or "").encode()}[t]
                    values = (FMI3_TYPES[t] * n)(*[conv(x) for x in start])
                else:
                    vr, n = self.readable[t]
                    values = (FMI3_TYPES[t] * n)()
                return f(c, (c_uint32 * 1)(vr), c_size_t(1), values, c_size_t(n))
            if t == "Binary":
                return f(c, vr0, c_size_t(0), sizes, buf, c_size_t(0))
            # no variable of the type: nothing to move, the state machine still decides
            return f(c, vr0, c_size_t(0), buf, c_size_t(0))
        if name in ("GetFMUState", "SetFMUState", "FreeFMUState", "SerializedFMUStateSize",
                    "SerializeFMUState", "DeserializeFMUState"):
            s = c_void_p()
            d.fmi3GetFMUState.restype = c_int
            if name == "GetFMUState":
                return d.fmi3GetFMUState(c, byref(s))
            assert d.fmi3GetFMUState(c, byref(s)) == 0, self.log
            size = c_size_t()
            if name == "SetFMUState":
                return d.fmi3SetFMUState(c, s)
            if name == "FreeFMUState":
                return d.fmi3FreeFMUState(c, byref(s))
            if name == "SerializedFMUStateSize":
                return d.fmi3SerializedFMUStateSize(c, s, byref(size))
            assert d.fmi3SerializedFMUStateSize(c, s, byref(size)) == 0
            data = (ctypes.c_uint8 * size.value)()
            if name == "SerializeFMUState":
                return d.fmi3SerializeFMUState(c, s, data, size)
            assert d.fmi3SerializeFMUState(c, s, data, size) == 0
            t = c_void_p()
            return d.fmi3DeserializeFMUState(c, data, size, byref(t))
        calls = {
            "SetDebugLogging": lambda: f(c, c_bool(True), c_size_t(0), None),
            "EnterInitializationMode": lambda: f(c, False, 0.0, 0.0, False, 0.0),
            "DoStep": lambda: f(c, 0.0, 1e-4, False, b, ctypes.cast(ctypes.byref(b, 1), POINTER(c_bool)),
                                ctypes.cast(ctypes.byref(b, 2), POINTER(c_bool)), buf),
            "GetClock": lambda: f(c, vr0, c_size_t(0), b),
            "SetClock": lambda: f(c, vr0, c_size_t(0), b),
            "GetNumberOfVariableDependencies": lambda: f(c, c_uint32(0), sizes),
            "GetVariableDependencies": lambda: f(c, c_uint32(0), sizes, vr0, sizes, ints, c_size_t(0)),
            "GetDirectionalDerivative": lambda: f(c, vr0, c_size_t(1), vr0, c_size_t(1), buf, c_size_t(1), buf, c_size_t(1)),
            "GetAdjointDerivative": lambda: f(c, vr0, c_size_t(1), vr0, c_size_t(1), buf, c_size_t(1), buf, c_size_t(1)),
            "GetIntervalDecimal": lambda: f(c, vr0, c_size_t(0), buf, ints),
            "GetIntervalFraction": lambda: f(c, vr0, c_size_t(0), u64, u64, ints),
            "GetShiftDecimal": lambda: f(c, vr0, c_size_t(0), buf),
            "GetShiftFraction": lambda: f(c, vr0, c_size_t(0), u64, u64),
            "SetIntervalDecimal": lambda: f(c, vr0, c_size_t(0), buf),
            "SetIntervalFraction": lambda: f(c, vr0, c_size_t(0), u64, u64),
            "SetShiftDecimal": lambda: f(c, vr0, c_size_t(0), buf),
            "SetShiftFraction": lambda: f(c, vr0, c_size_t(0), u64, u64),
            "UpdateDiscreteStates": lambda: f(c, b, b, b, b, b, buf),
            "CompletedIntegratorStep": lambda: f(c, True, b, b),
            "SetTime": lambda: f(c, 0.0),
            "SetContinuousStates": lambda: f(c, buf, c_size_t(0)),
            "GetContinuousStateDerivatives": lambda: f(c, buf, c_size_t(0)),
            "GetEventIndicators": lambda: f(c, buf, c_size_t(0)),
            "GetContinuousStates": lambda: f(c, buf, c_size_t(0)),
            "GetNominalsOfContinuousStates": lambda: f(c, buf, c_size_t(0)),
            "GetNumberOfEventIndicators": lambda: f(c, sizes),
            "GetNumberOfContinuousStates": lambda: f(c, sizes),
            "GetOutputDerivatives": lambda: f(c, vr0, c_size_t(1), ints, buf, c_size_t(1)),
            "ActivateModelPartition": lambda: f(c, 0, 0.0),
        }
        return calls[name]() if name in calls else f(c)


@pytest.mark.parametrize("name", ["DLPMPlant", "DLPMController", "Dahlquist"])
def test_every_fmi3_function_in_every_reached_state(dist_dir, name):
    lib = Lib(dist_dir / "fmi3" / f"{name}.fmu", name)
    counts = {"refused (state)": 0, "refused (not provided)": 0, "succeeded": 0}
    for state in REACHABLE:
        c = lib.new()
        lib.drive(c, state)
        for func, (allowed, provided) in ALLOWED.items():
            ok = state in allowed and provided
            if ok and func in MOVES:
                continue
            lib.log.clear()
            status = lib.call(c, func)
            if ok:
                assert status == 0, (func, state, lib.log)
                counts["succeeded"] += 1
            elif state in allowed:
                assert status == 3, (func, state, status)
                assert any(f"fmi3{func}: not provided" in m for m in lib.log), (func, state, lib.log)
                counts["refused (not provided)"] += 1
            else:
                assert status == 3, (func, state, status)
                assert any(f"fmi3{func}" in m and f"state {state}" in m for m in lib.log), (func, state, lib.log)
                counts["refused (state)"] += 1
            assert lib.state_of(c) == state, (func, state, lib.log)
        lib.dll.fmi3FreeInstance(c)
        # the allowed calls that leave the state, each on an instance of its own
        for func in sorted(f for f, (a, p) in ALLOWED.items() if p and f in MOVES and state in a):
            c = lib.new()
            lib.drive(c, state)
            assert lib.call(c, func) == 0, (func, state, lib.log)
            after = lib.state_of(c)
            assert after == {"EnterInitializationMode": INIT, "ExitInitializationMode": STEP,
                             "Terminate": TERM, "Reset": INST, "DoStep": STEP}[func], (func, state, after)
            counts["succeeded"] += 1
            lib.dll.fmi3FreeInstance(c)
    # a normal run afterwards
    c = lib.new()
    lib.drive(c, STEP)
    b, t = (c_bool * 3)(), c_double()
    for k in range(10):
        assert lib.dll.fmi3DoStep(c, k * 1e-4, 1e-4, False, b, ctypes.cast(ctypes.byref(b, 1), POINTER(c_bool)),
                                  ctypes.cast(ctypes.byref(b, 2), POINTER(c_bool)), byref(t)) == 0, lib.log
    assert t.value == pytest.approx(1e-3) and not any(b)
    lib.dll.fmi3FreeInstance(c)
    print(f"{name}: {counts}")
    assert sum(counts.values()) == len(ALLOWED) * len(REACHABLE)


def test_the_table_covers_every_function_of_the_header_that_takes_an_instance():
    # fmi3Functions.h has 75 functions; GetVersion, the three Instantiate and FreeInstance take
    # no instance to be in a state (they are checked by the other tests).
    assert len(ALLOWED) == 70


def test_an_fmi2_component_is_not_an_fmi3_instance(dist_dir):
    """Both ABIs are in one library: a handle of one is refused by the other, not used."""
    lib = Lib(dist_dir / "fmi3" / "Dahlquist.fmu", "Dahlquist")
    d = lib.dll
    cb = (c_void_p * 5)(ctypes.cast(lib._logger, c_void_p))
    md2 = read_model_description(str(dist_dir / "Dahlquist.fmu"))
    d.fmi2Instantiate.restype = c_void_p
    d.fmi2Instantiate.argtypes = [c_char_p, c_int, c_char_p, c_char_p, c_void_p, c_int, c_int]
    c2 = d.fmi2Instantiate(b"m2", 1, md2.guid.encode(), None, ctypes.addressof(cb), 0, 0)
    assert c2
    d.fmi3Terminate.restype = c_int
    assert d.fmi3Terminate(c_void_p(c2)) == 3
    assert d.fmi3ExitConfigurationMode(c_void_p(c2)) == 3
    d.fmi2FreeInstance.argtypes = [c_void_p]
    d.fmi2FreeInstance(c2)
