"""The direct force model of `dlpm` against an independent field computation (magpylib 6.3).

The magnets and coils are rebuilt from `dlpm geometry --json --pose ...` (magnets in the plate
frame, posed here with scipy's rotation R = Rz·Ry·Rx; coils in the stator frame). magpylib
computes B of its own Cuboid magnets at the points of a current discretisation written here
in numpy (Gauss-Legendre, 4 points per 5 mm panel and direction for magnets near the coil,
coarser far away), and the force on the magnets is -sum(J x B dV). Nothing of the Rust
quadrature or field code is used.

Claims: single coil on single magnet, and single coil on the whole plate (wrench about the
centre of mass), at 24 random poses and coils across the stroke, agree to better than 0.5 % of
the pair's peak value.
"""
import numpy as np
import pytest
import magpylib as magpy
from scipy.spatial.transform import Rotation

N_CASES = 24
TOL = 5e-3  # relative to the pair's peak value


def gl(a, b, panels, n):
    x, w = np.polynomial.legendre.leggauss(n)
    edges = np.linspace(a, b, panels + 1)
    lo, hi = edges[:-1, None], edges[1:, None]
    pts = (0.5 * (hi - lo) * (x[None, :] + 1) + lo).ravel()
    wts = (0.5 * (hi - lo) * w[None, :]).ravel()
    return pts, wts


def coil_points(coil, panel, n):
    """Points (m, stator frame) and current elements e = J dV t (m per A) of one coil.

    Rounded rectangle: four straight bundles plus quarter-annulus corners, current density
    N i / (w h), counter-clockwise seen from +z for positive current."""
    cx, cy, cz = coil["center"]
    ax, ay = coil["outer_x"] / 2, coil["outer_y"] / 2
    w, h, ri = coil["bundle_width"], coil["height"], coil["corner_inner_radius"]
    j = coil["turns"] / (w * h)
    kx, ky = ax - w - ri, ay - w - ri
    npan = lambda length: max(1, int(np.ceil(length / panel - 1e-9)))
    zs, wz = gl(-h / 2, h / 2, npan(h), n)
    P, E = [], []

    def bar(x0, x1, y0, y1, d):
        xs, wx = gl(x0, x1, npan(x1 - x0), n)
        ys, wy = gl(y0, y1, npan(y1 - y0), n)
        X, Y, Z = np.meshgrid(xs, ys, zs, indexing="ij")
        W = np.einsum("i,j,k->ijk", wx, wy, wz)
        P.append(np.stack([X.ravel(), Y.ravel(), Z.ravel()], 1))
        E.append(np.outer(W.ravel() * j, d))

    bar(-kx, kx, -ay, -ay + w, (1, 0, 0))
    bar(ax - w, ax, -ky, ky, (0, 1, 0))
    bar(-kx, kx, ay - w, ay, (-1, 0, 0))
    bar(-ax, -ax + w, -ky, ky, (0, -1, 0))
    rs, wr = gl(ri, ri + w, npan(w), n)
    for k, (sx, sy) in enumerate([(1, 1), (-1, 1), (-1, -1), (1, -1)]):
        ts, wt = gl(k * np.pi / 2, (k + 1) * np.pi / 2, npan((ri + w) * np.pi / 2), n)
        R, T, Z = np.meshgrid(rs, ts, zs, indexing="ij")
        W = np.einsum("i,j,k->ijk", wr, wt, wz) * R * j
        P.append(np.stack([sx * kx + (R * np.cos(T)).ravel(), sy * ky + (R * np.sin(T)).ravel(), Z.ravel()], 1))
        E.append(np.stack([-np.sin(T).ravel(), np.cos(T).ravel(), np.zeros(T.size)], 1) * W.ravel()[:, None])
    return np.concatenate(P) + np.array([cx, cy, cz]), np.concatenate(E)


def posed_magnets(geo):
    """magpylib Cuboids at the pose, and their centres (stator frame)."""
    rx, ry, rz = geo["pose"][3:]
    rot = Rotation.from_euler("xyz", [rx, ry, rz])  # extrinsic x, y, z: R = Rz Ry Rx
    assert np.allclose(rot.as_matrix(), np.array(geo["pose_rotation"]), atol=1e-15)
    t = np.array(geo["pose"][:3])
    mags, centres = [], []
    for m in geo["magnets"]:
        own = Rotation.from_euler("z", m["rotation_z_deg"], degrees=True)
        j_local = own.inv().apply(m["polarization_T"])
        c = rot.apply(m["center"]) + t
        mags.append(magpy.magnet.Cuboid(polarization=j_local, dimension=m["size"], position=c, orientation=rot * own))
        centres.append(c)
    return mags, np.array(centres)


def magnet_forces(geo, coil):
    """Force per ampere (N/A) on every magnet from `coil`, magpylib field."""
    mags, centres = posed_magnets(geo)
    fine_p, fine_e = coil_points(coil, 0.005, 4)
    coarse_p, coarse_e = coil_points(coil, 0.02, 3)
    c = np.array(coil["center"])
    half = np.array([coil["outer_x"], coil["outer_y"], coil["height"]]) / 2
    # distance of the magnet centre from the coil's box: fine rule within 45 mm
    d = np.linalg.norm(np.maximum(np.abs(centres - c) - half, 0.0), axis=1)
    near = d < 0.045
    forces = np.zeros((len(mags), 3))
    for sel, p, e in [(near, fine_p, fine_e), (~near, coarse_p, coarse_e)]:
        idx = np.flatnonzero(sel)
        if idx.size == 0:
            continue
        b = magpy.getB([mags[i] for i in idx], p, squeeze=False)[:, 0, 0]  # (n_src, n_pts, 3)
        b = b.reshape(len(idx), len(p), 3)
        forces[idx] = -np.cross(e[None, :, :], b).sum(axis=1)
    return forces, centres


@pytest.fixture(scope="module")
def cases(dlpm_json):
    rng = np.random.default_rng(20261212)
    nominal = dlpm_json("geometry")
    z0 = nominal["pose"][2]
    out = []
    for k in range(N_CASES):
        pose = [rng.uniform(-0.17, 0.17), rng.uniform(-0.17, 0.17), z0 + rng.uniform(-0.0005, 0.002),
                rng.uniform(-1e-3, 1e-3), rng.uniform(-1e-3, 1e-3), rng.uniform(-0.01, 0.01)]
        ptxt = ",".join(f"{v:.17g}" for v in pose)
        geo = dlpm_json("geometry", "--pose", ptxt)
        # a random active coil that lies under the plate (its centre within 130 mm of the CoM)
        coils = {c["id"]: c for c in geo["coils"]}
        under = [i for i in geo["active_coils"]
                 if max(abs(coils[i]["center"][0] - pose[0]), abs(coils[i]["center"][1] - pose[1])) < 0.13]
        cid = int(rng.choice(under))
        rust = dlpm_json("force", "--pose", ptxt, "--coil", str(cid), "--direct")
        mag_f, centres = magnet_forces(geo, coils[cid])
        out.append(dict(pose=pose, geo=geo, coil=cid, rust=rust, magpy=mag_f, centres=centres))
    return out


def test_single_coil_on_single_magnet_matches_magpylib(cases):
    worst = 0.0
    for c in cases:
        fr = np.array(c["rust"]["per_magnet_N_per_A"])
        fm = c["magpy"]
        peak = np.linalg.norm(fm, axis=1).max()  # the strongest pair of this coil and pose
        strongest = np.argmax(np.linalg.norm(fm, axis=1))
        assert peak > 0.05, f"coil {c['coil']} too far from the plate for a meaningful check"
        # the strongest magnet, and two more: one random, one of the Halbach magnets
        for j in [strongest, (7 * c["coil"]) % len(fm), 85 + (3 * c["coil"]) % 196]:
            err = np.abs(fr[j] - fm[j]).max() / peak
            worst = max(worst, err)
            assert err < TOL, f"coil {c['coil']} magnet {j}: dlpm {fr[j]} magpylib {fm[j]}"
        # every pair
        err_all = np.abs(fr - fm).max() / peak
        worst = max(worst, err_all)
        assert err_all < TOL
    print(f"\nworst per-magnet error / pair peak over {len(cases)} cases: {worst:.2e}")


def test_single_coil_on_whole_plate_wrench_matches_magpylib(cases):
    rel = []
    for c in cases:
        com = np.array(c["geo"]["plate"]["com"])
        fm = c["magpy"]
        force = fm.sum(0)
        torque = np.cross(c["centres"] - com, fm).sum(0)
        wm = np.concatenate([force, torque])
        wr = np.array(c["rust"]["wrench_per_A"])
        fpk, tpk = np.abs(force).max(), np.abs(torque).max()
        e = max(np.abs(wr[:3] - wm[:3]).max() / fpk, np.abs(wr[3:] - wm[3:]).max() / tpk)
        rel.append(e)
        assert e < TOL, f"coil {c['coil']} pose {c['pose']}: dlpm {wr} magpylib {wm}"
    print(f"\nworst wrench error (per force / torque peak) over {len(cases)} cases: {max(rel):.2e}")
