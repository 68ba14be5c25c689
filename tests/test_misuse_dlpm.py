"""DLPM-specific misuse of DLPMPlant and DLPMController through their real shared libraries
(fmpy only loads the .so and instantiates; every misuse below is a direct C call whose status
is read back): amplifier currents and interferometer readings that are NaN, ±Inf or absurd on
every input, `sel` out of range on every input, values through a function of the wrong type,
outputs and fixed parameters set after initialisation, parameters out of range at
initialisation (negative mass, a gap outside the coupling tables, a missing or malformed config
file, a negative seed, out-of-range set-points), communication steps that are not a multiple
of the controller's T_s, and steps spanning more samples than one call may compute.

Each case asserts the documented status, a log message naming what was wrong (the variable,
key or file, and the bound or the value), and that the process is alive (the test goes on);
the run that follows is bit-identical to the same run without the misuse (set-level cases:
in the same instance, from a saved FMU state; initialisation cases: after fmi2Reset).

The counts per FMU are printed (`-s`) and stated in docs/fuzzing.md ("Misuse, determinism,
no data lost")."""
import math
import pathlib
from ctypes import byref, c_char_p, c_double, c_int, c_size_t, c_uint, c_void_p

import pytest

from fmu_util import Slave

OK, ERROR = 0, 3
NAN, INF = float("nan"), float("inf")
TS = 1e-4
CTYPE = {"Real": c_double, "Integer": c_int, "Boolean": c_int, "String": c_char_p}
SETTER = {t: f"fmi2Set{t}" for t in CTYPE}


class Raw:
    """One instance; calls go straight to the exported C functions (statuses, not exceptions)."""

    def __init__(self, fmu_path, name):
        self.s = Slave(fmu_path, name)
        self.d = self.s.fmu.dll
        self.c = self.s.fmu.component
        self.vr, self.var = self.s.vr, self.s.var
        self.n_cases = 0

    def set(self, func_type, names, values):
        """fmi2Set<func_type> of `values` on the variables `names` (of any declared type)."""
        n = len(names)
        vr = (c_uint * n)(*[self.vr[k] for k in names])
        ct = CTYPE[func_type]
        vals = [v.encode() if isinstance(v, str) else v for v in values]
        return getattr(self.d, SETTER[func_type])(self.c, vr, c_size_t(n), (ct * n)(*vals))

    def reals(self, names):
        n = len(names)
        out = (c_double * n)()
        assert self.d.fmi2GetReal(self.c, (c_uint * n)(*[self.vr[k] for k in names]), c_size_t(n), out) == OK
        return list(out)

    def integers(self, names):
        n = len(names)
        out = (c_int * n)()
        assert self.d.fmi2GetInteger(self.c, (c_uint * n)(*[self.vr[k] for k in names]), c_size_t(n), out) == OK
        return list(out)

    def step(self, t, h):
        return self.d.fmi2DoStep(self.c, c_double(t), c_double(h), 1)

    def init(self, **params):
        """setupExperiment, the parameters (each set must succeed), enter and exit
        initialisation; returns exitInitializationMode's status."""
        assert self.d.fmi2SetupExperiment(self.c, 0, c_double(0.0), c_double(0.0), 0, c_double(0.0)) == OK
        for k, v in params.items():
            assert self.set(self.var[k].type, [k], [v]) == OK, (k, v, self.log())
        assert self.d.fmi2EnterInitializationMode(self.c) == OK
        return self.d.fmi2ExitInitializationMode(self.c)

    def reset(self):
        assert self.d.fmi2Reset(self.c) == OK

    def get_state(self):
        st = c_void_p()
        assert self.d.fmi2GetFMUstate(self.c, byref(st)) == OK
        return st

    def set_state(self, st):
        assert self.d.fmi2SetFMUstate(self.c, st) == OK

    def log(self):
        m = [text for (_, _, text) in self.s.rec.messages]
        self.s.rec.clear()
        return m

    def expect(self, what, status, want, *needles):
        """One misuse case: the status, and one log message containing every needle."""
        log = self.log()
        assert status == want, (what, status, log)
        assert any(all(n in m for n in needles) for m in log), (what, needles, log)
        self.n_cases += 1

    def close(self):
        self.d.fmi2FreeInstance(self.c)


def names(base, n):
    return [f"{base}[{k}]" for k in range(1, n + 1)]


def outputs(fmu):
    return [v.name for v in fmu.s.md.modelVariables if v.causality == "output" and v.type == "Real"]


def misuse_of_types_and_fixed_parameters(fmu, wrong_types, fixed):
    """Values through the setter of another type; each parameter set after initialisation."""
    for name, func_type, value in wrong_types:
        st = fmu.set(func_type, [name], [value])
        fmu.expect(f"fmi2Set{func_type}({name})", st, ERROR, f"`{name}`", f"not a {func_type}")
    for name, value in fixed:
        st = fmu.set(fmu.var[name].type, [name], [value])
        fmu.expect(f"{name} after init", st, ERROR, f"`{name}`", "cannot be set in state stepComplete")


@pytest.fixture(scope="module")
def dist(dist_dir):
    return pathlib.Path(dist_dir)


def test_plant_refuses_bad_currents_sel_types_and_fixed_parameters_and_runs_on_bit_identically(dist):
    p = Raw(dist / "DLPMPlant.fmu", "plant")
    try:
        # Realism on and the seeded interferometer noise on (the noise stream is part of the
        # state, so the comparison below also checks that refused calls draw no noise).
        assert p.init(realism=1) == OK
        s0 = p.get_state()
        i_names, sel_names, out = names("i", 40), names("sel", 40), outputs(p)
        currents = [0.2 * math.sin(k + 1.0) for k in range(40)]
        sel = p.integers(sel_names)

        def run(n_steps, misuse=None):
            rows, t = [], 0.0
            for k in range(n_steps):
                assert p.set("Real", i_names, currents) == OK
                if misuse is not None and k == 1:
                    misuse()
                    # Refused values were not written.
                    assert p.reals(i_names) == currents and p.integers(sel_names) == sel
                assert p.step(t, TS) == OK, p.log()
                rows.append(p.reals(out))
                t += TS
            return rows

        reference = run(4)
        p.set_state(s0)

        def misuse():
            for name in i_names:
                for v in (NAN, INF, -INF):
                    p.expect(f"{name} = {v}", p.set("Real", [name], [v]), ERROR, f"`{name}`", "finite")
                p.expect(f"{name} = 1e9", p.set("Real", [name], [1e9]), ERROR, f"`{name}`", "above its maximum")
            for name in sel_names:
                p.expect(f"{name} = -1", p.set("Integer", [name], [-1]), ERROR, f"`{name}`", "below its minimum")
                for v in (5, 1000000):
                    p.expect(f"{name} = {v}", p.set("Integer", [name], [v]), ERROR, f"`{name}`", "above its maximum")
            # All 40 currents in one call, one of them NaN: none is written.
            bad = list(currents)
            bad[16] = NAN
            p.expect("i[1..40] with i[17] NaN", p.set("Real", i_names, bad), ERROR, "`i[17]`", "finite")
            misuse_of_types_and_fixed_parameters(
                p,
                wrong_types=[("sel[1]", "Real", 2.5), ("i[1]", "Integer", 2), ("seed", "Boolean", 1),
                             ("realism", "Real", 0.5), ("x0", "String", "0.01"), ("config", "Integer", 1)],
                fixed=[("x0", 0.01), ("y0", 0.01), ("z0", 0.008), ("noise_lifm", 0.0), ("zeta", 0.02),
                       ("seed", 7), ("realism", 0), ("config", "other.json")],
            )

        after = run(4, misuse)
        assert after == reference
        # A step that is not a multiple of the controller's T_s: the plant propagates exactly
        # for any step size (docs/design.md §3.4), so 0.37 T_s + 0.63 T_s is two normal steps and
        # ends where one T_s step ends. From the state after the run above, where the
        # amplifiers (5 kHz, first order) have settled on the held currents: while they
        # still move, the mechanics get each step's average current, and two sub-steps time
        # the force more finely than one (1.1e-9 m apart from s0, where the currents start at 0).
        s4, t4 = p.get_state(), 4 * TS
        assert p.step(t4, 0.37 * TS) == OK and p.step(t4 + 0.37 * TS, 0.63 * TS) == OK, p.log()
        assert all(math.isfinite(v) for v in p.reals(out))
        q_split = p.reals(names("q", 6))
        p.set_state(s4)
        assert p.step(t4, TS) == OK, p.log()
        q_whole = p.reals(names("q", 6))
        split_error_m = max(abs(a - b) for a, b in zip(q_split, q_whole))
        assert split_error_m < 1e-12
        p.n_cases += 1
        print(f"DLPMPlant: {p.n_cases} DLPM-specific misuse cases at the set/step level refused; "
              f"0.37 + 0.63 T_s vs T_s: {split_error_m:.1e} m")
    finally:
        p.close()


def test_plant_refuses_bad_parameters_at_initialisation_naming_them_and_runs_normally_after_reset(dist, tmp_path):
    malformed = tmp_path / "malformed.json"
    malformed.write_text("{")
    missing = tmp_path / "no_such_file.json"
    negative_mass = tmp_path / "negative_mass.json"
    negative_mass.write_text('{"realism": {"corner_mass_kg": -0.02}}')
    negative_modulus = tmp_path / "negative_modulus.toml"
    negative_modulus.write_text("[realism]\nmodulus_factor = -1.0\n")
    p = Raw(dist / "DLPMPlant.fmu", "plant")
    try:
        out = outputs(p)
        z_nominal = float(p.var["z0"].start)

        def valid_run():
            assert p.init() == OK, p.log()
            rows = []
            for k in range(3):
                assert p.step(k * TS, TS) == OK, p.log()
                rows.append(p.reals(out))
            p.reset()
            return rows

        reference = valid_run()
        at_init = [
            ({"config": str(malformed)}, [str(malformed), "EOF while parsing"]),
            ({"config": str(missing)}, [str(missing), "does not exist"]),
            ({"config": str(tmp_path)}, [str(tmp_path)]),
            ({"config": str(negative_mass)}, ["realism.corner_mass_kg", "-0.02"]),
            ({"config": str(negative_modulus)}, ["realism.modulus_factor", "-1"]),
            ({"seed": -3}, ["seed", "-3"]),
            # 4 mm above nominal: a 5 mm air gap, inside z0's declared range but above the
            # coupling tables' gap range.
            ({"z0": z_nominal + 0.004}, ["z0", "outside the coupling tables", "Δz"]),
        ]
        for params, needles in at_init:
            p.expect(f"init with {params}", p.init(**params), ERROR, *needles)
            p.reset()
        # Out of the declared range: refused when set, the default kept, initialisation goes on.
        assert p.d.fmi2SetupExperiment(p.c, 0, c_double(0.0), c_double(0.0), 0, c_double(0.0)) == OK
        for name, v, needle in [("x0", 1.0, "above its maximum"), ("y0", -1.0, "below its minimum"),
                                ("z0", -0.01, "below its minimum"), ("noise_lifm", -1.0, "below its minimum"),
                                ("zeta", 1.5, "above its maximum"), ("zeta", NAN, "finite")]:
            p.expect(f"{name} = {v}", p.set("Real", [name], [v]), ERROR, f"`{name}`", needle)
        p.reset()
        assert valid_run() == reference
        print(f"DLPMPlant: {p.n_cases} DLPM-specific misuse cases at initialisation refused")
    finally:
        p.close()


@pytest.fixture(scope="module")
def y_rest(dist):
    """Interferometer readings of the plate at rest at nominal levitation, from the plant."""
    p = Raw(dist / "DLPMPlant.fmu", "plant")
    try:
        assert p.init(noise_lifm=0.0, realism=0) == OK
        return p.reals(names("y", 9))
    finally:
        p.close()


def test_controller_refuses_bad_readings_types_outputs_fixed_parameters_and_huge_steps_and_runs_on_bit_identically(dist, y_rest):
    c = Raw(dist / "DLPMController.fmu", "controller")
    try:
        assert c.init() == OK
        s0 = c.get_state()
        y_names, out = names("y", 9), outputs(c)

        def run(n_steps, misuse=None):
            rows, t = [], 0.0
            for k in range(n_steps):
                assert c.set("Real", y_names, y_rest) == OK
                if misuse is not None and k == 1:
                    misuse()
                    assert c.reals(y_names) == y_rest
                assert c.step(t, TS) == OK, c.log()
                rows.append(c.reals(out) + [float(v) for v in c.integers(names("sel", 40))])
                t += TS
            return rows

        reference = run(4)
        c.set_state(s0)

        def misuse():
            for name in y_names:
                for v in (NAN, INF, -INF):
                    c.expect(f"{name} = {v}", c.set("Real", [name], [v]), ERROR, f"`{name}`", "finite")
            misuse_of_types_and_fixed_parameters(
                c,
                wrong_types=[("y[1]", "Integer", 1), ("commutation", "Real", 1.5), ("dist_coil", "Boolean", 1),
                             ("ff_oa", "Real", 0.5), ("bandwidth", "String", "9.5"), ("config", "Real", 1.0)],
                fixed=[("nf_ctrl", 2),
                       ("dist_coil", 11), ("bandwidth", 12.0), ("x_ref", 0.01), ("y_ref", 0.01),
                       ("z_ref", 0.0079), ("traj_dx", 0.1), ("v_max", 0.04), ("a_max", 0.5), ("j_max", 50.0),
                       ("s_max", 5000.0), ("t_move", 0.5), ("config", "other.json")],
            )
            # Outputs cannot be set.
            for name, func_type, v in [("i[1]", "Real", 1.0), ("sel[1]", "Integer", 2), ("qhat[3]", "Real", 0.0)]:
                c.expect(f"output {name}", c.set(func_type, [name], [v]), ERROR, f"`{name}`", "Output")

        after = run(4, misuse)
        assert after == reference

        # Steps that are not a multiple of T_s: the controller samples on its own grid and holds
        # its outputs in between, so 0.5 T_s + 0.5 T_s is bit-identical to one T_s, and
        # 0.3 T_s + 1.7 T_s to two.
        for split in ([0.5, 0.5], [0.3, 1.7]):
            c.set_state(s0)
            t = 0.0
            for k, f in enumerate(split):
                assert c.set("Real", y_names, y_rest) == OK
                assert c.step(t, f * TS) == OK, c.log()
                t += f * TS
            c.n_cases += 1
            assert c.reals(out) == reference[round(sum(split)) - 1][: len(out)]

        # A communication step spanning more samples than one call computes (10^5): fmi2Error
        # naming the limit, and the instance goes on from a restored state.
        for h in (1e9, 10.0 + 10 * TS):
            c.set_state(s0)
            assert c.set("Real", y_names, y_rest) == OK
            c.expect(f"doStep(h = {h})", c.step(0.0, h), ERROR, "communicationStepSize", "at most 100000")
        # Readings no plate pose can give (1e9 m): the sample fails naming the readings.
        c.set_state(s0)
        assert c.set("Real", y_names, [1e9] + y_rest[1:]) == OK
        c.expect("y[1] = 1e9", c.step(0.0, TS), ERROR, "estimation", "readings [1000000000.0")
        c.set_state(s0)
        assert run(4) == reference
        print(f"DLPMController: {c.n_cases} DLPM-specific misuse cases at the set/step level")
    finally:
        c.close()


def test_controller_refuses_bad_parameters_at_initialisation_naming_them_and_runs_normally_after_reset(dist, tmp_path, y_rest):
    malformed = tmp_path / "malformed.toml"
    malformed.write_text("commutation = \n")
    missing = tmp_path / "no_such_file.json"
    unknown = tmp_path / "unknown.json"
    unknown.write_text('{"bandwith": 9.5}')
    c = Raw(dist / "DLPMController.fmu", "controller")
    try:
        y_names, out = names("y", 9), outputs(c)
        z_nominal = float(c.var["z_ref"].start)

        def valid_run():
            assert c.init() == OK, c.log()
            rows = []
            for k in range(3):
                assert c.set("Real", y_names, y_rest) == OK
                assert c.step(k * TS, TS) == OK, c.log()
                rows.append(c.reals(out))
            c.reset()
            return rows

        reference = valid_run()
        for params, needles in [
            ({"config": str(malformed)}, [str(malformed)]),
            ({"config": str(missing)}, [str(missing), "does not exist"]),
            ({"config": str(unknown)}, ["bandwith", "unknown"]),
            # 40 mm above nominal: outside the stroke's gap range.
            ({"z_ref": z_nominal + 0.04}, ["z_ref", "gap", "outside the stroke"]),
            # modal damping with no mode estimated: nothing it could act on
            ({"modal_damping": 0.1, "nf_est": 0}, ["modal_damping", "nf_est = 0"]),
        ]:
            c.expect(f"init with {params}", c.init(**params), ERROR, *needles)
            c.reset()
        assert c.d.fmi2SetupExperiment(c.c, 0, c_double(0.0), c_double(0.0), 0, c_double(0.0)) == OK
        for name, func_type, v, needle in [
            ("commutation", "Integer", 0, "below its minimum"), ("commutation", "Integer", 3, "above its maximum"),
            ("nf_ctrl", "Integer", -1, "below its minimum"), ("nf_ctrl", "Integer", 10, "above its maximum"),
            ("nf_est", "Integer", -1, "below its minimum"), ("nf_est", "Integer", 4, "above its maximum"),
            ("modal_damping", "Real", -0.1, "below its minimum"), ("modal_damping", "Real", NAN, "finite"),
            ("dist_coil", "Integer", -1, "below its minimum"), ("dist_coil", "Integer", 41, "above its maximum"),
            ("bandwidth", "Real", -1.0, "below its minimum"), ("bandwidth", "Real", NAN, "finite"),
            ("v_max", "Real", 0.0, "below its minimum"), ("x_ref", "Real", 1.0, "above its maximum"),
            ("dist_amp", "Real", INF, "finite"), ("dist_freq", "Real", -1.0, "below its minimum"),
        ]:
            c.expect(f"{name} = {v}", c.set(func_type, [name], [v]), ERROR, f"`{name}`", needle)
        c.reset()
        assert valid_run() == reference
        print(f"DLPMController: {c.n_cases} DLPM-specific misuse cases at initialisation")
    finally:
        c.close()
