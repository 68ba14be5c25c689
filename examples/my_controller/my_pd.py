"""MyPD: a controller of your own for DLPMPlant.fmu, in Python, as an FMI 2.0 Co-Simulation FMU
(pythonfmu). A template to copy and change: it keeps the plant's interface contract (the user
guide, "Your own controller"; `dlpm-cosim docs` prints where it is) and nothing of our
controller's.

    dlpm-cosim build-controller my_pd.py            # writes MyPD.fmu here (--dest DIR elsewhere)
    dlpm-cosim simulate --controller MyPD.fmu --realism

Reads the nine interferometers `y[1..9]` (m), writes the 40 amplifier currents `i[1..40]` (A)
and the coil copies `sel[1..40]`; also outputs its pose estimate `qhat[1..6]` and reference
`r[1..6]` (m, rad), which the master records when a controller has them. Parameters: the
reference `x_ref`, `y_ref`, `z_ref` (m) and the loop's bandwidth `bandwidth` (Hz).

Per sample (10 kHz, the master's step):
1. the pose q̂ = C⁺ y: C (9 × 6) is the beams' geometry (docs/design.md §3.5) linearised at the
   reference: an x beam at (y_b, z_b) reads x + ψ (z_b − z) − ζ (y_b − y), a y beam at
   (x_b, z_b) y + ζ (x_b − x) − χ (z_b − z), a z beam at (x_b, y_b) z + χ (y_b − y) − ψ (x_b − x);
2. per axis a PID on r − q̂ (a decoupled double integrator of bandwidth `bandwidth`, the
   integrator an eighth of it) gives the acceleration wanted, and the wrench
   W = B⁻¹ (a + g e_z) with B the plant's measured acceleration per unit wrench;
3. the currents with the least ‖i‖₂ for that wrench, i = M⁺ W (eq. (6), rigid-body
   commutation: the flexible modes are left free), clamped to ±10 A.

The calibration (M: wrench per ampere, 6 × 40; B: acceleration per wrench, 6 × 6) is measured
when the FMU initialises, on an instance of the plant FMU of its own at the reference pose (the
installed package's, `dlpm_cosim.fmu_path("plant")`, or `$DLPM_DIST`), with the plant's realism
on: each trial holds its current for CALIBRATION_STEPS steps, so that the plant's 5 kHz
amplifiers (a first-order lag of 32 µs) have settled before the wrench is read; a one-step trial
reads their average over the first 100 µs, 0.70 of the final value, and a controller built on
it drives 1.43 times the currents it means to. (Over the 1 ms the currents bend the plate a
little and the plate falls 4.9 µm, which moves M by some 0.05 %: nothing to a loop with
integral action; `examples/plant_only.py`, open loop, reads each trial as soon as it has
settled instead.) B comes from the same held trials, weighted by the wrench each step
actually applied. The selection `sel` is the coil array's nearest-copy rule at the reference
(`dlpm_cosim.switching.nearest_copy`), fixed: the template holds one position.

It needs the `dlpm_cosim` package where it runs (for the plant and the switching rule), as the
masters of `dlpm-cosim` and fmpy in the same environment have.
"""
import numpy as np
from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real

G = 9.80665  # m/s², as the plant
CALIBRATION_STEPS = 10  # steps each calibration trial holds its current (1 ms)
H = 1e-4  # s, the step of the calibration trials
I_MAX = 10.0  # A, the amplifiers' range
# the beams (docs/design.md §3.5), m: x beams at (y, z), y beams at (x, z), z beams at (x, y)
X_BEAMS = ((-0.060, 0.006), (0.060, 0.006), (0.0, 0.014))
Y_BEAMS = ((-0.060, 0.006), (0.060, 0.006), (0.0, 0.014))
Z_BEAMS = ((-0.060, -0.060), (0.060, -0.060), (0.0, 0.060))

_CALIBRATIONS = {}  # (plant path, x, y, realism) -> (sel, M, B): one per process and pose


def beam_matrix(x, y, z):
    """C (9 × 6): the readings' change per pose change [x y z χ ψ ζ] at the pose (x, y, z)."""
    c = np.zeros((9, 6))
    for k, (yb, zb) in enumerate(X_BEAMS):
        c[k] = [1, 0, 0, 0, zb - z, -(yb - y)]
    for k, (xb, zb) in enumerate(Y_BEAMS):
        c[3 + k] = [0, 1, 0, -(zb - z), 0, xb - x]
    for k, (xb, yb) in enumerate(Z_BEAMS):
        c[6 + k] = [0, 0, 1, yb - y, -(xb - x), 0]
    return c


def calibrate(x, y, realism=True, plant=None):
    """(sel, M, B) of the plant FMU at (x, y): M the wrench [N, N·m] per ampere of each
    amplifier, B the acceleration [m/s², rad/s²] per unit wrench, both from trials that hold
    their input CALIBRATION_STEPS steps. Cached per process."""
    import shutil
    import tempfile

    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    import dlpm_cosim
    from dlpm_cosim.switching import nearest_copy

    plant = plant or dlpm_cosim.fmu_path("plant")
    key = (str(plant), x, y, bool(realism))
    if key in _CALIBRATIONS:
        return _CALIBRATIONS[key]
    sel = nearest_copy(x, y)
    md = read_model_description(plant)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    names = lambda base, n: [vr[f"{base}[{k}]"] for k in range(1, n + 1)]
    d = tempfile.mkdtemp(prefix="mypd-calibration-")
    try:
        extract(plant, d)
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
                        instanceName="calibration")
        fmu.instantiate()
        try:
            fmu.setupExperiment(startTime=0.0)
            fmu.setReal([vr["x0"], vr["y0"]], [x, y])
            fmu.setBoolean([vr["realism"]], [bool(realism)])
            fmu.enterInitializationMode()
            fmu.exitInitializationMode()
            fmu.setInteger(names("sel", 40), sel)
            vr_i, vr_w, vr_q = names("i", 40), names("W", 6), names("q", 6)

            def held(currents):
                """W after each of the steps holding `currents` (N × 6), and q at the end."""
                state = fmu.getFMUstate()
                fmu.setReal(vr_i, list(currents))
                w = []
                for k in range(CALIBRATION_STEPS):
                    fmu.doStep(currentCommunicationPoint=k * H, communicationStepSize=H)
                    w.append(fmu.getReal(vr_w))
                q = np.array(fmu.getReal(vr_q))
                fmu.setFMUstate(state)
                fmu.freeFMUstate(state)
                return np.array(w), q

            m = np.column_stack([held(np.eye(40)[k])[0][-1] for k in range(40)])
            _, q_free = held(np.zeros(40))
            # q at the end moves by Σ_j W_j h (T − (j − ½) h) per unit acceleration
            lever = H * H * (CALIBRATION_STEPS - np.arange(1, CALIBRATION_STEPS + 1) + 0.5)
            b = np.zeros((6, 6))
            for a in range(6):
                w, q = held(np.linalg.pinv(m) @ np.eye(6)[a])
                b[:, a] = (q - q_free) / (w[:, a] @ lever)
            fmu.terminate()
        finally:
            fmu.freeInstance()
    finally:
        shutil.rmtree(d, ignore_errors=True)
    _CALIBRATIONS[key] = (sel, m, b)
    return _CALIBRATIONS[key]


class MyPD(Fmi2Slave):
    author = "DLPM co-simulation"
    description = "A decoupled PID on the nine interferometers, rigid-body commutation (a template)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.x_ref, self.y_ref, self.z_ref = 0.0, 0.0, 0.007958543220431205  # m
        self.bandwidth = 40.0  # Hz
        self.calibration_realism = True
        self.y = np.zeros(9)
        self.i = np.zeros(40)
        self.sel = [0] * 40
        self.qhat = np.zeros(6)
        self.r = np.zeros(6)
        self._ready = False
        fixed = dict(causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed)
        for name, what in (("x_ref", "x of the reference, m"), ("y_ref", "y of the reference, m"),
                           ("z_ref", "z of the reference, m"), ("bandwidth", "the loop's bandwidth, Hz")):
            self.register_variable(Real(name, description=what, **fixed))
        self.register_variable(Boolean("calibration_realism", description="calibrate on the plant with its realism on",
                                       **fixed))
        for k in range(9):
            self.register_variable(Real(f"y[{k + 1}]", causality=Fmi2Causality.input,
                                        getter=lambda k=k: float(self.y[k]),
                                        setter=lambda v, k=k: self.y.__setitem__(k, v)))
        for k in range(40):
            self.register_variable(Real(f"i[{k + 1}]", causality=Fmi2Causality.output,
                                        getter=lambda k=k: float(self.i[k])))
        for k in range(40):
            self.register_variable(Integer(f"sel[{k + 1}]", causality=Fmi2Causality.output,
                                           variability=Fmi2Variability.discrete,
                                           getter=lambda k=k: int(self.sel[k])))
        for name in ("qhat", "r"):
            for k in range(6):
                self.register_variable(Real(f"{name}[{k + 1}]", causality=Fmi2Causality.output,
                                            getter=lambda name=name, k=k: float(getattr(self, name)[k])))

    def exit_initialization_mode(self):
        self.sel, self.m, self.b = calibrate(self.x_ref, self.y_ref, self.calibration_realism)
        self.m_pinv = np.linalg.pinv(self.m)
        self.b_inv = np.linalg.inv(self.b)
        self.c_pinv = np.linalg.pinv(beam_matrix(self.x_ref, self.y_ref, self.z_ref))
        self.r = np.array([self.x_ref, self.y_ref, self.z_ref, 0.0, 0.0, 0.0])
        w = 2 * np.pi * self.bandwidth
        # a double integrator under PID with its three poles at -w/2 ± ..., -w/8: crossover near w
        self.kp, self.kd, self.ki = w * w, 2 * 0.7 * w, w * w * w / 8
        self.integral = np.zeros(6)
        self.e_prev = None
        self.i = np.clip(self.m_pinv @ (self.b_inv @ np.array([0, 0, G, 0, 0, 0])), -I_MAX, I_MAX)
        self._ready = True

    def do_step(self, current_time, step_size):
        self.qhat = self.c_pinv @ self.y
        e = self.r - self.qhat
        de = np.zeros(6) if self.e_prev is None else (e - self.e_prev) / step_size
        self.e_prev = e
        self.integral += e * step_size
        accel = self.kp * e + self.kd * de + self.ki * self.integral
        accel[2] += G
        self.i = np.clip(self.m_pinv @ (self.b_inv @ accel), -I_MAX, I_MAX)
        return True
