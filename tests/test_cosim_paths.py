"""The assembled system through the three ways fmpy runs it: the plain Python master
(`python/dlpm_cosim/master.py`), the SSP file (`fmpy.ssp.simulation.simulate_ssp`) and the
container FMU (`fmpy.simulate_fmu`). Short standstill runs of the mode-1 disturbance scenario on
the nominal plant: the plate levitates, the overactuation feedforward (13) removes the
deformation, and the three paths agree.

Communication orders: the Python master and fmpy's SSP runner are Jacobi (one sample of delay
between a reading and the currents it produces); the container steps the controller, then the
plant, with the connections applied in between (no extra delay). So the paths agree closely
but not bit for bit.
"""
import numpy as np
import pytest

from dlpm_cosim import analysis, assemble, master, ssp_parameters

T_END = 0.3
T_SKIP = 0.1  # the resonance builds up with tau = 1/(zeta w1) = 70 ms; analyse after
XS = np.tile([-0.1, -0.05, 0.0, 0.05, 0.1], 5)
YS = np.repeat([-0.1, -0.05, 0.0, 0.05, 0.1], 5)
ZAUX = [f"zaux[{k}]" for k in range(1, 26)]


@pytest.fixture(scope="module")
def choice(dlpm_json):
    return {m["mode"]: m for m in dlpm_json("coupling", "--modal-choice")["modes"]}[1]


def params(choice, ff):
    plant = {"x0": choice["x_m"], "y0": choice["y_m"]}
    ctrl = {"x_ref": choice["x_m"], "y_ref": choice["y_m"], "dist_amp": 0.3,
            "dist_freq": choice["frequency_hz"], "dist_coil": choice["amplifier"], "ff_oa": ff}
    return plant, ctrl


def packaged(dist_dir, name, build):
    """`cargo xtask dist` writes dist/dlpm.ssp and dist/DLPMSystem.fmu: used when newer than
    both FMUs (else built by `build()` here, as on a folder with the FMUs only)."""
    p = dist_dir / name
    fmus = [dist_dir / "DLPMPlant.fmu", dist_dir / "DLPMController.fmu"]
    if p.exists() and all(p.stat().st_mtime >= f.stat().st_mtime for f in fmus):
        return p
    return build()


def e_l2(z):
    n0 = int(round(T_SKIP / 1e-4))
    return analysis.e_l2(np.asarray(z)[n0:], XS, YS, 1e4)


def run_master(dist_dir, choice, ff):
    plant, ctrl = params(choice, ff)
    r = master.run(dist_dir, T_END, plant_params=plant, controller_params=ctrl)
    assert r.error is None, r.error
    return r


@pytest.fixture(scope="module")
def master_runs(dist_dir, choice):
    return {ff: run_master(dist_dir, choice, ff) for ff in (False, True)}


def test_python_master_levitates_the_plate_and_the_feedforward_removes_the_deformation(master_runs, choice):
    # Exp. 3 (feedforward on): levitated at the set-point. (In Exp. 2 the plate bends by
    # micrometres at its corners, which the z beams and the gap see.)
    r = master_runs[True]
    n0 = int(round(T_SKIP / 1e-4))
    err = r["qhat"][n0:, :3] - r["r"][n0:, :3]
    rms = np.sqrt(np.mean(err**2, axis=0))
    print(f"Exp. 3: RMS position error {rms * 1e9} nm, gap {r['gap'][-1][0] * 1e3:.5f} mm")
    assert np.all(rms < 50e-9) and abs(r["gap"][-1][0] - 1e-3) < 2e-6
    e2, e3 = e_l2(master_runs[False]["zaux"]), e_l2(master_runs[True]["zaux"])
    print(f"mode 1 at ({choice['x_m']}, {choice['y_m']}) m, amplifier {choice['amplifier']}: "
          f"e_l2 Exp. 2 {e2 * 1e9:.1f} nm, Exp. 3 {e3 * 1e9:.2f} nm")
    assert e2 > 50e-9
    assert e3 < 0.05 * e2


def test_controller_estimates_the_driven_mode_next_to_the_pose(master_runs):
    # Exp. 2 on the nominal plant (= the controller's model): the disturbance drives mode 1 to
    # micrometres, and the controller's q̂_f[1] (nf_est = 2 by default) follows the plant's true
    # modal coordinate from the nine interferometers alone, one sample late (the controller's
    # output of y(t_k) is read at t_k+1).
    r = master_runs[False]
    n0 = int(round(T_SKIP / 1e-4))
    qf, qfhat = r["qf"][n0:-1, 0], r["qfhat"][n0 + 1 :, 0]
    rel = np.sqrt(np.mean((qfhat - qf) ** 2) / np.mean(qf**2))
    gain = np.dot(qfhat, qf) / np.dot(qf, qf)
    print(f"mode 1: RMS q_f {np.sqrt(np.mean(qf**2)):.3e} m kg^0.5, estimate/true {gain:.5f}, relative RMS error {rel:.2e}")
    assert np.sqrt(np.mean(qf**2)) > 1e-6
    # What is left is the modes not estimated (4-9, up to 0.2 um) seen through the beams: 2.2 %.
    assert abs(gain - 1.0) < 0.005 and rel < 0.05
    assert np.all(r["qfhat"][:, 2] == 0.0)  # mode 3 is not estimated


def test_modal_damping_through_fmpy_reduces_the_deformation_without_knowing_the_disturbance(dist_dir, choice, master_runs):
    # Beyond the paper: Exp. 2's disturbance, no feedforward, the estimated modes damped by
    # modal feedback (`modal_damping` 0.1 on top of the plate's 0.01). Driven at resonance the
    # nominal plate's mode 1 then responds 0.01 / 0.11 as much once settled (6 ms); over this
    # short run the undamped resonance is still building up (tau = 70 ms), so less than that.
    plant, ctrl = params(choice, False)
    r = master.run(dist_dir, T_END, plant_params=plant, controller_params={**ctrl, "modal_damping": 0.1})
    assert r.error is None, r.error
    e2, e4 = e_l2(master_runs[False]["zaux"]), e_l2(r["zaux"])
    print(f"e_l2 Exp. 2 {e2 * 1e9:.1f} nm, with modal damping {e4 * 1e9:.1f} nm ({100 * (1 - e4 / e2):.1f} % less)")
    assert e4 < 0.2 * e2


def test_ssp_file_runs_in_fmpy_and_agrees_with_the_python_master(dist_dir, tmp_path, choice, master_runs):
    from fmpy.ssp.simulation import simulate_ssp

    ssp = packaged(dist_dir, "dlpm.ssp", lambda: assemble.make_ssp(dist_dir, tmp_path / "dlpm.ssp"))
    e = {}
    for ff in (False, True):
        plant, ctrl = params(choice, ff)
        values = {f"plant.{k}": v for k, v in plant.items()}
        values.update({f"controller.{k}": v for k, v in ctrl.items()})
        r = simulate_ssp(str(ssp), stop_time=T_END, step_size=1e-4, parameter_set=ssp_parameters(values, ssp=ssp))
        z = np.column_stack([r[f"plant.{n}"] for n in ZAUX])
        assert np.all(np.isfinite(z))
        e[ff] = e_l2(z)
        print(f"SSP ff_oa={ff}: y_ref {r['controller.r[2]'][-1]}, gap {r['plant.gap'][-1] * 1e3:.4f} mm, e_l2 {e[ff] * 1e9:.2f} nm")
        assert abs(r["controller.r[2]"][-1] - choice["y_m"]) < 1e-12, "parameters reached the controller"
    # fmpy's runner starts its connectors at 0: the plant's first step has no current (free
    # fall for 100 us, then a ~15 um dip the loop recovers from); the deformation, which the
    # plane fit separates from the rigid motion, agrees with the Python master's
    e2_master = e_l2(master_runs[False]["zaux"])
    print(f"Exp. 2 e_l2: SSP {e[False] * 1e9:.1f} nm, Python master {e2_master * 1e9:.1f} nm")
    assert abs(e[False] - e2_master) < 0.1 * e2_master
    assert e[True] < 0.05 * e[False]


def test_container_fmu_runs_in_simulate_fmu_levitates_and_reduces(dist_dir, tmp_path, choice, master_runs):
    from fmpy import simulate_fmu

    fmu = packaged(dist_dir, "DLPMSystem.fmu", lambda: assemble.make_container(
        dist_dir, tmp_path / "DLPMSystem.fmu", **assemble.container_defaults(dist_dir)))
    e = {}
    for ff in (False, True):
        plant, ctrl = params(choice, ff)
        start = {f"plant.{k}": v for k, v in plant.items()}
        start.update({f"controller.{k}": v for k, v in ctrl.items()})
        out = [f"plant.{n}" for n in ZAUX] + ["plant.gap"] + [f"controller.{v}[{k}]" for v in ("qhat", "r") for k in (1, 2, 3)]
        out.append("controller.comm_delay")
        r = simulate_fmu(str(fmu), stop_time=T_END, step_size=1e-4, output_interval=1e-4, start_values=start, output=out)
        # no sample of communication delay in the container: its controller's lead is told so
        assert np.all(r["controller.comm_delay"] == 0)
        z = np.column_stack([r[f"plant.{n}"] for n in ZAUX])
        e[ff] = e_l2(z)
        gap = r["plant.gap"][-1]
        err = np.column_stack([r[f"controller.qhat[{k}]"] - r[f"controller.r[{k}]"] for k in range(1, 4)])
        print(f"container ff_oa={ff}: gap {gap * 1e3:.4f} mm, max |qhat - r| {np.abs(err[1000:]).max() * 1e9:.1f} nm, e_l2 {e[ff] * 1e9:.2f} nm")
        if ff:
            assert abs(gap - 1e-3) < 2e-6 and np.abs(err[1000:]).max() < 100e-9
    assert e[True] < 0.05 * e[False]
    e2_master = e_l2(master_runs[False]["zaux"])
    print(f"Exp. 2 e_l2: container {e[False] * 1e9:.1f} nm, Python master {e2_master * 1e9:.1f} nm")
    assert abs(e[False] - e2_master) < 0.1 * e2_master
