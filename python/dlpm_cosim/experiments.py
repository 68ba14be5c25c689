"""The paper's experiments (Section IV; docs/design.md section 6) through the plain fmpy master.

Per flexible mode m = 1, 2 the plate position and the disturbance amplifier are those with the
largest modal force per ampere on m over the stroke the auxiliary grid covers (computed by
`dlpm coupling --modal-choice`, not hard-coded). Then, at standstill and during motion:
- Exp. 1: overactuated commutation, modal-force demand zero, no disturbance;
- Exp. 2: disturbance 0.3 A at the mode's frequency on that amplifier (taken out of the
  commutation), modal forces zero, no feedforward;
- Exp. 3: as Exp. 2 with the overactuation feedforward (13);
- rigid-body baseline: rigid-body commutation (5)-(6), no disturbance: the flexible excitation
  of commutation that ignores the modes, against Exp. 1;
- Exp. 4 (beyond the paper, `reproduce --beyond`): as Exp. 2, no feedforward, with modal
  damping: the controller adds MODAL_DAMPING to the damping ratio of the modes it estimates
  (modes 1-2) by modal feedback through the overactuated commutation, which the paper's
  conclusion names as the next step. It needs no knowledge of the disturbance.
Each run settles for `settle_s` (the disturbance and the loops start at t = 0 from rest, and
with realism on the plate starts 100 um from where the controller, which does not know the
metrology offset, wants it: the slowest closed-loop pole, tau ~ 0.18 s, needs about 2 s to bring
that below a nanometre; the paper measured in steady state), then records `capture_s` (6 s as the paper) at 10 kHz. The
runs at one position share the first `settle_s - resettle_s` of it (RESETTLE_S: one run of Exp. 1's
settings, whose FMU state each forks from with its own, set through the controller's tunable
parameters; Exp. 1 is then the uninterrupted run bit for bit, Exp. 2-4 switch the disturbance,
the feedforward or the damping on 0.5 s before the recording; the rigid-body baselines settle
from rest). The 25
auxiliary z signals of the capture are post-processed by `analysis` (mean, plane, band-pass
100-1500 Hz, eqs. (14), (15)).

Motion: a 0.1 m fourth-order move along x (v 0.05 m/s, a 1 m/s^2, j 40 m/s^3, s 4000 m/s^4:
2.085 s) from x = -0.05 to +0.05 m at the mode's y (the auxiliary grid stays on the top mirror
within about +-55 mm), starting `motion_start_s` into the capture. The motion runs (except the
rigid-body baseline) add a feedforward learned beforehand by `dlpm ilc` (iterative learning
control on the in-process loop, one trial; `LEARNED_FROM`, docs/controller.md section 9): the
paper's controller alone leaves 8-13 um of force-ripple tracking error during the move with
the realism on, the learned feedforward 40-80 nm.

Jobs run in a pool of worker processes (`_schedule`: dependencies, costliest ready job first);
each worker has one BLAS thread.
"""
import json
import math
import multiprocessing
import os
import pathlib
import subprocess
import threading
import time

import numpy as np

from . import analysis, master

FS = 1e4
TS = 1e-4
AUX_X = np.tile([-0.1, -0.05, 0.0, 0.05, 0.1], 5)
AUX_Y = np.repeat([-0.1, -0.05, 0.0, 0.05, 0.1], 5)
DIST_A = 0.3
# ζ_a of Exp. 4: ten times the plate's own 1 % (the controller's `modal_damping`)
MODAL_DAMPING = 0.1
MOVE_DX = 0.1
# The realism's amplifier bandwidth (docs/design.md §3.7, `Realism::typical`), Hz: what the
# controller's delay compensation is told when the plant has it.
AMPLIFIER_BANDWIDTH_HZ = 5000.0
# FMU parameter -> controller config key, where the two names differ (for `dlpm ilc`).
CONFIG_KEY = {"amplifier_bandwidth": "amplifier_bandwidth_hz"}
# Planform of the reference plate's top mirror, x and y (mm): `plate_side_m` and
# `plate_side_m + plate_extra_y_m` of the geometry (`dlpm geometry --json`).
PLATE_MM = (325.0, 350.0)
# The paper's experiments and the baseline (what `reproduce` runs); Exp. 4 only when asked.
PAPER_EXPS = ("exp1", "exp2", "exp3", "rigid")
# The experiments with the disturbance on (at the identified resonance).
DRIVEN_EXPS = ("exp2", "exp3", "exp4")
# The modes of each kind: the paper's figures show modes 1 and 2; standstill also runs the
# other two modes S_f = [I_4 0] controls (beyond the paper), placed and driven by the same rule.
MODES = {"standstill": (1, 2, 3, 4), "motion": (1, 2)}


def modes_of(results, kind):
    """The modes of `kind` that have results, ascending."""
    return tuple(m for m in MODES[kind] if any(k.startswith(f"{kind}_mode{m}_") for k in results))


# Selectivity bound of the disturbance amplifier's choice (`dlpm coupling --modal-choice
# --max-leak`): in Exp. 3 the uncontrolled modes may answer with at most this fraction of the
# driven mode's Exp. 2 response on the auxiliary beams (predicted from the model; docs/design.md
# §6). `float("inf")` takes the strongest amplifier whatever it leaks.
MAX_LEAK = 0.05


def modal_choice(dlpm_bin, half_range=0.05, step=0.005, max_leak=None):
    """Per mode the plate position and disturbance amplifier (`dlpm coupling --modal-choice`)."""
    leak = MAX_LEAK if max_leak is None else max_leak
    out = subprocess.run(
        [str(dlpm_bin), "coupling", "--modal-choice", "--half-range", str(half_range), "--step", str(step),
         "--max-leak", str(leak), "--json"],
        check=True, capture_output=True, text=True,
    )
    return {m["mode"]: m for m in json.loads(out.stdout)["modes"]}


def plant_realism(realism):
    """The plant FMU's parameters of a realism: False (nominal), True (the typical one of
    docs/design.md section 3.7) or the path of a plant `config` file whose `realism.*` and
    `sensors.*` keys override the typical realism (e.g. the calibrated one, `calibration`)."""
    if isinstance(realism, (str, os.PathLike)):
        return dict(realism=True, config=str(realism))
    return dict(realism=bool(realism))


def scenario(kind, choice, exp, realism, settle_s, capture_s, seed=1, motion_start_s=1.0):
    """FMU parameters (plant, controller) of one run; `realism` as `plant_realism`."""
    x, y = choice["x_m"], choice["y_m"]
    if kind == "motion":
        x = -MOVE_DX / 2
    plant = dict(x0=x, y0=y, seed=seed, **plant_realism(realism))
    ctrl = dict(x_ref=x, y_ref=y, commutation=2, nf_ctrl=4)
    if realism:
        # the amplifiers' bandwidth is on their datasheet: the delay compensation includes it
        ctrl.update(amplifier_bandwidth=AMPLIFIER_BANDWIDTH_HZ)
    if kind == "motion":
        ctrl.update(traj_dx=MOVE_DX, t_move=settle_s + motion_start_s)
    # Every run has the disturbance amplifier out of the commutation (39 coils commutate), as
    # the paper's Exp. 1 is the same setup with i_d = 0: Exp. 1 and the rigid-body baseline then
    # differ from Exp. 2 and 3 only by the disturbance, not by the coils the commutation has.
    ctrl.update(dist_amp=DIST_A if exp in DRIVEN_EXPS else 0.0, dist_freq=choice["frequency_hz"],
                dist_coil=choice["amplifier"])
    if exp == "exp3":
        ctrl.update(ff_oa=True)
    if exp == "exp4":
        ctrl.update(modal_damping=MODAL_DAMPING)
    if exp == "rigid":
        ctrl.update(commutation=1)
    return plant, ctrl


# The stepped sine that finds each mode's resonance in the plant before the experiments, for
# `reproduce --drive identified` (the paper drives at the model's frequency, the default; a
# realism moves the plant's modes off it, the typical one by 1.5-2 %): the Exp. 2 setup at
# the mode's position, the disturbance amplifier driven at each frequency in turn, the response
# read on the 25 auxiliary beams. The frequencies relative to the model's, and per point the
# settling (the mode's transient decays as exp(-ζ ω t): 70 ms at 226.5 Hz, so 0.5 s from rest
# leaves 0.1 %; from a levitated plate, IDENT_SETTLE_TAUS time constants of the mode's own) and
# the recording (whole periods of it are demodulated).
IDENT_STEPS = (-0.03, -0.02, -0.01, 0.0, 0.01)
IDENT_SETTLE_S = 0.5
IDENT_SETTLE_TAUS = 7.0
IDENT_CAPTURE_S = 0.3


def plate_zeta(dist_dir):
    """The plant's modal damping ratio (its `zeta` parameter's start, docs/design.md §3.4): the
    time constant 1/(ζ ω) of a mode's transient, which the stepped sine waits out."""
    from fmpy import read_model_description

    md = read_model_description(str(pathlib.Path(dist_dir, "DLPMPlant.fmu")))
    return float(next(v.start for v in md.modelVariables if v.name == "zeta"))


def ident_settle_s(f_hz, zeta):
    """IDENT_SETTLE_TAUS time constants of a mode at `f_hz` with damping ratio `zeta` (s): at
    ζ = 0.01, 0.50 s at 222 Hz, 0.11 s at 1 kHz."""
    return IDENT_SETTLE_TAUS / (2.0 * math.pi * zeta * f_hz)


def identify_resonance(dist_dir, choice, realism, seed=1, steps=IDENT_STEPS, settle_s=None,
                       capture_s=IDENT_CAPTURE_S, progress=None, offset_reading=True, start=None):
    """The plant's resonance of the mode of `choice` (`modal_choice`), measured through the FMUs
    by a stepped sine (IDENT_STEPS) and fitted with one mode (`analysis.fit_resonance`); when the
    fit lands outside the frequencies tried, three more at f_n (1 - ζ, 1, 1 + ζ) and a second fit
    with all. `start`: a snapshot of the plate levitated at the mode's position with this seed
    (`run_all`'s common settling, Exp. 1's settings); each point then goes on from it with the
    disturbance on (`dist_amp`, `dist_freq` tunable) and settles `settle_s`, by default
    `ident_settle_s` of the model's frequency; without, each point starts from rest and settles
    IDENT_SETTLE_S (the lift-off as well). Returns {"frequency_hz", "damping_ratio",
    "rms_misfit", "points": [[f, |h| (m/A)], ...], "start_s", "settle_s"} or raises RuntimeError
    naming the run that failed."""
    f0 = choice["frequency_hz"]
    amp = choice["amplifier"]
    freqs, resp = [], []
    if settle_s is None:
        settle_s = IDENT_SETTLE_S if start is None else ident_settle_s(f0, plate_zeta(dist_dir))
    t0 = 0.0 if start is None else start.t

    def measure(f):
        plant, ctrl = scenario("standstill", dict(choice, frequency_hz=f), "exp2", realism, settle_s, capture_s,
                               seed=seed)
        r = master.run(dist_dir, t0 + settle_s + capture_s, plant_params=plant, controller_params=ctrl,
                       offset_reading=offset_reading, start=start)
        if r.error is not None:
            raise RuntimeError(f"stepped sine at {f:.3f} Hz: {r.error}")
        n0 = int(round(settle_s / TS))  # from the run's first row (the snapshot's, with `start`)
        freqs.append(f)
        resp.append(analysis.frequency_response(r["zaux"][n0:], AUX_X, AUX_Y, r["i"][n0:, amp - 1], r.t[n0:], f))
        if progress:
            progress(f"{f:.3f} Hz: {np.linalg.norm(resp[-1]) * 1e6:.3f} um/A")

    for s in steps:
        measure(f0 * (1.0 + s))
    fit = analysis.fit_resonance(freqs, resp)
    if not min(freqs) <= fit["frequency_hz"] <= max(freqs):
        for s in (-1.0, 0.0, 1.0):
            measure(fit["frequency_hz"] * (1.0 + s * fit["damping_ratio"]))
        fit = analysis.fit_resonance(freqs, resp)
    fit["points"] = [[f, float(np.linalg.norm(h))] for f, h in zip(freqs, resp)]
    # where each point started (the snapshot's time, or 0 from rest) and how long it settled, s
    fit.update(start_s=t0, settle_s=settle_s)
    return fit


def _identify_one(job):
    (key, dist_dir, choice, realism, seed, offset_reading, start) = job
    cpu0 = time.process_time()
    t0 = time.perf_counter()
    res = {"key": key, "error": None}
    try:
        res.update(identify_resonance(dist_dir, choice, realism, seed=seed, offset_reading=offset_reading,
                                      start=start))
    except RuntimeError as e:
        res["error"] = str(e)
    res.update(wall_s=time.perf_counter() - t0, cpu_s=time.process_time() - cpu0)
    return res


def _settle_one(job):
    """The common settling of the runs at one position (`run_all`, forking): Exp. 1's settings
    from rest to `fork_s`, and both FMUs' states there (`master.Snapshot`)."""
    (key, dist_dir, plant, ctrl, fork_s, offset_reading) = job
    cpu0 = time.process_time()
    r = master.run(dist_dir, fork_s, plant_params=plant, controller_params=ctrl, offset_reading=offset_reading,
                   save_state=True)
    return {"key": key, "error": None if r.error is None else str(r.error), "wall_s": r.wall_s, "rows": len(r.t),
            "snapshot": r.snapshot, "cpu_s": time.process_time() - cpu0}


def _from_snapshot(settle_key):
    """A job's `prepare` step: its last argument, the run's start, becomes the snapshot of the
    settling `settle_key` (when that settled; else the job runs from rest)."""
    def prepare(arg, done):
        if done[settle_key]["error"] is None:
            arg[-1] = done[settle_key]["snapshot"]
    return prepare


def _run_one(job):
    (key, dist_dir, plant, ctrl, settle_s, capture_s, csv_dir, corners, offset_reading, start) = job
    csv = pathlib.Path(csv_dir) / f"{key}.csv.gz" if csv_dir else None
    cpu0 = time.process_time()
    # the settling rows stay in memory (written only if the run stops while settling); from a
    # snapshot (`start`) the run goes on from the common settling with its own settings
    r = master.run(dist_dir, settle_s + capture_s, plant_params=plant, controller_params=ctrl, csv_path=csv,
                   csv_from=settle_s, offset_reading=offset_reading, start=start)
    out = {"key": key, "error": None if r.error is None else str(r.error), "wall_s": r.wall_s, "rows": len(r.t),
           "cpu_s": time.process_time() - cpu0}
    if r.error is None:
        out.update(capture_metrics(r, settle_s, corners))
    return out


def mirror_corners(dlpm_bin):
    """The top mirror's four corners relative to the centre of mass, plate axes, m (4 x 3):
    `dlpm geometry --json`."""
    out = subprocess.run([str(dlpm_bin), "geometry", "--json"], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)["plate"]["top_mirror_corners_from_com"]


def edge_error(err, corners):
    """Displacement (m) of the points `corners` (k x 3, from the centre of mass) by the rigid-body
    pose errors `err` (n x 6: translation, and rotation as small angles): e_t + e_r x p, n x k x 3."""
    err = np.asarray(err)
    return err[:, None, :3] + np.cross(err[:, None, 3:6], np.asarray(corners)[None, :, :])


def edge_peak(err, corners):
    """Per axis x, y, z the largest |edge_error(err, corners)| over time and corners (m, 3):
    corner by corner on contiguous columns, without the n x k x 3 array (a quarter of a run's
    post-processing). The same products and sums as np.cross and edge_error, so the same
    values bit for bit (tested)."""
    e = np.ascontiguousarray(np.asarray(err, dtype=float).T)
    peak = np.zeros(3)
    for px, py, pz in np.asarray(corners, dtype=float):
        for a, rot in enumerate((e[4] * pz - e[5] * py, e[5] * px - e[3] * pz, e[3] * py - e[4] * px)):
            rot += e[a]
            peak[a] = np.maximum(peak[a], np.max(np.abs(rot, out=rot)))  # NaN stays NaN
    return peak


def capture_metrics(r, settle_s, corners=None):
    """What a finished run (`master.run`'s Result) gives over its capture, from `settle_s` on:
    e_l2 of eq. (14) (nm), the worst-case map and the static deformation (nm), the rigid-body
    tracking q̂ - r (RMS, peak, peak below 100 Hz; m, rad) and, when the plant outputs it, of the
    true pose in the metrology frame qm - r (the frame of r); with `corners` (the top mirror's,
    `mirror_corners`) the peak displacement of the mirror's corners (the plate's edge) by each
    of the two, per axis x, y, z over corners and time (m); the reference's x and the times
    (every 10th sample, for the figures)."""
    n0 = int(round((settle_s - r.t[0]) / TS))  # a run from a snapshot starts at its time
    out = {}
    z = r["zaux"][n0:]
    # the mean and plane removed once for both (`analysis.deformation` band-passes the residual)
    residual = analysis.remove_mean_and_plane(z, AUX_X, AUX_Y)
    d = analysis.band_pass(residual, FS)
    out["e_l2_nm"] = analysis.e_l2_of(d) * 1e9
    out["worst_map_nm"] = (analysis.worst_case_map_of(d) * 1e9).tolist()
    out["static_nm"] = analysis.static_deformation_of(residual) * 1e9
    if "qhat" not in r.data or "r" not in r.data:  # a controller of your own may not output them
        return out
    err = r["qhat"][n0:] - r["r"][n0:]
    out["rms_error_qhat_minus_r"] = np.sqrt(np.mean(err**2, axis=0)).tolist()
    out["peak_error_qhat_minus_r"] = np.max(np.abs(err), axis=0).tolist()
    out["peak_error_below_100hz"] = analysis.peak_below_band(err, FS).tolist()
    errs = {"qhat": err}
    if "qm" in r.data:
        # the controller's outputs of row k are its sample at t_(k-1) (the master's one sample of
        # delay): r of row k + 1 is r(t_k), the instant of the plant's qm of row k (during the move
        # a row apart is v T_s = 5 um of x)
        true = r["qm"][n0:-1] - r["r"][n0 + 1:]
        errs["true"] = true
        out["rms_error_true_minus_r"] = np.sqrt(np.mean(true**2, axis=0)).tolist()
        out["peak_error_true_minus_r"] = np.max(np.abs(true), axis=0).tolist()
    if corners is not None:
        for name, e in errs.items():
            out[f"edge_peak_{name}_minus_r"] = edge_peak(e, corners).tolist()
    out["t"] = r.t[n0:][:: 10].tolist()
    out["r_x"] = r["r"][n0:, 0][:: 10].tolist()
    return out


# Learned feedforward (ILC, `dlpm ilc`, docs/controller.md §9): which motion runs use which
# learning. The learned wrench depends on how the currents are distributed; every run has the
# disturbance amplifier out of the commutation, so Exp. 1–4 share one learning, with that
# amplifier out and the disturbance OFF (Exp. 1's setup): its current
# (at the mode's frequency, far above the learning filter's 30 Hz) does not change the ripple,
# but the mode it drives is seen by the interferometers, and a learning trial with it on
# learned a wrong step at the window's start from the m·ë of that resonance (measured: mode 1,
# 10.6 um peak in z afterwards; learned with it off: 75 nm in Exp. 3). The rigid-body baseline
# keeps the paper's controller (no learning): it is there for the flexible excitation, not for
# the tracking.
LEARNED_FROM = {"exp1": "exp1", "exp2": "exp1", "exp3": "exp1", "exp4": "exp1"}


def _learn_one(job):
    """`dlpm ilc` for one motion scenario (the in-process loop, bit-identical to the FMUs):
    trials of the move on the same machine, then the learned feedforward written as a
    controller `config` file."""
    (key, dlpm_bin, plant, ctrl, path, trials, offset_reading) = job
    cpu0 = time.process_time()
    t0 = time.perf_counter()
    keys = {CONFIG_KEY.get(k, k): v for k, v in ctrl.items() if k not in ("x_ref", "y_ref", "t_move")}
    cmd = [str(dlpm_bin), "ilc", "--x", repr(ctrl["x_ref"]), "--y", repr(ctrl["y_ref"]), "--seed", str(plant["seed"]),
           "--controller", json.dumps(keys), "--trials", str(trials), "--out", str(path), "--json", "--no-check"]
    if plant["realism"]:
        cmd.append("--realism")
    if plant.get("config"):
        # the learning's plant is the runs' plant: the config file's keys over the realism
        cmd += ["--plant", pathlib.Path(plant["config"]).read_text()]
    if not offset_reading:
        cmd.append("--no-offset-reading")
    out = subprocess.run(cmd, capture_output=True, text=True)
    res = {"key": key, "error": None, "path": str(path), "wall_s": time.perf_counter() - t0}
    if out.returncode != 0:
        res["error"] = f"dlpm ilc failed ({out.returncode}): {out.stderr.strip()[-500:]}"
    else:
        res["report"] = json.loads(out.stdout)
    # the CPU of the child process (the learning is all there)
    res["cpu_s"] = time.process_time() - cpu0 + _children_cpu_s()
    return res


_children_seen = [0.0]


def _children_cpu_s():
    """CPU of the child processes of this worker since the last call."""
    import resource
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    total = r.ru_utime + r.ru_stime
    d = total - _children_seen[0]
    _children_seen[0] = total
    return d


class _Job:
    """One unit of work for the pool: `fn(arg)` once the jobs named in `deps` are done;
    `prepare(arg, results)` may complete `arg` from their results just before it is sent."""

    def __init__(self, key, fn, arg, cost_s, deps=(), prepare=None):
        self.key, self.fn, self.arg, self.cost_s = key, fn, arg, cost_s
        self.deps, self.prepare = tuple(deps), prepare


def _schedule(pool, jobs, workers, on_result):
    """Runs the jobs in `pool` (of `workers` processes; closed and joined at the end), each as soon as its dependencies are
    done, the costliest ready job first (so that no worker idles at the end while the other
    still has a long one). `on_result(job, result)` runs in this process as each finishes
    (progress, and work that can overlap the pool's, like a figure whose runs are all done)."""
    import queue

    done = {}
    pending = sorted(jobs, key=lambda j: j.cost_s, reverse=True)
    finished = queue.Queue()
    running = 0
    try:
        while pending or running:
            ready = [j for j in pending if all(d in done for d in j.deps)]
            # keep the pool's queue short: a job is sent when a worker can take it, so that a
            # costly job that becomes ready later still goes before cheaper ones
            for j in ready[: max(0, workers - running)]:
                pending.remove(j)
                if j.prepare is not None:
                    j.prepare(j.arg, done)
                pool.apply_async(j.fn, (j.arg,), callback=lambda r, j=j: finished.put((j, r, None)),
                                 error_callback=lambda e, j=j: finished.put((j, None, e)))
                running += 1
            if not running:
                raise RuntimeError(f"jobs wait for dependencies that never finish: {[j.key for j in pending]}")
            j, r, exc = finished.get()
            running -= 1
            if exc is not None:
                raise RuntimeError(f"{j.key}: {exc}") from exc
            done[j.key] = r
            on_result(j, r)
        # workers that exit by themselves run their atexit handlers, which free the kept FMU
        # instances and delete the FMUs each extracted (a terminated worker would leave them);
        # that takes a few tenths of a second, which the caller's tables and figures overlap:
        # the joining thread is not a daemon, so the interpreter waits for it before it exits
        pool.close()
        threading.Thread(target=pool.join, name="pool-join").start()
    except BaseException:
        pool.terminate()
        pool.join()
        raise
    return done


def trial_labels(n):
    """What each of `n` learning trials of `dlpm ilc` is: the first runs the paper's controller
    (the error before any learning), trial k the feedforward learned from trials 1..k-1."""
    return ["trial 1, before learning (the paper's controller)"] + [
        f"trial {k}, learned from trial{'s 1-' if k > 2 else ' '}{k - 1}" for k in range(2, n + 1)]


# Forking (`run_all`): the runs at one position share their first `settle_s - RESETTLE_S` of
# settling (Exp. 1's settings from rest, one job), then each goes on from that FMU state with its
# own settings (the controller's tunable dist_amp, dist_freq, ff_oa, commutation, modal_damping)
# for RESETTLE_S before its recording. 0.5 s is 6.9 time constants of the slowest driven mode's
# switch-on transient (mode 1, 222 Hz at ζ = 0.01: 72 ms), which leaves 1e-3 of it at the
# recording's start and ~1e-5 of e_l2. The stepped sine's points go on from the standstill
# settling too, each for `ident_settle_s` of its mode (`identify_resonance`).
RESETTLE_S = 0.5


def run_all(dist_dir, dlpm_bin, out_dir, realism=True, settle_s=2.5, capture_s=6.0, workers=2,
            kinds=("standstill", "motion"), modes=None, exps=PAPER_EXPS,
            progress=None, on_kind_done=None, learn_trials=1, traces=True, identify=True, offset_reading=True,
            resettle_s=RESETTLE_S):
    """Runs every (kind, mode, experiment) in `workers` processes; prints a line per finished
    run or learning job (its wall and CPU time), counted apart, and the totals.
    `on_kind_done(kind, choices, results)` runs in this process once every run of a kind but
    its rigid-body baselines is done (what the kind's figure shows), while the pool goes on
    with the others. With `learn_trials` > 0 the motion runs use a
    feedforward learned by `dlpm ilc` over that many trials (LEARNED_FROM); the learning jobs
    run first in the same pool and their results come back under the keys
    `learn_motion_mode{m}_{exp}`. `traces`: write each run's capture to out_dir/traces/.
    `modes`: the modes of every kind, default MODES. `identify`: drive Exp. 2-4 at the resonance
    `identify_resonance` finds in the plant (a job per mode, results under `ident_mode{m}`),
    else at the model's frequency. `offset_reading`: connect the plant's offset reading to the
    controller (`master.run`), in the learning too. `resettle_s`: fork the runs of each position
    from one settling (RESETTLE_S; results under `settle_{kind}_mode{m}`), each run settling
    `resettle_s` with its own settings; 0 (or >= `settle_s`): every run settles from rest."""
    progress = progress or (lambda line: print(line, flush=True))
    out_dir = pathlib.Path(out_dir)
    csv_dir = out_dir / "traces" if traces else None
    if csv_dir is not None:
        csv_dir.mkdir(parents=True, exist_ok=True)
    # One BLAS thread per worker: the workers are the parallelism, and an OpenBLAS pool (numpy's
    # and scipy's each) would spin on the same 2 cores after every lstsq of the post-processing.
    # The spawned workers read these when they import numpy; this process's numpy is loaded.
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    # the workers start (interpreter, numpy, fmpy) while the modal choice is computed
    pool = multiprocessing.get_context("spawn").Pool(workers)
    try:
        choices = modal_choice(dlpm_bin)
        corners = mirror_corners(dlpm_bin)
    except BaseException:
        pool.terminate()
        pool.join()
        raise
    jobs = []
    learn_dir = out_dir / "learned"
    driven = [e for e in exps if e in DRIVEN_EXPS]
    fork = 0.0 < resettle_s < settle_s

    def modes_of_kind(kind):
        return MODES[kind] if modes is None else modes
    for m in sorted({m for kind in kinds for m in modes_of_kind(kind)}):
        if identify and driven:
            # before the driven runs of this mode, which wait for it (the cost orders the queue);
            # forking, from the levitated plate of the mode's standstill settling
            settled = f"settle_standstill_mode{m}"
            forked = fork and "standstill" in kinds and m in modes_of_kind("standstill")
            jobs.append(_Job(f"ident_mode{m}", _identify_one,
                             [f"ident_mode{m}", str(dist_dir), choices[m], realism, 1, offset_reading, None], 5e2,
                             (settled,) if forked else (), _from_snapshot(settled) if forked else None))
    n_forked = 0
    for kind in kinds:
        for m in modes_of_kind(kind):
            # the common settling's settings: Exp. 1's, with what the forked runs share (their
            # fixed parameters: the frequency the stepped sine found, the learned feedforward)
            settle_key = f"settle_{kind}_mode{m}"
            learned_from = (lambda e: LEARNED_FROM.get(e)) if kind == "motion" and learn_trials > 0 else (lambda e: None)
            for exp in (("exp1",) if fork else ()) + tuple(exps):
                base = exp == "exp1" and not any(j.key == settle_key for j in jobs) and fork
                plant, ctrl = scenario(kind, choices[m], exp, realism, settle_s, capture_s)
                key = settle_key if base else f"{kind}_mode{m}_{exp}"
                deps, steps = [], []
                if identify and driven and not base:
                    # every run of the position at the resonance (with dist_amp 0 it changes
                    # nothing; a forked run sets the tunable dist_freq)
                    deps.append(f"ident_mode{m}")

                    def at_resonance(arg, done, ident=deps[-1]):
                        if done[ident]["error"] is None:
                            arg[3]["dist_freq"] = done[ident]["frequency_hz"]
                    steps.append(at_resonance)
                if kind == "motion" and learn_trials > 0 and exp in LEARNED_FROM:
                    src = LEARNED_FROM[exp]
                    learn_key = f"learn_motion_mode{m}_{src}"
                    if not any(j.key == learn_key for j in jobs):
                        learn_dir.mkdir(parents=True, exist_ok=True)
                        # before any run: the motion runs wait for it (the cost orders the queue)
                        _, learn_ctrl = scenario(kind, choices[m], src, realism, settle_s, capture_s)
                        jobs.append(_Job(learn_key, _learn_one, (learn_key, str(dlpm_bin), dict(plant), learn_ctrl,
                                                                 str(learn_dir / f"motion_mode{m}_{src}.json"),
                                                                 learn_trials, offset_reading), 1e3))
                    deps.append(learn_key)

                    def learned(arg, done, learn_key=learn_key):
                        if done[learn_key]["error"] is None:
                            arg[3]["config"] = done[learn_key]["path"]
                    steps.append(learned)

                # The rigid-body baselines settle from rest: the switch of commutation moves the
                # wrench the model errs by, a step the slowest rigid-body pole (tau ~ 0.18 s)
                # takes seconds to settle (forked at 2 s: 0.22 -> 2.5 nm RMS tracking error in x,
                # e_l2 up to 1.8 % higher). (Nor would the motion one share the learned
                # feedforward.)
                forked = fork and not base and exp != "rigid" and learned_from(exp) == learned_from("exp1")
                if forked:
                    deps.append(settle_key)
                    steps.append(_from_snapshot(settle_key))
                    n_forked += 1

                def prepare(arg, done, steps=tuple(steps)):
                    for step in steps:
                        step(arg, done)
                if base:
                    # before the runs that wait for it
                    jobs.append(_Job(key, _settle_one, [key, str(dist_dir), plant, ctrl, settle_s - resettle_s,
                                                        offset_reading], 1e2, deps, prepare))
                    continue
                # at equal length standstill first: its figure (8 maps) takes longer to draw than
                # the motion one. The rigid-body baselines last, whatever their length: no figure
                # shows them, so both figures are drawn while the workers run the baselines,
                # not after the last run.
                cost = (resettle_s if forked else settle_s) + capture_s + (0.1 if kind == "standstill" else 0.0)
                if exp == "rigid":
                    cost = 0.0
                jobs.append(_Job(key, _run_one, [key, str(dist_dir), plant, ctrl, settle_s, capture_s,
                                                 None if csv_dir is None else str(csv_dir), corners,
                                                 offset_reading, None],
                                 cost, deps, prepare))
    # what each kind's figure shows: its runs but the rigid-body baselines
    runs_of = {kind: {j.key for j in jobs if j.key.startswith(kind) and not j.key.endswith("_rigid")}
               for kind in kinds}
    results = {}
    t0 = time.perf_counter()
    n = len(jobs)
    n_learn = sum(j.key.startswith("learn_") for j in jobs)
    n_ident = sum(j.key.startswith("ident_") for j in jobs)
    n_settle = sum(j.key.startswith("settle_") for j in jobs)
    counts = {"learning": [0, n_learn], "identification": [0, n_ident], "settling": [0, n_settle],
              "run": [0, n - n_learn - n_ident - n_settle]}
    labels = trial_labels(learn_trials)
    before = [f"{n_learn} learning jobs of {learn_trials} trial{'s' if learn_trials > 1 else ''} each "
              "(the motion runs' feedforward)"] if n_learn else []
    if n_ident:
        before.append(f"{n_ident} stepped sines of {len(IDENT_STEPS)}+ points (each mode's resonance in the plant, "
                      "where Exp. 2-4 drive it)")
    forks = (f" ({n_forked} of them forked from {n_settle} common settlings of {settle_s - resettle_s:g} s, one per "
             f"position, then {resettle_s:g} s with their own settings)") if n_forked else ""
    progress(f"{counts['run'][1]} runs of {settle_s:g} s settling + {capture_s:g} s recording{forks}"
             + (f", after {' and '.join(before)}" if before else ""))

    def on_result(job, res):
        results[res["key"]] = res
        what = {"learn_": "learning", "ident_": "identification", "settle": "settling"}.get(res["key"][:6], "run")
        counts[what][0] += 1
        bar = "#" * int(30 * len(results) / n)
        status = "ok" if res["error"] is None else f"ERROR: {res['error']}"
        if what == "identification" and res["error"] is None:
            m = int(res["key"].removeprefix("ident_mode"))
            status += (f", resonance {res['frequency_hz']:.2f} Hz (model {choices[m]['frequency_hz']:.2f} Hz), "
                       f"damping ratio {res['damping_ratio']:.4f}, fit misfit {res['rms_misfit'] * 100:.2f} %")
        progress(f"[{bar:<30}] {what} {counts[what][0]}/{counts[what][1]} {res['key']}: {status} "
                 f"({res['wall_s']:.1f} s, CPU {res['cpu_s']:.1f} s; at {time.perf_counter() - t0:.1f} s)")
        if res.get("report"):
            for label, tr in zip(labels, res["report"]["trials"]):
                progress(f"    {label}: peak |q̂ - r| {max(tr['peak_error'][:3]) * 1e9:.1f} nm "
                         "(largest of x, y, z over the learning window)")
            progress("    the learned feedforward's own result: the motion runs that use it, below")
        for kind, keys in runs_of.items():
            if on_kind_done is not None and res["key"] in keys and keys <= results.keys():
                on_kind_done(kind, choices, results)

    _schedule(pool, jobs, workers, on_result)
    total = time.perf_counter() - t0
    runs = sum(r["wall_s"] for r in results.values())
    cpu = sum(r["cpu_s"] for r in results.values())
    progress(f"{counts['run'][1]} runs, {n_settle} common settlings, {n_learn} learning jobs and {n_ident} "
             f"identifications in {total:.1f} s "
             f"with {workers} workers: "
             f"their wall times sum to {runs:.1f} s, their CPU times to {cpu:.1f} s "
             f"({cpu / max(total, 1e-9):.2f} cores busy on average; the rest: worker start-up and "
             f"other processes on this machine)")
    return choices, results


def tables(choices, results):
    out = {}
    for kind in ("standstill", "motion"):
        out[kind] = {}
        for m in modes_of(results, kind):
            e = [results.get(f"{kind}_mode{m}_exp{k}", {}).get("e_l2_nm") for k in (1, 2, 3)]
            ident = results.get(f"ident_mode{m}", {})
            row = {"exp1_nm": e[0], "exp2_nm": e[1], "exp3_nm": e[2], "reduction_pct": None,
                   "position_m": [choices[m]["x_m"], choices[m]["y_m"]], "amplifier": choices[m]["amplifier"],
                   # the model's (the controller's) and the plant's, measured: Exp. 2-4 drive there
                   "frequency_hz": choices[m]["frequency_hz"],
                   "identified_frequency_hz": ident.get("frequency_hz"),
                   "identified_damping_ratio": ident.get("damping_ratio")}
            if None not in e:
                row["reduction_pct"] = analysis.relative_reduction_pct(*e)
            e4 = results.get(f"{kind}_mode{m}_exp4", {}).get("e_l2_nm")
            if e4 is not None:
                # beyond the paper: modal damping instead of the feedforward, eq. (15) likewise
                row["exp4_modal_damping_nm"] = e4
                row["exp4_reduction_pct"] = analysis.relative_reduction_pct(e[0], e[1], e4)
            out[kind][f"mode{m}"] = row
    out["rigid_body_baseline"] = {}
    for kind in ("standstill", "motion"):
        out["rigid_body_baseline"][kind] = {}
        for m in modes_of(results, kind):
            rb = results.get(f"{kind}_mode{m}_rigid", {}).get("e_l2_nm")
            oa = results.get(f"{kind}_mode{m}_exp1", {}).get("e_l2_nm")
            out["rigid_body_baseline"][kind][f"mode{m}"] = {
                "rigid_body_nm": rb, "overactuated_exp1_nm": oa,
                "ratio": None if (rb is None or not oa) else rb / oa,
                "static_rigid_body_nm": results.get(f"{kind}_mode{m}_rigid", {}).get("static_nm"),
                "static_overactuated_exp1_nm": results.get(f"{kind}_mode{m}_exp1", {}).get("static_nm")}
    return out


PAPER = {
    "standstill": {"mode1": (0.07, 82.13, 8.36, 89.90), "mode2": (0.82, 64.65, 7.59, 89.39)},
    "motion": {"mode1": (41.46, 91.96, 68.57, 46.32), "mode2": (26.16, 47.0, 26.73, 97.26)},
}


def format_tables(t):
    lines = []
    for kind, title in (("standstill", "TABLE II  standstill, l2-based norm"), ("motion", "TABLE III  motion, l2-based norm")):
        lines.append(title)
        lines.append(f"{'mode':<6}{'Exp. 1 [nm]':>12}{'Exp. 2 [nm]':>12}{'Exp. 3 [nm]':>12}{'reduction [%]':>15}   paper: Exp. 1/2/3 [nm], reduction [%]")
        for mode_key, r in t[kind].items():
            m = mode_key.removeprefix("mode")
            f = lambda v, w=12, p=2: f"{v:>{w}.{p}f}" if v is not None else f"{'-':>{w}}"
            p = PAPER[kind].get(mode_key)
            paper = f"{p[0]}/{p[1]}/{p[2]}, {p[3]}" if p else "(beyond the paper)"
            lines.append(f"{m:<6}{f(r['exp1_nm'])}{f(r['exp2_nm'])}{f(r['exp3_nm'])}{f(r['reduction_pct'], 15)}   {paper}")
        lines.append("")
    seen = {}
    for kind in ("standstill", "motion"):
        for k, r in t[kind].items():
            if r.get("identified_frequency_hz") is not None:
                seen.setdefault(k, r)
    if seen:
        lines.append("where Exp. 2-4 drive: the plant's resonance, measured by a stepped sine (the model's in brackets)")
        lines.append("  " + ";  ".join(f"mode {k.removeprefix('mode')} {r['identified_frequency_hz']:.2f} Hz "
                                      f"({r['frequency_hz']:.2f}, {100 * (r['identified_frequency_hz'] / r['frequency_hz'] - 1):+.2f} %)"
                                      for k, r in seen.items()))
        lines.append("")
    beyond = [(kind, k.removeprefix("mode"), r) for kind in ("standstill", "motion") for k, r in t[kind].items()
              if r.get("exp4_modal_damping_nm") is not None]
    if beyond:
        lines.append(f"BEYOND THE PAPER  Exp. 4: the disturbance of Exp. 2, no feedforward, modal damping "
                     f"zeta_a = {MODAL_DAMPING} on the estimated modes 1-2")
        lines.append(f"{'':<17}{'Exp. 2 [nm]':>12}{'Exp. 4 [nm]':>12}{'reduction [%]':>15}   (Exp. 3, feedforward: reduction [%])")
        for kind, m, r in beyond:
            lines.append(f"{kind:<10} mode {m}{r['exp2_nm']:>12.2f}{r['exp4_modal_damping_nm']:>12.2f}"
                         f"{r['exp4_reduction_pct']:>15.2f}   ({r['reduction_pct']:.2f})")
        lines.append("")
    lines.append("rigid-body commutation baseline (no disturbance), e_l2 [nm]: rigid-body vs overactuated (Exp. 1)")
    for kind in ("standstill", "motion"):
        for mode_key, r in t["rigid_body_baseline"][kind].items():
            m = mode_key.removeprefix("mode")
            f = lambda v: f"{v:.3f}" if v is not None else "-"
            lines.append(f"  {kind:<10} mode {m} position: {f(r['rigid_body_nm'])} vs {f(r['overactuated_exp1_nm'])}"
                         f";  static (not band-passed): {f(r.get('static_rigid_body_nm'))} vs "
                         f"{f(r.get('static_overactuated_exp1_nm'))}")
    return "\n".join(lines)


def _sig(v, digits=3):
    """`v` with `digits` significant digits, fixed-point (what the tables print)."""
    if v is None:
        return "–"
    if v == 0:
        return "0"
    decimals = max(0, digits - 1 - int(math.floor(math.log10(abs(v)))))
    return f"{v:.{decimals}f}"


def _ratio(r):
    """A ratio to two significant digits, trailing zeros kept (2.0, 0.85, 46)."""
    return f"{r:.0f}" if r >= 10 else f"{r:.1f}" if r >= 1 else f"{r:.2f}" if r >= 0.1 else f"{r:.3f}"


def markdown_table(t):
    """The tables of `t` (as `tables`, with its `settings`) beside the paper's, as one Markdown
    table: e_l2 ours / paper with the ratio, reduction ours / paper with the difference in points.
    The README's and docs/results.md's tables are this text (tests/test_tables.py)."""
    rows = ["| e_ℓ2 [nm], ours / paper (ratio) | Exp. 1 | Exp. 2 | Exp. 3 | reduction [%] (Δ points) |",
            "|---|---|---|---|---|"]
    for kind, name in (("standstill", "Table II, standstill"), ("motion", "Table III, motion")):
        for mode_key, r in t[kind].items():
            p = PAPER[kind].get(mode_key)
            if p is None:
                continue
            cells = []
            for k in (1, 2, 3):
                v = r[f"exp{k}_nm"]
                cells.append(f"{_sig(v)} / {p[k - 1]} ({_ratio(v / p[k - 1])}×)" if v is not None else "–")
            red = r["reduction_pct"]
            cells.append(f"{red:.1f} / {p[3]:.2f} ({red - p[3]:+.1f})" if red is not None else "–")
            rows.append(f"| {name}, mode {mode_key.removeprefix('mode')} | " + " | ".join(cells) + " |")
    return "\n".join(rows)


def format_tracking(t):
    """The rigid-body tracking of every run (capture window), all six DOFs: RMS and peak of q̂ - r
    (the estimate the feedback sees) and of qm - r (the plant's true pose in the metrology frame,
    the frame of r), against the quality bars of docs/design.md section 7 (standstill Exp. 1:
    < 10 nm RMS per translation of q̂ - r; motion: peak < 1 um), for motion also the peak of
    q̂ - r below 100 Hz (`analysis.peak_below_band`: without the modes the interferometers see,
    which Exp. 2 drives at resonance); the peak displacement of the top mirror's corners (the
    plate's edge) by both; and the learning trials of the motion runs' learned feedforward."""
    learned = t.get("settings", {}).get("learn_trials", 0) > 0
    fmt = lambda v, d: " / ".join(f"{x:.{d}f}" for x in v)  # noqa: E731
    rows = {k: r for k, r in sorted(t.get("tracking", {}).items()) if r.get("rms_qhat_minus_r")}
    lines = ["rigid-body tracking over the capture, translations, q̂ - r (estimate) and qm - r (true pose, metrology frame):",
             f"  {'run':<26}{'RMS x / y / z [nm]':>26}{'peak x / y / z [nm]':>28}{'true peak x / y / z [nm]':>30}"]
    for key, r in rows.items():
        rms = np.array(r["rms_qhat_minus_r"][:3]) * 1e9
        peak = np.array(r["peak_qhat_minus_r"][:3]) * 1e9
        true = fmt(np.array(r["peak_true_minus_r"][:3]) * 1e9, 1) if r.get("peak_true_minus_r") else "-"
        note = ""
        if key.endswith("_exp1") and key.startswith("standstill"):
            note = "  (bar < 10 nm RMS: " + ("met" if rms.max() < 10 else "NOT met") + ")"
        if key.startswith("motion"):
            exp = key.rsplit("_", 1)[1]
            low = np.array(r.get("peak_below_100hz") or [np.nan] * 3)[:3] * 1e9
            note = f"  < 100 Hz: {fmt(low, 1)};"
            if learned and exp in LEARNED_FROM:
                note += " learned ff; bar peak < 1000 nm: " + ("met" if peak.max() < 1000 else "NOT met")
            else:
                note += " the paper's controller (no learned ff)"
        lines.append(f"  {key:<26}{fmt(rms, 2):>26}{fmt(peak, 1):>28}{true:>30}{note}")
    lines.append("rotations of the same runs, q̂ - r and qm - r (at the plate's edge, 175 mm from the centre, "
                 "1 nrad moves a point by 0.175 nm):")
    lines.append(f"  {'run':<26}{'RMS rx / ry / rz [nrad]':>30}{'peak rx / ry / rz [nrad]':>32}"
                 f"{'true RMS [nrad]':>30}{'true peak [nrad]':>32}")
    for key, r in rows.items():
        if len(r["rms_qhat_minus_r"]) < 6:
            continue
        rms = np.array(r["rms_qhat_minus_r"][3:6]) * 1e9
        peak = np.array(r["peak_qhat_minus_r"][3:6]) * 1e9
        t_rms = fmt(np.array(r["rms_true_minus_r"][3:6]) * 1e9, 1) if r.get("rms_true_minus_r") else "-"
        t_peak = fmt(np.array(r["peak_true_minus_r"][3:6]) * 1e9, 1) if r.get("peak_true_minus_r") else "-"
        lines.append(f"  {key:<26}{fmt(rms, 1):>30}{fmt(peak, 1):>32}{t_rms:>30}{t_peak:>32}")
    if any(r.get("edge_peak_qhat_minus_r") for r in rows.values()):
        lines.append("the plate's edge: peak displacement of the top mirror's four corners "
                     f"(±{PLATE_MM[0] / 2:g} x ±{PLATE_MM[1] / 2:g} mm) by the six-DOF error, largest over corners and time:")
        lines.append(f"  {'run':<26}{'by q̂ - r, x / y / z [nm]':>30}{'by qm - r, x / y / z [nm]':>30}")
        for key, r in rows.items():
            e_hat, e_true = r.get("edge_peak_qhat_minus_r"), r.get("edge_peak_true_minus_r")
            lines.append(f"  {key:<26}{fmt(np.array(e_hat) * 1e9, 1) if e_hat else '-':>30}"
                         f"{fmt(np.array(e_true) * 1e9, 1) if e_true else '-':>30}")
    if t.get("learning"):
        n = max((len(r["trials"]) for r in t["learning"].values() if r), default=1)
        lines.append("learned feedforward (dlpm ilc, in-process trials from the set point), peak |q̂ - r| of x, y, z "
                     f"over the learning window [nm] per trial ({'; '.join(trial_labels(n))}); "
                     "the learned feedforward itself: the motion runs above")
        for key in sorted(t["learning"]):
            rep = t["learning"][key]
            if rep:
                peaks = [max(tr["peak_error"][:3]) * 1e9 for tr in rep["trials"]]
                cpu = sum(tr["cpu_s"] for tr in rep["trials"])
                lines.append(f"  {key:<28}" + " -> ".join(f"{v:.1f}" for v in peaks) + f"   ({cpu:.1f} s CPU)")
    return "\n".join(lines)




def filled_map(values, n=81):
    """The 25 beams' values (index 5·iy + ix) filled in over the ±100 mm grid by linear
    interpolation: (x, y, value) on n × n points. Linear, because a cubic fill overshoots
    between the beams (a negative worst-case deformation, which cannot be)."""
    from scipy.interpolate import RegularGridInterpolator

    g = np.array([-0.1, -0.05, 0.0, 0.05, 0.1])
    fx, fy = np.meshgrid(np.linspace(-0.1, 0.1, n), np.linspace(-0.1, 0.1, n))
    f = RegularGridInterpolator((g, g), np.asarray(values, dtype=float).reshape(5, 5), method="linear")
    return fx, fy, f(np.column_stack([fy.ravel(), fx.ravel()])).reshape(fx.shape)


def figure(kind, choices, results, out_dir, shared_scale=False):
    """Fig. 6 (standstill) or Fig. 7 (motion): per mode the worst-case deformation (the largest
    |deformation| over the capture) of Exp. 2 and Exp. 3, measured at the 25 auxiliary beams
    (the circles, filled with their own values) and filled in between linearly (so never below
    the smallest nor above the largest beam value), with the top mirror's outline; for motion
    the mirror at the start and the end of the move and, above, the reference trajectory with
    one axis per unit. Each map has its own colour scale unless `shared_scale` (one per mode,
    Exp. 2's), and the Exp. 3 titles say how much finer theirs is."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import Normalize
    from matplotlib.lines import Line2D
    from matplotlib.ticker import MaxNLocator

    out_dir = pathlib.Path(out_dir)

    def mirror(ax, cx, cy, **style):
        hx, hy = PLATE_MM[0] / 2, PLATE_MM[1] / 2
        ax.add_patch(plt.Rectangle((cx * 1e3 - hx, cy * 1e3 - hy), 2 * hx, 2 * hy, fill=False, **style))

    def draw(ax, values, title, centres, vmax):
        fx, fy, filled = filled_map(values)
        levels = MaxNLocator(20).tick_values(0.0, vmax)  # round steps from 0 up to at least vmax
        norm = Normalize(0.0, levels[-1])
        im = ax.contourf(fx * 1e3, fy * 1e3, filled, levels=levels, norm=norm)
        ax.scatter(AUX_X * 1e3, AUX_Y * 1e3, c=np.asarray(values), cmap=im.cmap, norm=norm, s=36,
                   edgecolors="w", linewidths=1.0, zorder=3)
        # one outline at standstill; for a move the start dashed, the end solid
        styles = [{"ec": "b", "lw": 1.5, "ls": "--"}, {"ec": "b", "lw": 1.5}][-len(centres):]
        for (cx, cy), style in zip(centres, styles):
            mirror(ax, cx, cy, **style)
        if len(centres) == 2:
            (x0, y0), (x1, y1) = centres
            ax.annotate("", xy=(x1 * 1e3, y1 * 1e3), xytext=(x0 * 1e3, y0 * 1e3),
                        arrowprops=dict(arrowstyle="->", color="r", lw=1.5))
        ax.set_xlim(-230, 230)
        ax.set_ylim(-230, 230)
        ax.set_aspect("equal")
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("x [mm] (metrology frame)")
        ax.set_ylabel("y [mm]")
        plt.colorbar(im, ax=ax, label="worst-case deformation [nm]")

    name = {"standstill": "fig6_standstill.png", "motion": "fig7_motion.png"}[kind]
    fig_modes = modes_of(results, kind)
    rows = len(fig_modes) + (1 if kind == "motion" else 0)
    height = 4.2 * rows + 0.6
    fig = plt.figure(figsize=(10, height))
    # fixed margins, set before the colorbars take their share of each map's space, instead of
    # tight_layout, which measures every label of every map (40 % of drawing the figure): the
    # margins tight_layout finds for these figures, rounded up, in inches where they are lengths
    # (the legend's row at the bottom, the titles at the top); the gap between a row's two maps
    # holds the left one's colorbar labels and the right one's y axis (checked by eye)
    grid = fig.add_gridspec(rows, 6, left=0.082, right=0.98, bottom=1.2 / height, top=1 - 0.52 / height,
                            wspace=1.7, hspace=0.3)
    r0 = 0
    if kind == "motion":
        res = results.get("motion_mode1_exp1")
        if res and res.get("t"):
            t = np.array(res["t"])
            x = np.array(res["r_x"])
            v = np.gradient(x, t)
            a = np.gradient(v, t)
            for k, (val, label, colour) in enumerate(((x * 1e3, "position x [mm]", "C0"), (v * 1e3, "velocity [mm/s]", "C1"),
                                                      (a, "acceleration [m/s²]", "C2"))):
                ax = fig.add_subplot(grid[0, 2 * k : 2 * k + 2])
                ax.plot(t, val, color=colour)
                ax.set_ylabel(label)
                ax.set_xlabel("t [s] (capture)")
                ax.grid(alpha=0.3)
                if k == 1:
                    ax.set_title(f"reference trajectory of the motion runs: {MOVE_DX * 1e3:.0f} mm along x "
                                 "(at each mode's y, below)", fontsize=10)
        r0 = 1
    for i, m in enumerate(fig_modes):
        maps = {exp: results.get(f"{kind}_mode{m}_{exp}", {}).get("worst_map_nm") for exp in ("exp2", "exp3")}
        peaks = {exp: max(v) if v else None for exp, v in maps.items()}
        for j, exp in enumerate(("exp2", "exp3")):
            ax = fig.add_subplot(grid[r0 + i, 3 * j : 3 * j + 3])
            if not maps[exp]:
                ax.set_axis_off()
                continue
            y = choices[m]["y_m"]
            if kind == "motion":
                centres = [(-MOVE_DX / 2, y), (MOVE_DX / 2, y)]
            else:
                centres = [(choices[m]["x_m"], y)]
            title = f"{kind}, mode {m} ({choices[m]['frequency_hz']:.1f} Hz), {exp.replace('exp', 'Exp. ')}"
            vmax = peaks[exp]
            if exp == "exp3" and peaks["exp2"]:
                if shared_scale:
                    vmax = peaks["exp2"]
                    title += "\n(Exp. 2's colour scale)"
                else:
                    title += f"\n(own colour scale: {peaks['exp2'] / peaks['exp3']:.0f}× finer than Exp. 2's)"
            draw(ax, maps[exp], title, centres, vmax)
    handles = [Line2D([], [], ls="none", marker="o", mfc="0.6", mec="k", label="auxiliary z beam (filled with its value)"),
               Line2D([], [], color="b", lw=1.5, label="top mirror outline (325 mm)" + (" at the end of the move" if kind == "motion" else ""))]
    if kind == "motion":
        handles += [Line2D([], [], color="b", lw=1.5, ls="--", label="top mirror at the start of the move"),
                    Line2D([], [], color="r", lw=1.5, label="travel of the plate's centre")]
    fig.legend(handles=handles, loc="lower center", ncol=2, fontsize=8, frameon=False)
    fig.savefig(out_dir / name, dpi=110)
    plt.close(fig)
