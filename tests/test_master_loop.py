"""The compiled loop of the Python master (crate master-loop, `master.run(compiled=True)`, the
default when its library is there) against the Python loop (`compiled=False`): the same FMI
calls in the same order, so the same recorded table and the same CSV trace, bit for bit, and the
same error at the same row when a run stops."""
import gzip

import numpy as np
import pytest

from dlpm_cosim import master

PLANT = {"realism": True, "y0": -0.02}
CTRL = {"y_ref": -0.02, "dist_amp": 0.3, "dist_freq": 222.1, "dist_coil": 11}


def test_the_compiled_loop_records_the_python_loops_table_and_trace(dist_dir, tmp_path):
    runs = {}
    for compiled in (False, True):
        csv = tmp_path / f"trace_{compiled}.csv.gz"
        runs[compiled] = master.run(dist_dir, 0.25, plant_params=PLANT, controller_params=CTRL, csv_path=csv,
                                    csv_from=0.05, compiled=compiled)
        assert runs[compiled].error is None
    a, b = runs[False], runs[True]
    assert a.data.keys() == b.data.keys() and "offset_meas" in a.data
    for key in a.data:
        assert a[key].tobytes() == b[key].tobytes(), key
    assert gzip.open(tmp_path / "trace_False.csv.gz").read() == gzip.open(tmp_path / "trace_True.csv.gz").read()
    # and the offset reading unconnected takes the same path through both
    c = [master.run(dist_dir, 0.02, plant_params=PLANT, controller_params=CTRL, offset_reading=False,
                    compiled=compiled)["i"] for compiled in (False, True)]
    assert c[0].tobytes() == c[1].tobytes()


def test_a_run_that_stops_stops_at_the_same_row_with_the_same_error(dist_dir):
    # a fast move past where the auxiliary beams stay on the top mirror (about 55 mm): the plant
    # refuses the step whose readings miss it, 0.158 s in
    move = {"traj_dx": 0.1, "t_move": 0.01, "v_max": 0.5, "a_max": 20.0, "j_max": 4000.0, "s_max": 1e6}
    got = {}
    for compiled in (False, True):
        r = master.run(dist_dir, 0.5, controller_params=move, compiled=compiled)
        assert r.error is not None and r.error.which == "plant" and "misses the top mirror" in str(r.error), r.error
        got[compiled] = r
    assert len(got[False].t) == len(got[True].t)
    assert str(got[False].error) == str(got[True].error)
    assert got[False]["q"].tobytes() == got[True]["q"].tobytes()


def test_compiled_true_without_the_library_says_so(dist_dir, monkeypatch):
    monkeypatch.setattr(master, "_LOOP_FN", [None])
    with pytest.raises(FileNotFoundError, match="libmaster_loop.so"):
        master.run(dist_dir, 0.001, compiled=True)
    # and the default then steps in Python
    assert master.run(dist_dir, 0.001).error is None


def test_the_progress_callback_sees_the_same_steps_in_both_loops(dist_dir):
    seen = {}
    for compiled in (False, True):
        calls = []
        master.run(dist_dir, 0.25, progress=lambda k, n, calls=calls: calls.append((k, n)), compiled=compiled)
        seen[compiled] = calls
    assert seen[False] == seen[True] == [(0, 2500), (1000, 2500), (2000, 2500)]
