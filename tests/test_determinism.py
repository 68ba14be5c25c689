"""Determinism and isolation of the assembled system, realism of docs/design.md §3.7 on
and the interferometer noise on (seeded):

- the same seed gives bit-identical recorded arrays in two runs of the Python master
  (`dlpm_cosim.master.run`), another seed different ones;
- two plant-controller pairs in one process (one loaded copy of each library, seeds 7 and 8),
  stepped concurrently from two threads, give the same arrays as each run alone;
- the FMU states of both FMUs taken in the middle of an assembled run (fmi2GetFMUstate and
  fmi2SerializeFMUstate) continue bit-identically when restored into the same instances and
  when deserialised into fresh ones.

The loop of `Pair` is the master's own communication scheme (Jacobi, docs/design.md §5
connections); the first test checks that it records the same arrays as `master.run`, bit for
bit, so the thread and state checks are about the same assembled run. "Alone" is each pair
run by itself from its state right after initialisation (restored with fmi2SetFMUstate), so
that 0.1 s of two pairs costs two initialisations, not four.
"""
import threading

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from dlpm_cosim import master
from fmu_util import Recorder

H = 1e-4
T_END = 0.1
N = int(round(T_END / H))
N_MID = N // 2
PLANT = {"realism": True, "seed": 7}
# Recorded per communication point, in master.RECORDED's order.
PLANT_OUT = ["y", "zaux", "q", "qf", "gap", "offset_meas"]
CTRL_OUT = ["qhat", "r", "qfhat", "i"]


SIZES = {"y": 9, "zaux": 25, "q": 6, "qf": 9, "gap": 1, "offset_meas": 6, "qhat": 6, "r": 6, "qfhat": 3, "i": 40}


def indexed(base, n):
    return [f"{base}[{k}]" for k in range(1, n + 1)]


def recorded_names(key):
    return indexed(key, SIZES[key]) if SIZES[key] > 1 else [key]


@pytest.fixture(scope="module")
def unzipped(dist_dir, tmp_path_factory):
    """Each FMU extracted once, so that every instance below uses one loaded library."""
    out = {}
    for name in ("DLPMPlant", "DLPMController"):
        d = tmp_path_factory.mktemp(name)
        extract(str(dist_dir / f"{name}.fmu"), str(d))
        out[name] = (str(d), read_model_description(str(dist_dir / f"{name}.fmu")))
    return out


class Fmu:
    def __init__(self, unzipped, model, instance):
        unzip_dir, md = unzipped[model]
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.rec = Recorder()
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip_dir,
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=instance)
        self.fmu.instantiate(callbacks=self.rec.callbacks)

    def vrs(self, names):
        return [self.vr[n] for n in names]


class Pair:
    """A plant and a controller connected as in `master.run`."""

    def __init__(self, unzipped, tag, plant_params, initialise=True):
        self.p = Fmu(unzipped, "DLPMPlant", f"plant-{tag}")
        self.c = Fmu(unzipped, "DLPMController", f"controller-{tag}")
        p, c = self.p, self.c
        self.vr_y, self.vr_cy = p.vrs(indexed("y", 9)), c.vrs(indexed("y", 9))
        self.vr_pi, self.vr_ci = p.vrs(indexed("i", 40)), c.vrs(indexed("i", 40))
        self.vr_psel, self.vr_csel = p.vrs(indexed("sel", 40)), c.vrs(indexed("sel", 40))
        self.vr_poff, self.vr_coff = p.vrs(indexed("offset_meas", 6)), c.vrs(indexed("offset_meas", 6))
        self.rec_p = p.vrs([n for k in PLANT_OUT for n in recorded_names(k)])
        self.rec_c = c.vrs([n for k in CTRL_OUT for n in recorded_names(k)])
        if initialise:
            for u in (p, c):
                u.fmu.setupExperiment(startTime=0.0, stopTime=T_END)
            for name, value in plant_params.items():
                if isinstance(value, bool):
                    p.fmu.setBoolean([p.vr[name]], [value])
                else:
                    p.fmu.setInteger([p.vr[name]], [value])
            p.fmu.enterInitializationMode()
            c.fmu.enterInitializationMode()
            p.fmu.exitInitializationMode()
            c.fmu.setReal(self.vr_cy, p.fmu.getReal(self.vr_y))
            c.fmu.setReal(self.vr_coff, p.fmu.getReal(self.vr_poff))
            c.fmu.exitInitializationMode()

    def segment(self, k0, k1):
        """Rows of the recorded outputs at k0..k1; steps from k0 to k1."""
        p, c = self.p.fmu, self.c.fmu
        rows = []
        for k in range(k0, k1 + 1):
            t = k * H
            row_p, row_c = p.getReal(self.rec_p), c.getReal(self.rec_c)
            rows.append(row_p + row_c)
            if k == k1:
                break
            c.setReal(self.vr_cy, p.getReal(self.vr_y))
            c.setReal(self.vr_coff, p.getReal(self.vr_poff))
            p.setReal(self.vr_pi, c.getReal(self.vr_ci))
            p.setInteger(self.vr_psel, c.getInteger(self.vr_csel))
            c.doStep(currentCommunicationPoint=t, communicationStepSize=H)
            p.doStep(currentCommunicationPoint=t, communicationStepSize=H)
        return np.array(rows)

    def states(self):
        return [u.fmu.getFMUstate() for u in (self.p, self.c)]

    def restore(self, states):
        for u, s in zip((self.p, self.c), states):
            u.fmu.setFMUstate(s)

    def close(self):
        for u in (self.p, self.c):
            u.fmu.terminate()
            u.fmu.freeInstance()


def as_master_arrays(rows):
    keys = PLANT_OUT + CTRL_OUT
    ends = np.cumsum([len(recorded_names(k)) for k in keys])[:-1]
    return dict(zip(keys, np.split(rows, [int(e) for e in ends], axis=1)))


def assert_same_as_master(rows, result, k0=0):
    got = as_master_arrays(rows)
    for key, arr in got.items():
        want = result[key][k0 : k0 + len(arr)]
        assert arr.shape == want.shape and arr.tobytes() == want.tobytes(), key


@pytest.fixture(scope="module")
def master_runs(dist_dir):
    runs = []
    for _ in range(2):
        r = master.run(dist_dir, T_END, plant_params=PLANT)
        assert r.error is None, r.error
        runs.append(r)
    return runs


@pytest.fixture(scope="module")
def pairs(unzipped):
    made = {seed: Pair(unzipped, f"seed{seed}", {**PLANT, "seed": seed}) for seed in (7, 8)}
    initial = {seed: p.states() for seed, p in made.items()}
    yield made, initial
    for p in made.values():
        p.close()


@pytest.fixture(scope="module")
def alone(pairs):
    made, initial = pairs
    rows = {}
    for seed, p in made.items():
        p.restore(initial[seed])
        rows[seed] = p.segment(0, N)
    return rows


def test_same_seed_gives_bit_identical_recorded_arrays_in_two_master_runs(master_runs, alone):
    a, b = master_runs
    keys = PLANT_OUT + CTRL_OUT
    assert len(a.t) == N + 1
    for key in keys:
        assert a[key].tobytes() == b[key].tobytes(), key
    # The loop of Pair is the master's run, bit for bit ...
    assert_same_as_master(alone[7], a)
    # ... and the seed matters (noise and magnet scatter): otherwise the above proves nothing.
    other = as_master_arrays(alone[8])
    assert not np.array_equal(a["y"], other["y"]) and not np.array_equal(a["i"], other["i"])
    print(f"{len(keys)} recorded arrays, {N + 1} rows each: bit-identical for seed 7; seed 8 differs")


def test_two_pairs_stepped_concurrently_from_two_threads_match_each_run_alone(pairs, alone):
    made, initial = pairs
    for seed, p in made.items():
        p.restore(initial[seed])
    rows, errors = {}, []
    start = threading.Barrier(len(made))

    def work(seed):
        try:
            start.wait()
            rows[seed] = made[seed].segment(0, N)
        except Exception as e:  # reported below, with the thread's seed
            errors.append((seed, e))

    threads = [threading.Thread(target=work, args=(seed,)) for seed in made]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors
    for seed in made:
        assert rows[seed].tobytes() == alone[seed].tobytes(), seed
    print(f"two pairs (seeds 7, 8) on two threads, {N} steps each: bit-identical to each alone")


def test_both_fmu_states_saved_mid_run_continue_bit_identically_restored_and_deserialised(unzipped, pairs, alone):
    made, initial = pairs
    pair = made[7]
    pair.restore(initial[7])
    first = pair.segment(0, N_MID)
    states = pair.states()
    blobs = [u.fmu.serializeFMUstate(s) for u, s in zip((pair.p, pair.c), states)]
    cont = pair.segment(N_MID, N)
    assert np.vstack([first, cont[1:]]).tobytes() == alone[7].tobytes()
    # Restored into the same instances.
    pair.restore(states)
    again = pair.segment(N_MID, N)
    assert again.tobytes() == cont.tobytes()
    # Deserialised into fresh, never initialised instances (of the same process).
    fresh = Pair(unzipped, "fresh", PLANT, initialise=False)
    fresh.restore([u.fmu.deSerializeFMUstate(b) for u, b in zip((fresh.p, fresh.c), blobs)])
    third = fresh.segment(N_MID, N)
    assert third.tobytes() == cont.tobytes()
    for u, s in zip((pair.p, pair.c), states):
        u.fmu.freeFMUstate(s)
    print(f"state at t = {N_MID * H} s ({len(blobs[0])} + {len(blobs[1])} serialised bytes): "
          f"{N - N_MID} more steps bit-identical restored and deserialised")
    fresh.close()
