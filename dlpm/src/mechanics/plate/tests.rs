use super::*;
use crate::mechanics::rigid_body::RigidBody;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Free square plate, ν = 0.3: published frequency parameters λ = ωa²√(ρh/D) of the first six
/// flexible modes (modes 4 and 5 are the degenerate pair).
/// PUBLISHED: D. J. Gorman, "Free Vibration Analysis of Rectangular Plates", Elsevier 1982
/// (superposition method): 13.468, 19.596, 24.270, 34.801, 34.801, 61.093.
/// LEISSA_1973: A. W. Leissa, "The free vibration of rectangular plates", J. Sound Vib. 31(3),
/// 1973, 257–293, 36-term Ritz with beam functions (upper bounds): 13.489, 19.789, 24.432,
/// 35.024, 35.024, 61.526; the first five are also the reference of code_aster's validation
/// case SDLS01 (13.49, 19.79, 24.43, 35.02, 35.02).
const PUBLISHED: [f64; 6] = [13.468, 19.596, 24.270, 34.801, 34.801, 61.093];
const LEISSA_1973: [f64; 6] = [13.489, 19.789, 24.432, 35.024, 35.024, 61.526];

#[test]
fn free_square_plate_matches_leissa_gorman_to_1_percent_and_converges_from_above() {
    let degrees = [4usize, 6, 8, 10, 12, 14];
    let mut table = Vec::new();
    for &p in &degrees {
        table.push(square_plate_lambdas(0.3, p, 6).unwrap());
    }
    println!("free square plate, nu = 0.3: lambda = omega a^2 sqrt(rho h / D)");
    println!(
        "{:>11} {}",
        "p",
        (1..=6)
            .map(|k| format!("{:>10}", format!("mode {k}")))
            .collect::<String>()
    );
    for (p, row) in degrees.iter().zip(&table) {
        println!(
            "{:>11} {}",
            p,
            row.iter().map(|l| format!("{l:>10.4}")).collect::<String>()
        );
    }
    println!(
        "Gorman 1982 {}",
        PUBLISHED
            .iter()
            .map(|l| format!("{l:>10.3}"))
            .collect::<String>()
    );
    let finest = table.last().unwrap();
    println!(
        "Leissa 1973 {}",
        LEISSA_1973
            .iter()
            .map(|l| format!("{l:>10.3}"))
            .collect::<String>()
    );
    for k in 0..6 {
        // Leissa's beam-function Ritz values are upper bounds up to 1 % high; ours, from a
        // complete polynomial basis, must lie below them and within 1 %.
        assert!(finest[k] < LEISSA_1973[k] && rel(finest[k], LEISSA_1973[k]) < 0.01);
        assert!(
            rel(finest[k], PUBLISHED[k]) < 0.01,
            "mode {}: {} vs {}",
            k + 1,
            finest[k],
            PUBLISHED[k]
        );
        // Nested Ritz bases: eigenvalues never increase as p grows (interlacing).
        for w in table.windows(2) {
            // (1e-7: the dense solve's relative accuracy for these stiff membrane-bending pencils.)
            assert!(
                w[1][k] <= w[0][k] * (1.0 + 1e-7),
                "mode {} rose with p: {} -> {}",
                k + 1,
                w[0][k],
                w[1][k]
            );
        }
    }
    // The degenerate pair is a pair in the model too.
    assert!(rel(finest[3], finest[4]) < 1e-6);
}

#[test]
fn modes_are_mass_and_stiffness_orthogonal_and_rigid_modes_have_zero_energy() {
    // The default basis (p = 12), with the corner mass breaking the diagonal symmetry.
    let spec = PlateSpec {
        corner_mass_kg: 0.02,
        ..PlateSpec::default()
    };
    let rb = RigidBody::from_spec(&spec).unwrap();
    let d = assemble(&spec, &rb);
    let e = solve_eigen(&d, 9).unwrap();
    let mphi = &d.m * &e.phi;
    let gm = e.phi.transpose() * &mphi;
    let gk = e.phi.transpose() * (&d.k * &e.phi);
    let mut worst_m: f64 = 0.0;
    let mut worst_k: f64 = 0.0;
    for i in 0..9 {
        for j in 0..9 {
            let id = if i == j { 1.0 } else { 0.0 };
            worst_m = worst_m.max((gm[(i, j)] - id).abs());
            let om = if i == j { e.omega_sq[i] } else { 0.0 };
            worst_k = worst_k.max((gk[(i, j)] - om).abs() / e.omega_sq[8]);
        }
    }
    println!(
        "|Phi^T M Phi - I| = {worst_m:.2e}, |Phi^T K Phi - Omega^2|/omega_9^2 = {worst_k:.2e}"
    );
    assert!(worst_m < 1e-9 && worst_k < 1e-9);
    // Rigid modes: no strain energy (K R = 0) and M-orthogonal to the flexible ones.
    let kr = &d.k * &d.rigid;
    let knorm = d.k.norm_max();
    let rmax = d.rigid.norm_max();
    let mut worst_r: f64 = 0.0;
    for i in 0..kr.nrows() {
        for j in 0..6 {
            worst_r = worst_r.max(kr[(i, j)].abs() / (knorm * rmax));
        }
    }
    let rm = d.rigid.transpose() * &mphi;
    // Rigid "frequencies" from the Rayleigh quotient of each rigid mode.
    let rkr = d.rigid.transpose() * &kr;
    let rmr = d.rigid.transpose() * (&d.m * &d.rigid);
    for j in 0..6 {
        let w2 = rkr[(j, j)] / rmr[(j, j)];
        println!("rigid mode {j}: omega^2 = {w2:.2e} rad^2/s^2");
        assert!(w2.abs() < 1e-9 * e.omega_sq[0], "rigid mode {j}: {w2}");
    }
    println!(
        "|K R|/(|K||R|) = {worst_r:.2e}, max |R^T M Phi| = {:.2e}",
        rm.norm_max()
    );
    assert!(worst_r < 1e-13);
    assert!(rm.norm_max() < 1e-9);
}

#[test]
fn ritz_rigid_mass_matrix_equals_volumes_times_densities() {
    let spec = PlateSpec {
        basis_degree: 6,
        corner_mass_kg: 0.02,
        ..PlateSpec::default()
    };
    // The smeared body (the discrete one differs by the magnets' overhang, see
    // `default_rigid_body_is_the_discrete_magnet_plates_and_the_ritz_one_is_smeared`).
    let rb = RigidBody::smeared(&spec).unwrap();
    let d = assemble(&spec, &rb);
    let rmr = d.rigid.transpose() * (&d.m * &d.rigid);
    let m6 = rb.mass_matrix();
    for r in 0..6 {
        for c in 0..6 {
            assert!(
                (rmr[(r, c)] - m6[r][c]).abs() < 1e-10 * rb.mass_kg,
                "({r},{c}): {} vs {}",
                rmr[(r, c)],
                m6[r][c]
            );
        }
    }
}

#[test]
fn default_spec_is_the_reference_geometrys_with_the_design_numbers() {
    let spec = PlateSpec::default();
    assert_eq!(
        spec,
        PlateSpec::from_geometry(&crate::geometry::Geometry::reference()).unwrap()
    );
    // The numbers the layered model had as constants before it read them from the geometry.
    let tau_n = 2f64.sqrt() * 0.025;
    let fill = (85.0 * 0.49 + 196.0 * 0.21) * tau_n * tau_n / (0.325 * 0.350);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1e-3);
    assert!(close(spec.length_x_m, 0.325) && close(spec.width_y_m, 0.350));
    let want = [
        (0.007, 7500.0, fill),
        (0.008, 2700.0, 1.0),
        (0.003, 2530.0, 1.0),
    ];
    for (l, (t, rho, f)) in spec.layers.iter().zip(want) {
        assert!(
            close(l.thickness_m, t) && close(l.density_kg_m3, rho) && close(l.mass_fraction, f),
            "{l:?}"
        );
    }
    assert_eq!(spec.side_mirrors.len(), 2);
    let faces: Vec<MirrorFace> = spec.side_mirrors.iter().map(|m| m.face).collect();
    assert_eq!(faces, [MirrorFace::PlusX, MirrorFace::PlusY]);
    // +x along the plate's 350 mm in y, +y along its 325 mm in x
    for (m, length) in spec.side_mirrors.iter().zip([0.350, 0.325]) {
        assert!(close(m.length_m, length) && close(m.height_m, 0.018));
        assert!(close(m.thickness_m, 0.010) && m.z_bottom_m.abs() < 1e-15);
    }
}

#[test]
fn default_rigid_body_is_the_discrete_magnet_plates_and_the_ritz_one_is_smeared() {
    let mp = crate::geometry::Geometry::reference()
        .plate
        .mass_properties();
    let model = PlateModel::new(&PlateSpec {
        basis_degree: 6,
        ..PlateSpec::default()
    })
    .unwrap();
    let rb = &model.rigid;
    assert!((rb.mass_kg - mp.mass_kg).abs() <= 1e-12 * mp.mass_kg);
    let dc = (nalgebra::Vector3::from(rb.com_g_m) - mp.com_build_m).norm();
    assert!(dc <= 1e-12 * mp.com_build_m.norm(), "com {dc}");
    let scale = mp.inertia_kg_m2.abs().max();
    assert!(
        (rb.inertia() - mp.inertia_kg_m2).abs().max() <= 1e-12 * scale,
        "{:?} vs {}",
        rb.inertia_kg_m2,
        mp.inertia_kg_m2
    );
    // The smeared body (= the Ritz model's rigid mass matrix): same mass and centre of
    // mass; I_y smaller because the rotated edge magnets overhang the carrier along x, I_x
    // larger because the smeared magnet layer spans the plate's 350 mm along y while the
    // magnets span 325 mm.
    let sm = RigidBody::smeared(&model.spec).unwrap();
    let (id, is) = (rb.inertia(), sm.inertia());
    println!(
        "discrete I diag {:.5} {:.5} {:.5}, smeared {:.5} {:.5} {:.5} kg m^2",
        id[(0, 0)],
        id[(1, 1)],
        id[(2, 2)],
        is[(0, 0)],
        is[(1, 1)],
        is[(2, 2)]
    );
    assert!((sm.mass_kg - rb.mass_kg).abs() < 1e-12 * rb.mass_kg);
    let dcs = nalgebra::Vector3::from(sm.com_g_m) - nalgebra::Vector3::from(rb.com_g_m);
    assert!(dcs.norm() < 1e-12, "com {dcs:?}");
    let r = is[(1, 1)] / id[(1, 1)];
    assert!(r > 0.93 && r < 0.97, "I_y smeared / discrete {r}");
    let r = is[(0, 0)] / id[(0, 0)];
    assert!(r > 1.0 && r < 1.07, "I_x smeared / discrete {r}");
}

#[test]
fn a_spec_whose_layers_disagree_with_its_discrete_body_is_rejected_and_null_uses_layers() {
    let mut spec = PlateSpec::default();
    spec.layers[1].thickness_m = 0.009;
    let e = PlateModel::new(&spec).unwrap_err();
    assert!(e.contains("discrete_rigid_body"), "{e}");
    let v: PlateSpec = serde_json::from_str(
        r#"{"layers": [{"name": "al", "thickness_m": 0.01, "youngs_modulus_pa": 7e10,
                "poisson_ratio": 0.33, "density_kg_m3": 2700, "mass_fraction": 1,
                "stiffness_fraction": 1}], "side_mirrors": [], "discrete_rigid_body": null}"#,
    )
    .unwrap();
    let rb = RigidBody::from_spec(&v).unwrap();
    assert!((rb.mass_kg - 0.325 * 0.350 * 0.01 * 2700.0).abs() < 1e-12);
}

#[test]
fn a_geometry_that_is_not_a_layered_stack_is_rejected_naming_the_field() {
    let mut g = crate::geometry::Geometry::reference();
    g.plate.top_mirror.center_m[2] += 0.001;
    let e = PlateSpec::from_geometry(&g).unwrap_err();
    assert!(e.contains("plate.top_mirror.center_m[2]"), "{e}");
    let mut g = crate::geometry::Geometry::reference();
    g.plate.side_mirrors[1].center_m[0] = 0.01;
    let e = PlateSpec::from_geometry(&g).unwrap_err();
    assert!(e.contains("plate.side_mirrors[1]"), "{e}");
}

/// Modal assurance criterion of mode `k` of two plate models on the top surface (21 × 21 grid).
fn top_surface_mac(a: &PlateModel, b: &PlateModel, k: usize) -> f64 {
    let (_, _, a) = a.top_surface_grid(k, 21, 21);
    let (_, _, b) = b.top_surface_grid(k, 21, 21);
    let ab: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
    let aa: f64 = a.iter().map(|x| x * x).sum();
    let bb: f64 = b.iter().map(|x| x * x).sum();
    ab * ab / (aa * bb)
}

fn updated_model() -> PlateModel {
    PlateModel::new(&PlateSpec::default()).unwrap()
}

#[test]
fn updated_model_has_table_i_frequencies_and_keeps_the_near_pair_together() {
    let m = updated_model();
    let f = m.frequencies_hz();
    let rep = m.update.clone().unwrap();
    println!("nominal model Hz {:?}", rep.nominal_model_hz);
    println!(
        "stiffness factor {:.4}, per-mode {:?}",
        rep.stiffness_factor, rep.per_mode_factor
    );
    println!("updated Hz {:?}", f);
    for (k, t) in [226.5, 546.5, 698.5, 1050.0].iter().enumerate() {
        assert!(rel(f[k], *t) < 1e-12);
    }
    for w in f.windows(2) {
        assert!(w[1] > w[0]);
    }
    let gap = f[4] / f[3] - 1.0;
    println!("gap mode 4 -> mode 5 (updated): {:.3} %", 100.0 * gap);
    // The update never opens (or closes) the gap inside a near-degenerate pair: modes 4
    // and 5 keep the model's ratio.
    let model_ratio = m.model_omega_rad_s[4] / m.model_omega_rad_s[3];
    assert!(rel(f[4] / f[3], model_ratio) < 1e-12);
    // The reference plate (325 × 350 mm) keeps modes 4 and 5 apart, so S_f = [I_4 0] cuts no
    // pair; the square plate (symmetric about x = y) has them 0.21 % apart, and a cut after
    // mode 4 is reported as splitting them.
    assert!(gap > 0.05, "gap {gap}");
    assert_eq!(m.pair_split_by_cut(4, 0.02), None);
    let mut square = crate::geometry::HalbachDesign::reference();
    square.plate_extra_y_m = 0.0;
    let g = crate::geometry::Geometry {
        plate: square.build(),
        ..crate::geometry::Geometry::reference()
    };
    let sq = PlateModel::new(&PlateSpec::from_geometry(&g).unwrap()).unwrap();
    let fs = sq.frequencies_hz();
    let sq_gap = fs[4] / fs[3] - 1.0;
    assert!(
        rel(
            fs[4] / fs[3],
            sq.model_omega_rad_s[4] / sq.model_omega_rad_s[3]
        ) < 1e-12
    );
    let split = sq
        .pair_split_by_cut(4, 0.01)
        .expect("the square plate's modes 4/5 are a near pair");
    assert!((split - sq_gap).abs() < 1e-12 && sq_gap < 0.003, "{sq_gap}");
    assert_eq!(m.pair_split_by_cut(3, 0.01), None);
}

#[test]
fn in_plane_force_below_mid_plane_bends_through_depth_times_slope() {
    let m = updated_model();
    let nf = m.n_flexible();
    let (x, y) = (0.05, -0.03);
    let mut slopes = vec![[0.0; 2]; nf];
    m.mode_slopes(x, y, &mut slopes);
    let mut at0 = vec![[0.0; 3]; nf];
    let mut at1 = vec![[0.0; 3]; nf];
    m.mode_displacements([x, y, 0.0], &mut at0);
    m.mode_displacements([x, y, -0.01], &mut at1);
    for k in 0..nf {
        assert!((at1[k][0] - at0[k][0] - 0.01 * slopes[k][0]).abs() < 1e-12);
        assert!((at1[k][1] - at0[k][1] - 0.01 * slopes[k][1]).abs() < 1e-12);
        assert_eq!(at1[k][2], at0[k][2]);
    }
    let zm = m.layer_mid_z_t_m(0).unwrap();
    assert!((zm - (0.0035 - m.rigid.com_g_m[2])).abs() < 1e-15 && zm < 0.0);
    let phi = m.phi_input(&[[x, y, -0.01]]);
    assert_eq!(phi[(0, 2)], at1[2][0]);
    let ff = m
        .modal_forces(&[[x, y, -0.01]], &[[1.0, 0.0, 0.0]])
        .unwrap();
    assert!((ff[2] - at1[2][0]).abs() < 1e-15);
}

#[test]
fn fast_mode_evaluation_equals_the_assembly_kinematics_inside_and_beyond_the_edges() {
    let spec = PlateSpec {
        basis_degree: 8,
        ..PlateSpec::default()
    };
    let m = PlateModel::new(&spec).unwrap();
    let nf = m.n_flexible();
    let n = m.grid.n_dof();
    let (x0, x1, y0, y1) = m.planform_t_m();
    let pts = [
        [0.03, -0.07, -0.005],
        [x1 + 0.01, 0.02, 0.004],
        [-0.1, y1 + 0.007, 0.0],
        [x0, y0, 0.01],
    ];
    let mut fast = vec![[0.0; 3]; nf];
    for p in pts {
        m.mode_displacements(p, &mut fast);
        let (rows, _) = point_rows(&m.grid, p);
        for (k, fk) in fast.iter().enumerate() {
            for d in 0..3 {
                let slow: f64 = (0..n).map(|i| rows[d][i] * m.coeffs[i * nf + k]).sum();
                assert!(
                    (fk[d] - slow).abs() < 1e-12 * slow.abs().max(1e-3),
                    "point {p:?} mode {k} axis {d}: {} vs {slow}",
                    fk[d]
                );
            }
        }
    }
}

#[test]
fn bimaterial_laminate_bends_like_a_plate_with_its_neutral_plane_stiffness() {
    // Two bonded layers with equal ν behave exactly like a homogeneous plate of stiffness
    // D* = Σ Q_i ∫(z − z_n)² dz about the neutral plane z_n = Σ E_i S_i / Σ E_i A_i. The
    // densities are chosen so that the centre of mass (the model's reference plane) is far
    // from the neutral plane: without the membrane–bending coupling B the frequencies would
    // be off by tens of percent.
    let (a, nu) = (1.0, 0.3);
    let (h1, e1, r1) = (0.005, 70e9, 7800.0); // bottom
    let (h2, e2, r2) = (0.005, 200e9, 2700.0); // top
    let mut spec = PlateSpec::homogeneous(a, a, h1, e1, nu, r1);
    spec.layers.push(Layer {
        name: "top".into(),
        thickness_m: h2,
        youngs_modulus_pa: e2,
        poisson_ratio: nu,
        density_kg_m3: r2,
        mass_fraction: 1.0,
        stiffness_fraction: 1.0,
    });
    spec.basis_degree = 10;
    spec.n_flexible = 6;
    let model = PlateModel::new(&spec).unwrap();
    let zn = (e1 * h1 * h1 / 2.0 + e2 * h2 * (h1 + h2 / 2.0)) / (e1 * h1 + e2 * h2);
    let cube = |z0: f64, z1: f64| ((z1 - zn).powi(3) - (z0 - zn).powi(3)) / 3.0;
    let d_star = (e1 * cube(0.0, h1) + e2 * cube(h1, h1 + h2)) / (1.0 - nu * nu);
    let rho_h = r1 * h1 + r2 * h2;
    let homogeneous = square_plate_lambdas(nu, 10, 6).unwrap();
    let zc = model.rigid.com_g_m[2];
    println!(
        "neutral plane {:.3} mm, centre of mass {:.3} mm",
        1e3 * zn,
        1e3 * zc
    );
    assert!((zn - zc).abs() > 0.002);
    for (k, w) in model.model_omega_rad_s.iter().enumerate() {
        let lam = w * a * a * (rho_h / d_star).sqrt();
        println!(
            "mode {}: laminate {lam:.4}, homogeneous {:.4}",
            k + 1,
            homogeneous[k]
        );
        assert!(
            rel(lam, homogeneous[k]) < 1e-3,
            "mode {}: {lam} vs {}",
            k + 1,
            homogeneous[k]
        );
    }
}

#[test]
fn a_side_bar_of_plate_material_acts_like_a_wider_plate() {
    // A 1 m × 1 m × 20 mm plate with a 30 mm bar of its own material along +x over its
    // full height should behave almost like a 1.03 m × 1 m plate (the bar model lacks only
    // the Poisson coupling across the bar); without the bar the frequencies are clearly off.
    let (e, nu, rho, h, t) = (70e9, 0.3, 2700.0, 0.02, 0.03);
    let freqs = |spec: &PlateSpec| PlateModel::new(spec).unwrap().frequencies_hz();
    let mut plain = PlateSpec::homogeneous(1.0, 1.0, h, e, nu, rho);
    plain.basis_degree = 10;
    plain.n_flexible = 6;
    let mut barred = plain.clone();
    barred.side_mirrors.push(SideMirror {
        face: MirrorFace::PlusX,
        length_m: 1.0,
        height_m: h,
        thickness_m: t,
        z_bottom_m: 0.0,
        youngs_modulus_pa: e,
        poisson_ratio: nu,
        density_kg_m3: rho,
    });
    let wider = PlateSpec {
        length_x_m: 1.0 + t,
        ..plain.clone()
    };
    let (fp, fb, fw) = (freqs(&plain), freqs(&barred), freqs(&wider));
    for k in 0..6 {
        println!(
            "mode {}: plain {:.3} Hz, plate + bar {:.3} Hz, wider plate {:.3} Hz",
            k + 1,
            fp[k],
            fb[k],
            fw[k]
        );
        assert!(
            rel(fb[k], fw[k]) < 0.25 * rel(fp[k], fw[k]).max(2e-3),
            "mode {}",
            k + 1
        );
    }
}

#[test]
fn top_surface_table_interpolates_the_modes_to_a_millionth() {
    let m = updated_model();
    let t = m.top_surface_table(0.004).unwrap();
    let (x0, x1, y0, y1) = m.planform_t_m();
    let (ztop, _) = m.top_and_bottom_z_t_m();
    let nf = m.n_flexible();
    let (mut fast, mut exact) = (vec![0.0; nf], vec![0.0; nf]);
    let mut rng = crate::rng::Rng::new(3);
    let mut worst: f64 = 0.0;
    for _ in 0..500 {
        let x = x0 + (x1 - x0) * rng.uniform();
        let y = y0 + (y1 - y0) * rng.uniform();
        t.eval(x, y, &mut fast);
        m.mode_component([x, y, ztop], 2, &mut exact);
        for k in 0..nf {
            worst = worst.max((fast[k] - exact[k]).abs());
        }
    }
    let (_, _, w) = m.top_surface_grid(8, 41, 41);
    let scale = w.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    println!("table (4 mm) worst error / max|w| = {:.2e}", worst / scale);
    assert!(worst < 1e-6 * scale);
}

/// The AVX builds of the surface and edge table lookups give exactly the SSE2 ones (same
/// lane operations in the same order, no fused multiply-add): the readings do not depend on
/// the CPU. Random points over the planform and a little beyond (the clamped end cells).
#[test]
fn avx_surface_and_edge_lookups_are_bit_identical_to_the_baseline() {
    #[cfg(target_arch = "x86_64")]
    {
        if !std::arch::is_x86_feature_detected!("avx") {
            println!("no AVX on this CPU: nothing to compare");
            return;
        }
        let m = updated_model();
        let t = m.top_surface_table(0.005).unwrap();
        let edges = [
            m.edge_table(0, 0.005).unwrap(),
            m.edge_table(1, 0.005).unwrap(),
        ];
        let (x0, x1, y0, y1) = m.planform_t_m();
        let (ztop, zbot) = m.top_and_bottom_z_t_m();
        let nf = m.n_flexible();
        let (mut base, mut avx) = (vec![0.0; nf], vec![0.0; nf]);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let mut rng = crate::rng::Rng::new(5);
        for _ in 0..2000 {
            let x = x0 - 0.01 + (x1 - x0 + 0.02) * rng.uniform();
            let y = y0 - 0.01 + (y1 - y0 + 0.02) * rng.uniform();
            t.eval_baseline(x, y, &mut base);
            // SAFETY: AVX detected above.
            unsafe { t.eval_avx(x, y, &mut avx) };
            assert_eq!(bits(&base), bits(&avx), "top surface at ({x}, {y})");
            let p = [x, y, zbot + (ztop - zbot) * rng.uniform()];
            for e in &edges {
                e.eval_baseline(p, &mut base);
                // SAFETY: AVX detected above.
                unsafe { e.eval_avx(p, &mut avx) };
                assert_eq!(bits(&base), bits(&avx), "edge at {p:?}");
            }
        }
    }
}

#[test]
fn corner_mass_and_modulus_error_survive_the_update() {
    let spec = PlateSpec {
        corner_mass_kg: 0.02,
        modulus_factor: 1.03,
        ..PlateSpec::default()
    };
    let true_plate = PlateModel::new(&spec).unwrap();
    let f = true_plate.frequencies_hz();
    println!("perturbed plant Hz {:?}", &f[..6]);
    // √1.03 = +1.5 %, less the 20 g mass-loading.
    assert!(rel(f[0], 226.5) > 0.005 && rel(f[0], 226.5) < 0.03);
    // Shape change, as the modal assurance criterion on the top surface against the
    // controller's (nominal) modes: isolated modes barely change, while the 20 g mass off
    // the symmetry line rotates the near pair 4/5.
    let nominal = updated_model();
    let mac = |k: usize| top_surface_mac(&nominal, &true_plate, k);
    let macs: Vec<f64> = (0..6).map(mac).collect();
    println!("MAC(nominal, perturbed) modes 1-6: {macs:.4?}");
    assert!(macs[..3].iter().all(|m| *m > 0.999));
    // Same sign as the controller's mode: positive correlation on the top surface.
    for k in 0..3 {
        let (_, _, a) = nominal.top_surface_grid(k, 21, 21);
        let (_, _, b) = true_plate.top_surface_grid(k, 21, 21);
        assert!(
            a.iter().zip(&b).map(|(x, y)| x * y).sum::<f64>() > 0.0,
            "mode {} flipped",
            k + 1
        );
    }
}

#[test]
fn magnet_shear_softens_the_twist_mode_changes_its_shape_and_leaves_mode_2() {
    let nominal = updated_model();
    let spec = PlateSpec {
        magnet_shear_factor: 0.3,
        ..PlateSpec::default()
    };
    let soft = PlateModel::new(&spec).unwrap();
    let (f0, f) = (nominal.frequencies_hz(), soft.frequencies_hz());
    println!(
        "magnet shear 0.3: Hz {:?} (nominal {:?})",
        &f[..5],
        &f0[..5]
    );
    // The twist (mode 1) loads the magnet layer in in-plane shear; the bending mode 2 hardly.
    assert!(f[0] < 0.85 * f0[0], "mode 1 {} Hz", f[0]);
    assert!(rel(f[1], f0[1]) < 0.005, "mode 2 {} Hz", f[1]);
    assert!(f[3] < 0.95 * f0[3], "mode 4 {} Hz", f[3]);
    let mac = |k: usize| top_surface_mac(&nominal, &soft, k);
    println!(
        "MAC(nominal, shear 0.3) modes 1-2: {:.5} {:.5}",
        mac(0),
        mac(1)
    );
    // Not a uniform scale: the shape moves too (a modulus factor alone keeps MAC 1).
    assert!(mac(0) < 0.9999, "{}", mac(0));
    for bad in [0.0, -0.1, 1.2, f64::NAN] {
        assert_refused(
            PlateSpec {
                magnet_shear_factor: bad,
                ..PlateSpec::default()
            },
            "magnet_shear_factor",
        );
    }
}

/// A linear stiffness distribution of the magnet layer averages out of the frequencies to first
/// order and tilts the shapes (MAC < 1); zero is the uniform plate exactly.
#[test]
fn a_bond_gradient_changes_the_shapes_more_than_the_frequencies() {
    let nominal = updated_model();
    let spec = PlateSpec {
        magnet_bond_gradient: [0.0, 0.4],
        ..PlateSpec::default()
    };
    let graded = PlateModel::new(&spec).unwrap();
    let (f0, f) = (nominal.frequencies_hz(), graded.frequencies_hz());
    let mac = |k: usize| top_surface_mac(&nominal, &graded, k);
    println!(
        "bond gradient [0, 0.4]: Hz {:?} (uniform {:?}); MAC modes 1-4 {:.5} {:.5} {:.5} {:.5}",
        &f[..4],
        &f0[..4],
        mac(0),
        mac(1),
        mac(2),
        mac(3)
    );
    for k in 0..4 {
        assert!(rel(f[k], f0[k]) < 0.03, "mode {} {} Hz", k + 1, f[k]);
    }
    assert!(mac(1) < 0.999, "mode 2 MAC {}", mac(1));
    let zero = PlateModel::new(&PlateSpec {
        magnet_bond_gradient: [0.0, 0.0],
        ..PlateSpec::default()
    })
    .unwrap();
    assert_eq!(zero.frequencies_hz(), f0);
    for bad in [[0.6, 0.5], [1.0, 0.0], [f64::NAN, 0.0]] {
        assert_refused(
            PlateSpec {
                magnet_bond_gradient: bad,
                ..PlateSpec::default()
            },
            "magnet_bond_gradient",
        );
    }
}

/// `spec` is refused with a message naming `key`.
fn assert_refused(spec: PlateSpec, key: &str) {
    let e = PlateModel::new(&spec)
        .err()
        .unwrap_or_else(|| panic!("{key} accepted in {spec:?}"));
    assert!(e.contains(key), "{e}");
}

#[test]
fn lowest_point_is_the_tilted_corner_and_the_gap_is_1_mm_when_level() {
    let m = updated_model();
    let (_, zbot) = m.top_and_bottom_z_t_m();
    let level = [0.0, 0.0, 0.001 - zbot, 0.0, 0.0, 0.0];
    let (z, _) = m.lowest_point_z_m(&level, &[0.0; 9]);
    assert!((z - 0.001).abs() < 1e-15, "{z}");
    // Tilt about y by ψ > 0: the +x side goes down; the +x side mirror's outer bottom edge
    // (10 mm further out) is lowest.
    let psi = 1e-3;
    let tilted = [0.0, 0.0, 0.001 - zbot, 0.0, psi, 0.0];
    let (z, p) = m.lowest_point_z_m(&tilted, &[0.0; 9]);
    let (_, x1, _, _) = m.planform_t_m();
    assert!((p[0] - (x1 + 0.010)).abs() < 1e-12, "{p:?}");
    let expect = 0.001 - zbot - psi.sin() * p[0] + psi.cos() * zbot;
    assert!((z - expect).abs() < 1e-15);
    // A mode adds its corner deflection.
    let mut qf = [0.0; 9];
    qf[0] = 1e-6;
    let (zf, pf) = m.lowest_point_z_m(&level, &qf);
    let mut w = [0.0; 9];
    m.mode_component(pf, 2, &mut w);
    assert!(zf < 0.001 && (zf - (0.001 + 1e-6 * w[0])).abs() < 1e-15);
}

/// The precomputed contact candidates give the heights that evaluating the modes at the
/// candidate points gives (bit for bit: the per-step work was only moved to `new`), and
/// the lowest of them.
#[test]
fn contact_check_equals_the_modes_evaluated_at_the_candidates_bit_for_bit() {
    let m = updated_model();
    let mut rng = crate::rng::Rng::new(7);
    let nf = m.n_flexible();
    for _ in 0..20 {
        // mm and mrad: the tilt decides which candidate is lowest
        let q: [f64; 6] = std::array::from_fn(|_| 1e-3 * rng.normal());
        let qf: Vec<f64> = (0..nf).map(|_| 1e-5 * rng.normal()).collect();
        let r = crate::geometry::rotation(q[3], q[4], q[5]);
        let mut best = (f64::INFINITY, [0.0; 3]);
        for p in m.contact_points() {
            let mut w = [0.0; MAX_MODES];
            m.mode_component(p, 2, &mut w);
            let flex: f64 = w[..nf].iter().zip(&qf).map(|(a, b)| a * b).sum();
            let z = q[2] + r[(2, 0)] * p[0] + r[(2, 1)] * p[1] + r[(2, 2)] * p[2] + flex;
            if z < best.0 {
                best = (z, p);
            }
        }
        let got = m.lowest_point_z_m(&q, &qf);
        assert_eq!(got.0.to_bits(), best.0.to_bits(), "pose {q:?}");
        assert_eq!(got.1, best.1);
    }
}

/// `shared` hands out the model `new` builds (same frequencies, shapes and contact data)
/// and a different spec gets its own.
#[test]
fn shared_model_is_the_model_new_builds_and_is_keyed_by_the_whole_spec() {
    let spec = PlateSpec {
        basis_degree: 6,
        ..PlateSpec::default()
    };
    let fresh = PlateModel::new(&spec).unwrap();
    for _ in 0..2 {
        let s = PlateModel::shared(&spec, None, &|_| ()).unwrap();
        assert_eq!(s.omega_rad_s, fresh.omega_rad_s);
        assert_eq!(s.coeffs, fresh.coeffs);
        assert_eq!(s.contact, fresh.contact);
    }
    let other = PlateSpec {
        corner_mass_kg: 0.02,
        ..spec.clone()
    };
    let s = PlateModel::shared(&other, None, &|_| ()).unwrap();
    assert_eq!(s.spec, other);
    assert_eq!(s.omega_rad_s, PlateModel::new(&other).unwrap().omega_rad_s);
    assert_ne!(s.omega_rad_s, fresh.omega_rad_s);
}

#[test]
fn spec_round_trips_through_json_and_toml() {
    let spec = PlateSpec::default();
    let json = serde_json::to_string(&spec).unwrap();
    assert_eq!(serde_json::from_str::<PlateSpec>(&json).unwrap(), spec);
    let text = toml::to_string(&spec).unwrap();
    assert_eq!(toml::from_str::<PlateSpec>(&text).unwrap(), spec);
    let partial: PlateSpec = serde_json::from_str(r#"{"damping_ratio": 0.02}"#).unwrap();
    assert_eq!(partial.damping_ratio, 0.02);
    assert_eq!(partial.layers, spec.layers);
}

#[test]
fn bad_spec_is_an_error_naming_the_key() {
    let mut spec = PlateSpec::default();
    spec.layers[1].thickness_m = -0.01;
    let e = PlateModel::new(&spec).unwrap_err();
    assert!(
        e.contains("layers[1].thickness_m") && e.contains("-0.01"),
        "{e}"
    );
    let e = serde_json::from_str::<PlateSpec>(r#"{"lenght_x_m": 1}"#).unwrap_err();
    assert!(e.to_string().contains("lenght_x_m"));
}

/// The reference plate (325 mm × 350 mm: the square extended along y) against the plant's plate
/// under the realism model (§3.7: 20 g corner mass, Young's modulus 3 % low): modes 1–5 stay
/// themselves (MAC ≥ 0.98 on the top-surface z shapes), modes 4 and 5 are ≥ 5 % apart and no
/// two of modes 1–6 are within 2 %, so the controller's S_f = [I₄ 0] acts on the plant's first
/// four modes. On the square plate (`plate_extra_y_m` = 0) modes 4 and 5 are 0.21 % apart and
/// the realism swaps them (MAC 0.06 on the diagonal, 0.94 crosswise); the options measured are
/// printed by `cargo run --release -p dlpm --example plate_asymmetry`.
#[test]
fn realism_keeps_modes_1_to_5_themselves_and_modes_4_and_5_apart() {
    let spec = PlateSpec::default();
    let nominal = PlateModel::new(&spec).unwrap();
    let mut real_spec = spec.clone();
    crate::plant::Realism::typical().apply_to_plate(&mut real_spec);
    let real = PlateModel::new(&real_spec).unwrap();
    let f = nominal.frequencies_hz();
    for (k, t) in [226.5, 546.5, 698.5, 1050.0].iter().enumerate() {
        assert!(
            (f[k] - t).abs() < 1e-9,
            "mode {}: {} Hz, Table I {t}",
            k + 1,
            f[k]
        );
    }
    assert!(f[4] / f[3] - 1.0 >= 0.05, "modes 4/5: {f:?}");
    for k in 1..6 {
        assert!(f[k] / f[k - 1] - 1.0 >= 0.02, "modes {k}/{}: {f:?}", k + 1);
    }
    let mac = nominal.mac_matrix(&real, 5);
    for (k, row) in mac.iter().enumerate() {
        assert!(
            row[k] >= 0.98,
            "MAC of mode {}: {:.4} ({mac:.3?})",
            k + 1,
            row[k]
        );
    }
}

/// The saved model (what an FMU ships or a process leaves in the cache directory) is the
/// solved one bit for bit, contact points included; a file of another spec, a truncated or a
/// flipped one is refused with the reason, and `load_or_solve` then solves and replaces it.
#[test]
fn a_saved_plate_model_loads_bit_for_bit_and_a_bad_file_is_refused_and_replaced() {
    let spec = PlateSpec::default();
    let m = PlateModel::new(&spec).unwrap();
    let bytes = m.to_bytes().unwrap();
    let back = PlateModel::from_bytes(&bytes, &spec).unwrap();
    assert_eq!(back, m);
    assert_eq!(
        format!("{:?}", back.contact),
        format!("{:?}", m.contact),
        "contact points"
    );
    let other = PlateSpec {
        modulus_factor: 0.9,
        ..spec.clone()
    };
    let e = PlateModel::from_bytes(&bytes, &other).unwrap_err();
    assert!(e.contains("plate model key"), "{e}");
    let e = PlateModel::from_bytes(&bytes[..bytes.len() - 3], &spec).unwrap_err();
    assert!(e.contains("length"), "{e}");
    let mut flipped = bytes.clone();
    flipped[100] ^= 1;
    let e = PlateModel::from_bytes(&flipped, &spec).unwrap_err();
    assert!(e.contains("checksum"), "{e}");

    // in a directory of our own as the shipped folder: a corrupt file there is logged and not
    // used; the cache directory's then serves (or the solve)
    let dir = std::env::temp_dir().join(format!("dlpm-plate-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(PlateModel::file_name(&spec).unwrap());
    std::fs::write(&path, &flipped).unwrap();
    let logged = std::cell::RefCell::new(Vec::new());
    let got = PlateModel::load_or_solve(&spec, Some(&dir), &|s| {
        logged.borrow_mut().push(s.to_string())
    })
    .unwrap();
    assert_eq!(got, m);
    assert!(
        logged
            .borrow()
            .iter()
            .any(|s| s.contains("checksum") && s.contains("not used")),
        "{:?}",
        logged.borrow()
    );
    std::fs::write(&path, &bytes).unwrap();
    assert_eq!(
        PlateModel::load_or_solve(&spec, Some(&dir), &|_| ()).unwrap(),
        m
    );
    let _ = std::fs::remove_dir_all(&dir);
}
