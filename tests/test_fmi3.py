"""The FMI 3.0 FMUs (dist/fmi3/): fmpy's validation, a closed loop through fmpy's FMU3Slave that
gives the FMI 2.0 pair's outputs bit for bit, FMU states and their serialisation, and the
refusals of the array interface (NaN, out of range, wrong nValues, an element's reference)."""
import struct

import pytest
from fmpy.fmi3 import FMU3Slave  # noqa: F401  (the interface under test)
from fmpy.validation import validate_fmu

from fmu_util import Slave, Slave3

PLANT_OUT = ["y", "zaux", "q", "qf", "W", "Ff", "gap"]
CTRL_OUT = ["i", "sel", "qhat", "r", "What", "Ffhat"]


def eff(v, attr):
    """An attribute of a variable or, when it has none, of its declared type (FMI 2.0 puts unit
    and range on the type here, FMI 3.0 the range on the variable)."""
    x = getattr(v, attr)
    if x is None and v.declaredType is not None:
        x = getattr(v.declaredType, attr, None)
    return None if x is None else str(x)


def bits(xs):
    """Floats as their bit patterns (so that -0.0 != 0.0 and NaN == NaN: bit identity)."""
    return [struct.unpack("<q", struct.pack("<d", float(x)))[0] if isinstance(x, float) else x for x in xs]


@pytest.mark.parametrize("name", ["DLPMPlant", "DLPMController", "Dahlquist"])
def test_fmpy_validates_the_fmi3_fmu(dist_dir, name):
    assert validate_fmu(str(dist_dir / "fmi3" / f"{name}.fmu")) == []


def test_the_fmi3_interface_is_the_fmi2_one_with_arrays(dist_dir):
    """Same parameters (reference, unit, range, start), and every FMI 2.0 array `a[1]..a[n]`
    is the FMI 3.0 array `a` of size n at a[1]'s value reference."""
    from fmpy import read_model_description

    for name in ["DLPMPlant", "DLPMController"]:
        md2 = read_model_description(str(dist_dir / f"{name}.fmu"))
        md3 = read_model_description(str(dist_dir / "fmi3" / f"{name}.fmu"))
        v3 = {v.name: v for v in md3.modelVariables}
        assert v3["time"].causality == "independent"
        arrays = {}
        for v in md2.modelVariables:
            base, _, idx = v.name.partition("[")
            if idx:
                arrays.setdefault(base, []).append(v)
                continue
            w = v3[v.name]
            key = lambda x: (x.valueReference, x.causality, x.variability, x.initial, str(x.start),
                             *(eff(x, a) for a in ("unit", "min", "max")))
            assert key(w) == key(v), v.name
            assert w.description == v.description
        for base, elems in arrays.items():
            w = v3[base]
            assert int(w.dimensions[0].start) == len(elems)
            assert w.valueReference == elems[0].valueReference
            assert {w.causality} == {e.causality for e in elems}
            assert {"Real": "Float64", "Integer": "Int32"}[elems[0].type] == w.type
            units = {eff(e, "unit") for e in elems}
            assert eff(w, "unit") == (units.pop() if len(units) == 1 else None), base
            for a in ("min", "max"):
                assert {eff(w, a)} == {eff(e, a) for e in elems}, (base, a)
        arrays3 = {n for n, v in v3.items() if v.dimensions}
        assert arrays3 >= ({"i", "sel", "y", "zaux", "q", "qf", "W", "Ff"} if name == "DLPMPlant"
                           else {"y", "i", "sel", "qhat", "r", "What", "Ffhat"}), name


class Pair:
    def close(self):
        self.p.close()
        self.c.close()


class Pair2(Pair):
    def __init__(self, dist_dir):
        self.p = Slave(dist_dir / "DLPMPlant.fmu", "plant2")
        self.c = Slave(dist_dir / "DLPMController.fmu", "ctrl2")
        self.idx = lambda s, n, k: [s.vr[f"{n}[{j}]"] for j in range(1, k + 1)]

    def start(self, plant, ctrl):
        for s, params in ((self.p, plant), (self.c, ctrl)):
            s.fmu.setupExperiment(startTime=0.0)
            for k, v in params.items():
                s.set(k, v)
            s.fmu.enterInitializationMode()
        self.p.fmu.exitInitializationMode()
        self.c.fmu.setReal(self.idx(self.c, "y", 9), self.p.fmu.getReal(self.idx(self.p, "y", 9)))
        self.c.fmu.exitInitializationMode()

    def outputs(self):
        out = {}
        for s, names in ((self.p, PLANT_OUT), (self.c, CTRL_OUT)):
            for n in names:
                if n in s.vr:
                    out[n] = s.fmu.getReal([s.vr[n]])
                elif n == "sel":
                    out[n] = s.fmu.getInteger(self.idx(s, n, 40))
                else:
                    k = sum(1 for x in s.vr if x.startswith(n + "["))
                    out[n] = s.fmu.getReal(self.idx(s, n, k))
        return out

    def step(self, t, h, out):
        self.c.fmu.setReal(self.idx(self.c, "y", 9), out["y"])
        self.p.fmu.setReal(self.idx(self.p, "i", 40), out["i"])
        self.p.fmu.setInteger(self.idx(self.p, "sel", 40), out["sel"])
        self.c.fmu.doStep(t, h)
        self.p.fmu.doStep(t, h)


class Pair3(Pair):
    def __init__(self, dist_dir):
        self.p = Slave3(dist_dir / "fmi3" / "DLPMPlant.fmu", "plant3")
        self.c = Slave3(dist_dir / "fmi3" / "DLPMController.fmu", "ctrl3")

    def start(self, plant, ctrl):
        for s, params in ((self.p, plant), (self.c, ctrl)):
            for k, v in params.items():
                s.set(k, v)
            s.fmu.enterInitializationMode(startTime=0.0)
        self.p.fmu.exitInitializationMode()
        self.c.set("y", self.p.get("y"))
        self.c.fmu.exitInitializationMode()

    def outputs(self):
        return {n: s.get(n) for s, names in ((self.p, PLANT_OUT), (self.c, CTRL_OUT)) for n in names}

    def step(self, t, h, out):
        # one call per array: what FMI 3.0 gives a master over FMI 2.0
        self.c.set("y", out["y"])
        self.p.set("i", out["i"])
        self.p.set("sel", out["sel"])
        for s in (self.c, self.p):
            event, terminate, early, last = s.fmu.doStep(t, h)
            assert (event, terminate, early) == (False, False, False)
            assert last == t + h


def test_closed_loop_fmi3_equals_fmi2_bit_for_bit(dist_dir):
    """Both pairs, Jacobi (outputs at t_k read from both, then exchanged, then the controller's
    and the plant's steps), 400 steps of 100 us at y = -20 mm: every output of both FMUs at every
    communication point is the same double (or integer)."""
    plant, ctrl = {"y0": -0.02}, {"y_ref": -0.02}
    a, b = Pair2(dist_dir), Pair3(dist_dir)
    try:
        a.start(plant, ctrl)
        b.start(plant, ctrl)
        h, n = 1e-4, 400
        compared = 0
        for k in range(n + 1):
            oa, ob = a.outputs(), b.outputs()
            for name in PLANT_OUT + CTRL_OUT:
                assert bits(oa[name]) == bits(ob[name]), (k, name)
                compared += len(oa[name])
            if k == n:
                break
            a.step(k * h, h, oa)
            b.step(k * h, h, ob)
        # the loop did something: the plate moved and the controller drove currents
        assert max(abs(x) for x in ob["i"]) > 0.1
        print(f"{n} steps, {compared} values compared, all bit-identical; gap {ob['gap'][0] * 1e3:.6f} mm")
    finally:
        a.close()
        b.close()


def test_fmu_state_round_trip_and_serialisation_are_bit_identical(dist_dir):
    """Save after 20 steps, run 30 more, restore (from the state, and from its serialised bytes
    in a fresh instance), run the same 30: the same outputs bit for bit; serialising a state twice
    gives the same bytes."""
    s = Slave3(dist_dir / "fmi3" / "DLPMPlant.fmu")
    fresh = None
    try:
        s.init()
        # currents that move the plate (the free fall alone is smooth and small)
        s.set("i", [0.5 * ((k % 5) - 2) for k in range(40)])
        h = 1e-4
        for k in range(20):
            s.fmu.doStep(k * h, h)
        state = s.fmu.getFMUState()
        blob = s.fmu.serializeFMUState(state)
        assert s.fmu.serializeFMUState(state) == blob

        def run(fmu_slave, t0):
            trace = []
            for k in range(30):
                fmu_slave.fmu.doStep(t0 + k * h, h)
                trace.append(bits(fmu_slave.get("y") + fmu_slave.get("q") + fmu_slave.get("qf")))
            return trace

        first = run(s, 20 * h)
        s.fmu.setFMUState(state)
        assert run(s, 20 * h) == first
        fresh = Slave3(dist_dir / "fmi3" / "DLPMPlant.fmu", "fresh")
        restored = fresh.fmu.deserializeFMUState(blob)
        fresh.fmu.setFMUState(restored)
        assert fresh.fmu.serializeFMUState(restored) == blob
        assert run(fresh, 20 * h) == first
        fresh.fmu.freeFMUState(restored)
        s.fmu.freeFMUState(state)
        print(f"serialised state: {len(blob)} bytes")
    finally:
        s.close()
        if fresh:
            fresh.close()


def test_bad_values_are_refused_with_a_message_and_change_nothing(dist_dir):
    import ctypes
    from ctypes import c_double, c_int32, c_size_t, c_uint32

    s = Slave3(dist_dir / "fmi3" / "DLPMPlant.fmu")
    try:
        s.init()
        dll, inst = s.fmu.dll, s.fmu.component
        f = dll.fmi3SetFloat64
        f.restype = ctypes.c_int
        f.argtypes = [ctypes.c_void_p, ctypes.POINTER(c_uint32), c_size_t, ctypes.POINTER(c_double), c_size_t]
        before = s.get("i")
        vr_i = (c_uint32 * 1)(s.vr["i"])

        def refused(vr, values, n_values, *words):
            s.rec.messages.clear()
            vals = (c_double * len(values))(*values)
            assert f(inst, vr, len(vr), vals, n_values) == 3
            m = s.rec.last()
            assert "fmi3SetFloat64" in m and all(w in m for w in words), m
            assert s.get("i") == before

        currents = [0.0] * 40
        refused(vr_i, currents[:39] + [float("nan")], 40, "`i[40]`", "finite", "NaN")
        refused(vr_i, currents[:3] + [12.5] + currents[4:], 40, "`i[4]` = 12.5", "maximum 10 A")
        refused(vr_i, currents, 39, "nValues = 39", "40 values")
        refused((c_uint32 * 1)(s.vr["i"] + 3), [1.0], 1, "element 4 of the array `i`", f"value reference {s.vr['i']}")
        refused((c_uint32 * 1)(s.vr["sel"]), [1.0] * 40, 40, "is Int32 `sel`, not Float64")
        refused((c_uint32 * 1)(s.vr["time"]), [0.0], 1, "`time`")
        refused((c_uint32 * 1)(987654), [0.0], 1, "unknown value reference 987654")
        g = dll.fmi3SetInt32
        g.restype = ctypes.c_int
        assert g(inst, (c_uint32 * 1)(s.vr["sel"]), c_size_t(1), (c_int32 * 40)(*([5] * 40)), c_size_t(40)) == 3
        assert "`sel[1]` = 5 is above its maximum 4" in s.rec.last(), s.rec.last()
        # time is readable as a Float64
        assert s.fmu.getFloat64([s.vr["time"]]) == [0.0]
        s.fmu.doStep(0.0, 1e-4)
        assert s.fmu.getFloat64([s.vr["time"]]) == [1e-4]
    finally:
        s.close()


def test_after_a_failed_step_only_what_the_standard_allows_remains(dist_dir):
    """A step the model refuses (at y = -10 mm the nominal switching of the stator centre drives a
    coil copy outside the coupling tables) returns fmi3Error with the model's reason; then the
    instance refuses stepping, setting and terminating, still serves its values and FMU states,
    and fmi3Reset brings it back."""
    import ctypes

    s = Slave3(dist_dir / "fmi3" / "DLPMPlant.fmu")
    try:
        s.init(y0=-0.01)
        dll, inst = s.fmu.dll, s.fmu.component
        b, t = (ctypes.c_bool * 3)(), ctypes.c_double()
        dll.fmi3DoStep.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_bool] + \
            [ctypes.POINTER(ctypes.c_bool)] * 3 + [ctypes.POINTER(ctypes.c_double)]
        step = lambda: dll.fmi3DoStep(inst, 0.0, 1e-4, False, b, ctypes.cast(ctypes.byref(b, 1), ctypes.POINTER(ctypes.c_bool)),
                                      ctypes.cast(ctypes.byref(b, 2), ctypes.POINTER(ctypes.c_bool)), ctypes.byref(t))
        assert step() == 3
        assert "coupling tables" in s.rec.last(), s.rec.last()
        assert t.value == 0.0  # lastSuccessfulTime: where the failed step started
        for call in (step, lambda: dll.fmi3Terminate(inst),
                     lambda: dll.fmi3SetFloat64(inst, (ctypes.c_uint32 * 1)(s.vr["i"]), 1, (ctypes.c_double * 40)(), 40)):
            s.rec.messages.clear()
            assert call() == 3
            assert "not allowed in state error" in s.rec.last(), s.rec.last()
        assert len(s.get("y")) == 9
        state = s.fmu.getFMUState()
        s.fmu.freeFMUState(state)
        s.fmu.reset()
        s.init()
        s.fmu.doStep(0.0, 1e-4)
    finally:
        s.close()
