"""The electromagnetic CLI of `dlpm`: the JSON schema of `dlpm geometry` and `dlpm force`,
and that bad input is rejected with a message naming the field (no panic)."""
import json
import subprocess

import numpy as np


def run(dlpm_bin, *args):
    return subprocess.run([str(dlpm_bin), *args], capture_output=True, text=True)


def test_geometry_json_has_the_documented_schema_and_reference_numbers(dlpm_json):
    g = dlpm_json("geometry", "--pose", "0.01,-0.02,0.008,0,0,0.001")
    assert set(g["plate"]) >= {"mass_kg", "com", "inertia"}
    assert 8.5 < g["plate"]["mass_kg"] < 9.5
    assert np.allclose(g["plate"]["com"], [0.01, -0.02, 0.008])
    inertia = np.array(g["plate"]["inertia"])
    assert inertia.shape == (3, 3) and np.allclose(inertia, inertia.T) and np.all(np.linalg.eigvalsh(inertia) > 0)
    assert len(g["magnets"]) == 281
    for m in g["magnets"]:
        assert set(m) >= {"center", "size", "rotation_z_deg", "polarization_T"}
        assert abs(np.linalg.norm(m["polarization_T"]) - 1.23) < 1e-12
    assert sum(1 for m in g["magnets"] if abs(m["polarization_T"][2]) > 0) == 85
    assert len(g["coils"]) == 160
    keys = {"id", "layer", "quadrant", "amplifier", "center", "outer_x", "outer_y", "bundle_width", "height", "turns", "conductor_axis"}
    for c in g["coils"]:
        assert set(c) >= keys
        assert c["layer"] in ("top", "bottom") and c["conductor_axis"] == ("x" if c["layer"] == "top" else "y")
    assert len(g["active_coils"]) == 40
    amps = sorted(next(c for c in g["coils"] if c["id"] == i)["amplifier"] for i in g["active_coils"])
    assert amps == list(range(1, 41))


def test_force_json_has_per_magnet_forces_and_a_wrench_consistent_with_them(dlpm_json):
    pose = "0.02,0.03,0.0078,0,0,0"
    g = dlpm_json("geometry", "--pose", pose)
    coil = g["active_coils"][4]
    f = dlpm_json("force", "--pose", pose, "--coil", str(coil), "--direct")
    per = np.array(f["per_magnet_N_per_A"])
    assert per.shape == (281, 3)
    assert np.allclose(per.sum(0), f["wrench_per_A"][:3], rtol=1e-9, atol=1e-12)
    lever = np.array([m["center"] for m in g["magnets"]])  # plate frame = stator axes at zero rotation
    assert np.allclose(np.cross(lever, per).sum(0), f["wrench_per_A"][3:], rtol=1e-9, atol=1e-12)


def test_bad_input_is_rejected_naming_the_field(dlpm_bin, dlpm_json, tmp_path):
    r = run(dlpm_bin, "force", "--pose", "0,0,nan,0,0,0", "--coil", "3", "--direct")
    assert r.returncode != 0 and "pose.z" in r.stderr and "panicked" not in r.stderr
    r = run(dlpm_bin, "force", "--pose", "0,0,0.008,0,0,0", "--coil", "161", "--direct")
    assert r.returncode != 0 and "--coil" in r.stderr
    cfg = json.loads(run(dlpm_bin, "geometry", "--print-config").stdout)
    assert len(cfg["plate"]["magnets"]) == 281

    def rejected(mutate, *expect):
        c = json.loads(json.dumps(cfg))
        mutate(c)
        path = tmp_path / "g.json"
        path.write_text(json.dumps(c))
        r = run(dlpm_bin, "geometry", "--config", str(path))
        assert r.returncode != 0 and "panicked" not in r.stderr, r.stderr
        for e in expect:
            assert e in r.stderr, r.stderr

    def overlap(c):
        c["plate"]["magnets"][1]["center_m"] = c["plate"]["magnets"][0]["center_m"]

    rejected(overlap, "plate.magnets[0]", "overlap")
    rejected(lambda c: c["coils"]["coils"][3].__setitem__("bundle_width_m", -0.01), "coils.coils[3].bundle_width_m", "-0.01")
    rejected(lambda c: c["stroke"].__setitem__("max_gap_mm", 3.0), "max_gap_mm")
    rejected(lambda c: c["plate"]["magnets"][7]["size_m"].__setitem__(2, 0.0), "plate.magnets[7].size_m[2]")
    # the default configuration written back is accepted
    (tmp_path / "ok.json").write_text(json.dumps(cfg))
    assert run(dlpm_bin, "geometry", "--config", str(tmp_path / "ok.json")).returncode == 0
