"""`dlpm modes`: the plate's modal model through the CLI.

Claims: the JSON lists the flexible modes ascending with damping; the reference plate is
updated to Table I and keeps modes 4 and 5 apart; `--realism` gives the plant's plate in the same
JSON; a homogeneous free square plate (--plate) reproduces the published frequency
parameters (Gorman 1982 / Leissa 1969, nu = 0.3) within 1 %, with frequencies computed
independently here from lambda; --shapes writes a real PNG; bad input is an error naming the field.
"""
import math
import subprocess

import pytest

# Free square plate, nu = 0.3: lambda = omega a^2 sqrt(rho h / D) (Gorman 1982, Leissa 1969).
PUBLISHED = [13.468, 19.596, 24.270, 34.801, 34.801, 61.093]


def test_reference_plate_json_lists_table_i_frequencies_ascending(dlpm_json):
    out = dlpm_json("modes")
    modes = out["modes"]
    assert [m["index"] for m in modes] == list(range(1, 10))
    f = [m["frequency_hz"] for m in modes]
    assert f == sorted(f)
    for got, want in zip(f[:4], [226.5, 546.5, 698.5, 1050.0]):
        assert got == pytest.approx(want, rel=1e-9)
    assert all(0.0 < m["damping"] < 0.05 for m in modes)
    assert 8.5 < out["rigid_body"]["mass_kg"] < 9.5
    # the 325 x 350 mm plate keeps modes 4 and 5 apart, and no pair of modes 1-6 within 2 %
    assert f[4] / f[3] - 1 >= 0.05
    assert all(f[k] / f[k - 1] - 1 >= 0.02 for k in range(1, 6))
    assert out["realism"] is False


def test_realism_gives_the_plants_plate_in_the_same_json(dlpm_json):
    nominal = dlpm_json("modes")
    real = dlpm_json("modes", "--realism")
    assert real["realism"] is True
    assert set(real) == set(nominal)
    assert [set(m) for m in real["modes"]] == [set(m) for m in nominal["modes"]]
    fn = [m["frequency_hz"] for m in nominal["modes"]]
    fr = [m["frequency_hz"] for m in real["modes"]]
    # the realism's modulus factor 0.97 and 20 g corner mass lower every frequency, by about
    # 1.5 % (sqrt(0.97)) and a little more
    for a, b in zip(fn[:5], fr[:5]):
        assert 0.97 * a < b < 0.99 * a
    # the plant's modes 1-5 are the controller's: the shapes at the 25 auxiliary beams agree
    # (normalised correlation, sign included: the plant's signs follow the nominal modes)
    for mn, mr in zip(nominal["modes"][:5], real["modes"][:5]):
        u, v = mn["w_at_aux"], mr["w_at_aux"]
        dot = sum(p * q for p, q in zip(u, v))
        corr = dot / math.sqrt(sum(p * p for p in u) * sum(q * q for q in v))
        assert corr > 0.98, (mn["index"], corr)
    assert real["rigid_body"]["mass_kg"] == pytest.approx(nominal["rigid_body"]["mass_kg"] + 0.02, rel=1e-9)


def test_homogeneous_square_plate_matches_published_frequency_parameters(dlpm_json):
    a, h, e, nu, rho = 0.5, 0.004, 70e9, 0.3, 2700.0
    out = dlpm_json("modes", "--plate", f"{a},{a},{h},{e},{nu},{rho}")
    d = e * h**3 / (12 * (1 - nu**2))
    for mode, lam in zip(out["modes"], PUBLISHED):
        f_published = lam / (a * a) * math.sqrt(d / (rho * h)) / (2 * math.pi)
        assert mode["frequency_hz"] == pytest.approx(f_published, rel=0.01), mode
    assert out["updating"] is None


def test_shapes_writes_a_png(dlpm_bin, tmp_path):
    png = tmp_path / "shapes.png"
    subprocess.run([str(dlpm_bin), "modes", "--shapes", str(png)], check=True, capture_output=True)
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(data) > 20_000  # four filled contour plots, not an empty canvas


@pytest.mark.parametrize(
    "arg, needle",
    [("1,1,0.01,70e9,0.3", "expected 6"), ("1,1,-0.01,70e9,0.3,2700", "thickness_m"), ("1,1,0.01,x,0.3,2700", "E")],
)
def test_bad_plate_is_an_error_naming_the_field(dlpm_bin, arg, needle):
    r = subprocess.run([str(dlpm_bin), "modes", "--plate", arg, "--json"], capture_output=True, text=True)
    assert r.returncode != 0
    assert needle in r.stderr


def test_reference_plate_has_no_near_pair_after_mode_4(dlpm_json):
    out = dlpm_json("modes")
    f = [m["frequency_hz"] for m in out["modes"]]
    assert out["gap_mode4_to_mode5"] == pytest.approx(f[4] / f[3] - 1, rel=1e-9)
    # The 325 x 350 mm plate is not symmetric about x = y: modes 4/5 are no near pair
    # (docs/design.md §3.4; the square plate had them 0.21 % apart).
    assert out["gap_mode4_to_mode5"] > 0.05
    assert [4, 5] not in out["near_degenerate_pairs"]


def test_bad_config_key_is_an_error_naming_it(dlpm_bin, tmp_path):
    cfg = tmp_path / "plate.json"
    cfg.write_text('{"damping_ratio": -0.1}')
    r = subprocess.run([str(dlpm_bin), "modes", "--config", str(cfg)], capture_output=True, text=True)
    assert r.returncode != 0 and "damping_ratio" in r.stderr and "-0.1" in r.stderr
    cfg.write_text('{"dampingratio": 0.1}')
    r = subprocess.run([str(dlpm_bin), "modes", "--config", str(cfg)], capture_output=True, text=True)
    assert r.returncode != 0 and "dampingratio" in r.stderr
