use super::*;
use crate::em::field::cuboid_b;
use crate::geometry::{Coil, Geometry, Pose};
use crate::rng::Rng;
use nalgebra::Vector3;

fn model(q: Quadrature) -> DirectModel {
    DirectModel::new(&Geometry::reference(), q).unwrap()
}

fn model_of(g: &Geometry) -> DirectModel {
    DirectModel::new(g, Quadrature::default()).unwrap()
}

/// Random poses in the stroke, and a coil under the plate for each.
fn random_cases(n: usize, seed: u64) -> Vec<(Pose, usize)> {
    let g = Geometry::reference();
    let mut rng = Rng::new(seed);
    let mut u = |a: f64, b: f64| a + (b - a) * rng.uniform();
    (0..n)
        .map(|k| {
            let nominal = g.nominal_pose(0.0, 0.0);
            let pose = Pose::from_array([
                u(-0.17, 0.17),
                u(-0.17, 0.17),
                nominal.z_m + u(-0.0005, 0.002),
                u(-1e-3, 1e-3),
                u(-1e-3, 1e-3),
                u(-0.01, 0.01),
            ]);
            let active = g.coils.active_coils(&pose);
            (pose, active[(k * 7) % active.len()])
        })
        .collect()
}

#[test]
fn gauss_legendre_integrates_polynomials_of_degree_2n_minus_1_exactly() {
    for n in 1..=12 {
        let (x, w) = gauss_legendre(n);
        for deg in 0..(2 * n) {
            let got: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(deg as i32)).sum();
            let exact = if deg % 2 == 1 {
                0.0
            } else {
                2.0 / (deg as f64 + 1.0)
            };
            assert!(
                (got - exact).abs() < 1e-13,
                "n {n} deg {deg}: {got} vs {exact}"
            );
        }
    }
}

#[test]
fn quadrature_order_convergence_table() {
    // Reference: order 7 on 2.5 mm panels without the coarse far rules. Errors: worst over
    // all (coil, magnet) pairs of |f − f_ref| / (largest |f_ref| of any pair), and of the
    // total force of a coil / the largest total force. "pure": far rules off (the
    // Gauss–Legendre convergence itself); "default": with the default far rules.
    let reference = model(Quadrature {
        order: 7,
        panel_min_m: 0.0025,
        mid_factor: 1e9,
        far_factor: 1e9,
        ..Default::default()
    });
    let cases = random_cases(4, 11);
    let refs: Vec<_> = cases
        .iter()
        .map(|(p, c)| {
            reference
                .coil_forces(p, reference.geometry().coils.coil(*c).unwrap())
                .unwrap()
        })
        .collect();
    let peak_pair = refs
        .iter()
        .flat_map(|r| r.0.iter().map(|f| f.norm()))
        .fold(0.0, f64::max);
    let norm3 = |w: &[f64; 6]| (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
    let peak_force = refs.iter().map(|r| norm3(&r.1)).fold(0.0, f64::max);
    let errors = |m: &DirectModel| {
        let (mut e_pair, mut e_force): (f64, f64) = (0.0, 0.0);
        for ((p, c), r) in cases.iter().zip(&refs) {
            let (f, w) = m
                .coil_forces(p, m.geometry().coils.coil(*c).unwrap())
                .unwrap();
            for (a, b) in f.iter().zip(&r.0) {
                e_pair = e_pair.max((a - b).norm() / peak_pair);
            }
            let dw = [w[0] - r.1[0], w[1] - r.1[1], w[2] - r.1[2], 0.0, 0.0, 0.0];
            e_force = e_force.max(norm3(&dw) / peak_force);
        }
        (e_pair, e_force)
    };
    println!("order | pure: pair err | pure: force err | default: pair err | default: force err | evals for M^M");
    let pose = Geometry::reference().nominal_pose(0.013, -0.021);
    let mut pure = Vec::new();
    for order in 1..=5 {
        let mp = model(Quadrature {
            order,
            mid_factor: 1e9,
            far_factor: 1e9,
            ..Default::default()
        });
        let md = model(Quadrature::with_order(order));
        let (pp, pf) = errors(&mp);
        let (dp, df) = errors(&md);
        let plate = md.place(&pose);
        let evals = md.count_evaluations(&plate, &md.geometry().coils.active_coils(&pose));
        println!("{order:5} | {pp:.2e} | {pf:.2e} | {dp:.2e} | {df:.2e} | {evals}");
        pure.push(pp);
        if order == Quadrature::default().order {
            assert!(dp < 1e-3, "default rule: pair error {dp}");
        }
    }
    // geometric convergence of the Gauss–Legendre rule: each order gains a factor ≥ 3
    for k in 1..pure.len() {
        assert!(
            pure[k] < pure[k - 1] / 3.0,
            "no geometric convergence: {pure:?}"
        );
    }
}

/// B of the coil (Biot–Savart over the same current elements) at `p`.
fn coil_b(m: &DirectModel, coil: &Coil, p: &Vector3<f64>) -> Vector3<f64> {
    let tpl = m.template(coil).unwrap();
    let c = Vector3::from(coil.center_m);
    let mut b = Vector3::zeros();
    for seg in &tpl.segments {
        for q in &seg.rules[0] {
            let r = p - (q.p + c);
            b += q.e.cross(&r) / r.norm().powi(3);
        }
    }
    b * 1e-7
}

#[test]
fn force_on_magnets_is_minus_the_force_on_the_coil_computed_from_the_coil_field() {
    // Independent route: the coil's own field (Biot–Savart) acting on the magnet's surface
    // charges σ = J·n/μ0: F_magnet = ∮ σ B_coil dA. Gap 6 mm so that point elements are a
    // good model of the coil's field at the magnet faces.
    let g = Geometry::reference();
    let m = model(Quadrature {
        order: 4,
        panel_min_m: 0.0025,
        ..Default::default()
    });
    let mut pose = g.nominal_pose(0.0, 0.0);
    pose.z_m += 0.005;
    let plate = m.place(&pose);
    let coil = g
        .coils
        .coil(g.coils.active_coils(&pose)[2])
        .unwrap()
        .clone();
    let (f, _) = m.coil_forces(&pose, &coil).unwrap();
    let (x, w) = gauss_legendre(10);
    let mu0 = 4e-7 * std::f64::consts::PI;
    // the three magnets with the largest force
    let mut idx: Vec<usize> = (0..f.len()).collect();
    idx.sort_by(|a, b| f[*b].norm().total_cmp(&f[*a].norm()));
    for &j in &idx[..3] {
        let pm = &plate.magnets[j];
        let h = pm.half_m;
        let jw = pm.rot * pm.j_own_t; // polarisation, stator axes
        let mut fm = Vector3::zeros();
        for axis in 0..3 {
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            for side in [-1.0, 1.0] {
                let mut n_own = Vector3::zeros();
                n_own[axis] = side;
                let sigma = jw.dot(&(pm.rot * n_own)) / mu0;
                if sigma.abs() < 1e-12 {
                    continue;
                }
                for (a, wa) in x.iter().zip(&w) {
                    for (b, wb) in x.iter().zip(&w) {
                        let mut p = Vector3::zeros();
                        p[axis] = side * h[axis];
                        p[u] = a * h[u];
                        p[v] = b * h[v];
                        let area = wa * wb * h[u] * h[v];
                        fm += coil_b(&m, &coil, &(pm.rot * p + pm.center_m)) * (sigma * area);
                    }
                }
            }
        }
        let err = (fm - f[j]).norm() / f[j].norm();
        assert!(
            err < 2e-3,
            "magnet {j}: Lorentz {:?} vs charges {:?} ({err:.2e})",
            f[j],
            fm
        );
    }
}

#[test]
fn z_force_of_a_coil_reverses_when_it_moves_by_one_pole_pitch() {
    // The 45° array's field is a wave along x plus a wave along y, each of period 2·τ_p.
    // (1) Moving a coil by τ_p across its conductors flips the wave its long bundles see;
    // with the coil centred τ_p/2 off a main-magnet column along the conductors, the end
    // bundles' share of the force vanishes (first harmonic), so the z and the across
    // force reverse. (2) Moving it by τ_p in x and in y (one lattice step) reverses the
    // whole magnetisation pattern under it: every component reverses, at any position.
    let g = Geometry::reference();
    let m = model(Quadrature::default());
    let pose = g.nominal_pose(0.0, 0.0);
    let tp = g.plate.design.pole_pitch_m;
    let com = g.plate.mass_properties().com_build_m;
    let lattice_centre = [pose.x_m - com.x, pose.y_m - com.y];
    let check = |a: &Coil, shift: [f64; 2], comps: &[usize]| {
        let mut b = a.clone();
        b.center_m[0] += shift[0];
        b.center_m[1] += shift[1];
        let (_, wa) = m.coil_forces(&pose, a).unwrap();
        let (_, wb) = m.coil_forces(&pose, &b).unwrap();
        let peak = comps.iter().map(|k| wa[*k].abs()).fold(0.0, f64::max);
        assert!(peak > 1.0, "coil {}: force too small {wa:?}", a.id);
        for &k in comps {
            assert!(
                (wa[k] + wb[k]).abs() < 0.03 * peak,
                "coil {} shift {shift:?} component {k}: {} vs {}",
                a.id,
                wa[k],
                wb[k]
            );
        }
    };
    // top layer: conductors along x, across = y
    let mut top = g.coils.coil(7).unwrap().clone();
    top.center_m[0] = lattice_centre[0] + 0.5 * tp;
    top.center_m[1] = lattice_centre[1] + 0.006;
    check(&top, [0.0, tp], &[1, 2]);
    let mut bottom = g.coils.coil(27).unwrap().clone();
    bottom.center_m[0] = lattice_centre[0] + 0.004;
    bottom.center_m[1] = lattice_centre[1] + 0.5 * tp;
    check(&bottom, [tp, 0.0], &[0, 2]);
    for c in [&mut top, &mut bottom] {
        c.center_m[0] = lattice_centre[0] + 0.0071;
        c.center_m[1] = lattice_centre[1] - 0.0133;
        check(c, [tp, tp], &[0, 1, 2]);
    }
}

#[test]
fn mirrored_coil_position_gives_mirrored_forces() {
    // The array satisfies J(P r) = P J(r) for the mirrors y → −y and x → −x about the
    // lattice centre (J transforms like a polar vector, so the physical mirror image is the
    // array with all magnets flipped); a coil's current loop reverses its sense under a
    // mirror. Both signs cancel: f_{j'}(mirrored coil) = P f_j(coil), j' = mirror of j.
    let g = Geometry::reference();
    let m = model(Quadrature::default());
    let pose = g.nominal_pose(0.0, 0.0);
    let plate = m.place(&pose);
    let com = g.plate.mass_properties().com_build_m;
    let centre = [pose.x_m - com.x, pose.y_m - com.y];
    for axis in 0..2 {
        for coil_id in [3usize, 33] {
            let mut a = g.coils.coil(coil_id).unwrap().clone();
            a.center_m[0] = centre[0] + 0.0123;
            a.center_m[1] = centre[1] + 0.0311;
            let mut b = a.clone();
            b.center_m[axis] = 2.0 * centre[axis] - a.center_m[axis];
            let (fa, _) = m.coil_forces(&pose, &a).unwrap();
            let (fb, _) = m.coil_forces(&pose, &b).unwrap();
            let peak = fa.iter().map(|f| f.norm()).fold(0.0, f64::max);
            for (j, mj) in plate.magnets.iter().enumerate() {
                let mut target = mj.center_m;
                target[axis] = 2.0 * centre[axis] - target[axis];
                let jm = plate
                    .magnets
                    .iter()
                    .position(|o| (o.center_m - target).norm() < 1e-9)
                    .unwrap();
                let mut expect = fa[j];
                expect[axis] = -expect[axis];
                assert!(
                    (fb[jm] - expect).norm() < 2e-3 * peak,
                    "axis {axis} coil {coil_id} magnet {j}"
                );
            }
        }
    }
}

#[test]
fn wrench_matrix_is_t_times_magnet_force_matrix_and_matches_per_coil_wrench() {
    let g = Geometry::reference();
    let m = model(Quadrature::with_order(2));
    let pose = Pose::from_array([0.03, -0.05, g.nominal_pose(0.0, 0.0).z_m, 5e-4, -3e-4, 2e-3]);
    let ActiveMatrices { active, mm, mr } = m.active_matrices(&pose, 2).unwrap();
    assert_eq!(
        (mm.nrows(), mm.ncols(), mr.nrows(), mr.ncols()),
        (3 * 281, 40, 6, 40)
    );
    for k in [0, 19, 25] {
        let (_, w) = m
            .coil_forces(&pose, g.coils.coil(active[k]).unwrap())
            .unwrap();
        for r in 0..6 {
            assert!((mr[(r, k)] - w[r]).abs() < 1e-9 * (1.0 + w[r].abs()));
        }
    }
}

#[test]
fn bad_quadrature_is_rejected_naming_the_field() {
    let e = DirectModel::new(&Geometry::reference(), Quadrature::with_order(0)).unwrap_err();
    assert!(e.contains("quadrature.order"), "{e}");
    let q = Quadrature {
        panel_min_m: f64::NAN,
        ..Default::default()
    };
    assert!(DirectModel::new(&Geometry::reference(), q)
        .unwrap_err()
        .contains("quadrature.panel_min_m"));
}

#[test]
fn m_r_keeps_rank_6_with_any_coil_removed_and_levitation_stays_below_the_amplifier_limit() {
    // 100 poses over the stroke at quadrature order 1 (1 % accuracy is ample for a rank
    // and a current; `dlpm coupling --rank-map` repeats this at the default order).
    let g = Geometry::reference();
    let m = model(Quadrature::with_order(1));
    let poses = stroke_grid(&g, 10);
    assert!(poses.len() >= 100);
    let (mut worst_raw, mut worst_rel) = (f64::INFINITY, f64::INFINITY);
    let mut peak: f64 = 0.0;
    for p in &poses {
        let e = rank_entry(&m, p, 2).unwrap();
        worst_raw = worst_raw.min(e.sigma_min_drop_one);
        worst_rel = worst_rel.min(e.sigma_min_drop_one_scaled / e.sigma_max_scaled);
        peak = peak.max(e.levitation_peak_a);
    }
    println!("min σ_min (one coil removed) {worst_raw:.3}, scaled σ_min/σ_max {worst_rel:.3}; levitation peak {peak:.3} A");
    // rank 6 with a margin far above the order-1 quadrature error (≈ 1 % of the entries)
    assert!(worst_rel > 0.05, "σ_min/σ_max {worst_rel}");
    assert!(
        peak < g.coils.amplifier_limit_a,
        "levitation needs {peak} A"
    );
}

#[test]
fn direct_model_is_shareable_between_threads_and_gives_identical_results() {
    fn assert_send_sync<T: Send + Sync>() {}
    assert_send_sync::<DirectModel>();
    assert_send_sync::<PlacedPlate>();
    let g = Geometry::reference();
    let m = model(Quadrature::with_order(1));
    let pose = g.nominal_pose(0.02, 0.01);
    let plate = m.place(&pose);
    let ids = g.coils.active_coils(&pose);
    let a = m.magnet_force_matrix(&plate, &ids, 1).unwrap();
    let b = m.magnet_force_matrix(&plate, &ids, 4).unwrap();
    assert_eq!(a, b);
}

#[test]
fn relative_forces_depend_only_on_the_coil_position_relative_to_the_plate() {
    let g = Geometry::reference();
    let m = model(Quadrature::with_order(2));
    let pose = Pose::from_array([0.041, -0.067, g.nominal_pose(0.0, 0.0).z_m, 0.0, 0.0, 0.0]);
    for id in [9usize, 30] {
        let coil = g.coils.coil(id).unwrap();
        let (f, w) = m.coil_forces(&pose, coil).unwrap();
        let offset = Vector3::from(coil.center_m) - pose.translation();
        let mut fr = vec![Vector3::zeros(); m.n_magnets()];
        let wr = m.relative_forces(coil.layer, &offset, &mut fr).unwrap();
        for k in 0..6 {
            assert!(
                (w[k] - wr[k]).abs() < 1e-9 * (1.0 + w[k].abs()),
                "coil {id} wrench {k}"
            );
        }
        assert!(f.iter().zip(&fr).all(|(a, b)| (a - b).norm() < 1e-9));
    }
}

#[test]
fn halbach_array_field_is_strong_below_towards_the_stator_and_weak_above() {
    // Compared with the same array with the Halbach magnets reversed (strong side up): the
    // reference orientation must put more field below and less above.
    let ratio_and_below = |flip: bool| {
        let mut g = Geometry::reference();
        if flip {
            for mg in g
                .plate
                .magnets
                .iter_mut()
                .filter(|mg| mg.kind != crate::geometry::MagnetKind::Main)
            {
                mg.polarization_t = mg.polarization_t.map(|v| -v);
            }
        }
        let m = model_of(&g);
        let pose = g.nominal_pose(0.0, 0.0);
        let plate = m.place(&pose);
        let field = |p: Vector3<f64>| {
            plate.magnets.iter().fold(Vector3::zeros(), |acc, pm| {
                acc + pm.rot
                    * cuboid_b(
                        &(pm.rot.transpose() * (p - pm.center_m)),
                        &pm.half_m,
                        &pm.j_own_t,
                    )
            })
        };
        let z_bottom = pose.z_m - g.plate.mass_properties().com_build_m.z;
        let (mut below, mut above) = (0.0, 0.0);
        for k in 0..20 {
            let (x, y) = (0.003 * k as f64 - 0.03, 0.0021 * k as f64 - 0.02);
            below += field(Vector3::new(x, y, z_bottom - 0.001)).norm() / 20.0;
            above += field(Vector3::new(x, y, z_bottom + 0.008)).norm() / 20.0;
        }
        (below, above)
    };
    let (b, a) = ratio_and_below(false);
    let (bf, af) = ratio_and_below(true);
    println!("mean |B| 1 mm below / above the magnets: reference {b:.3} / {a:.3} T, Halbach reversed {bf:.3} / {af:.3} T");
    assert!(
        b > 1.5 * a && b > 1.5 * bf && af > 1.5 * bf,
        "reference {b}/{a}, reversed {bf}/{af}"
    );
}
