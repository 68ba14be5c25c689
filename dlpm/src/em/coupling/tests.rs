use super::*;
use crate::em::force::{DirectModel, Quadrature};
use crate::geometry::{Geometry, Layer, Pose};
use crate::mechanics::plate::{PlateModel, PlateSpec};
use crate::rng::Rng;
use nalgebra::Vector3;

/// Worst |table − direct| / peak per output over `n` random Δ in the grid (a margin of half a
/// cell inside in x, y); returns (worst ratio per output, Δ of the overall worst).
fn compare(
    model: &DirectModel,
    plate: &PlateModel,
    tables: &CouplingTables,
    layer: Layer,
    n: usize,
    seed: u64,
) -> Vec<f64> {
    let tab = tables.table(layer);
    let g = &tab.grid;
    let mut rng = Rng::new(seed);
    let mut worst = vec![0.0f64; tab.n_out];
    let mut out = vec![0.0; tab.n_out];
    for _ in 0..n {
        let d: [f64; 3] =
            std::array::from_fn(|a| g.origin_m[a] + rng.uniform() * (g.upper_m(a) - g.origin_m[a]));
        tab.eval(&d, &mut out).unwrap();
        let r = direct_outputs(model, plate, layer, &d).unwrap();
        for o in 0..tab.n_out {
            worst[o] = worst[o].max((out[o] - r[o]).abs() / tab.peak[o]);
        }
    }
    worst
}

fn fmt(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:.2e}"))
        .collect::<Vec<_>>()
        .join(" ")
}

fn setup() -> (DirectModel, PlateModel) {
    let g = Geometry::reference();
    (
        DirectModel::new(&g, Quadrature::default()).unwrap(),
        PlateModel::new(&PlateSpec::default()).unwrap(),
    )
}

/// Top layer (the harder one: 1 mm below the magnets), sub-range |Δx|, |Δy| ≤ 12.5 mm (the
/// sums still span the whole plate) and the stroke's gap range 0.5–3 mm, at the default
/// spacing, so that the dev-profile test stays under a minute; the full range and both layers
/// are `full_range_tables_…` (ignored).
#[test]
fn tables_match_the_direct_model_within_0_2_percent_of_each_peak_at_200_random_positions() {
    let (model, plate) = setup();
    let spec = TableSpec {
        xy_half_range_m: Some(0.0125),
        gap_range_m: Some([0.0005, 0.003]),
        ..TableSpec::default()
    };
    let t0 = std::time::Instant::now();
    let top = build_layer(&model, &plate, &spec, Layer::Top, 2, &|s| eprintln!("{s}")).unwrap();
    eprintln!("build {:.1} s", t0.elapsed().as_secs_f64());
    let tables = CouplingTables {
        key: 0,
        n_flexible: plate.n_flexible(),
        bottom: top.clone(),
        top,
    };
    let worst = compare(&model, &plate, &tables, Layer::Top, 200, 1);
    let max = worst.iter().cloned().fold(0.0, f64::max);
    println!(
        "top worst error / peak per output: {}; max {max:.2e}",
        fmt(&worst)
    );
    assert!(max < 2e-3, "{max}");
}

/// The AVX build of the one-block accumulation gives exactly the SSE2 one (same lane
/// operations in the same order, no fused multiply-add): a table lookup does not depend
/// on the CPU it runs on. Random node values, 2000 random windows.
#[test]
fn avx_and_avx512_accumulation_is_bit_identical_to_the_baseline() {
    #[cfg(target_arch = "x86_64")]
    {
        if !std::arch::is_x86_feature_detected!("avx") {
            println!("no AVX on this CPU: nothing to compare");
            return;
        }
        let mut rng = crate::rng::Rng::new(11);
        let n = [9usize, 8, 6];
        let values = (0..n[0] * n[1] * n[2])
            .map(|_| NodeBlock(std::array::from_fn(|_| rng.normal() as f32)))
            .collect();
        let tab = CouplingTable {
            layer: Layer::Top,
            grid: Grid3 {
                origin_m: [-0.01, -0.01, 0.0],
                spacing_m: [0.0025, 0.0025, 0.0004],
                n,
            },
            n_out: 15,
            blocks_per_node: 1,
            values,
            peak: vec![1.0; 15],
        };
        let mut queries = Vec::with_capacity(2000);
        for _ in 0..2000 {
            let d = [
                -0.01 + 0.02 * rng.uniform(),
                -0.01 + 0.0175 * rng.uniform(),
                0.002 * rng.uniform(),
            ];
            queries.push((Layer::Top, d));
            let w = tab.window(&d).unwrap();
            let base = tab.accumulate_one_block(&w);
            // SAFETY: AVX detected above.
            let avx = unsafe { tab.accumulate_one_block_avx(&w) };
            assert_eq!(base.map(f32::to_bits), avx.map(f32::to_bits), "at {d:?}");
            if std::arch::is_x86_feature_detected!("avx512f") {
                // SAFETY: AVX-512F detected just above.
                let avx512 = unsafe { tab.accumulate_one_block_avx512(&w) };
                assert_eq!(
                    base.map(f32::to_bits),
                    avx512.map(f32::to_bits),
                    "AVX-512 at {d:?}"
                );
            }
        }
        // the fused batch (window, accumulation, conversion) of eval_many_warm, per build
        let tables = CouplingTables {
            key: 0,
            n_flexible: 9,
            bottom: tab.clone(),
            top: tab,
        };
        let mut base = vec![0.0; 15 * queries.len()];
        let mut avx = base.clone();
        assert_eq!(
            tables.eval_many_warm_one_block(&queries, &mut base, 15),
            None
        );
        // SAFETY: AVX detected above.
        assert_eq!(
            unsafe { tables.eval_many_warm_avx(&queries, &mut avx, 15) },
            None
        );
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&base), bits(&avx), "fused AVX batch");
        if std::arch::is_x86_feature_detected!("avx512f") {
            let mut avx512 = base.clone();
            // SAFETY: AVX-512F detected just above.
            let outside = unsafe { tables.eval_many_warm_avx512(&queries, &mut avx512, 15) };
            assert_eq!(outside, None);
            assert_eq!(bits(&base), bits(&avx512), "fused AVX-512 batch");
        }
        // and the per-query path that eval uses
        let mut one = vec![0.0; 15];
        for (q, (layer, d)) in queries.iter().enumerate() {
            tables.eval(*layer, d, &mut one).unwrap();
            assert_eq!(
                bits(&one),
                bits(&base[q * 15..(q + 1) * 15]),
                "eval at {d:?}"
            );
        }
    }
}

#[test]
fn nodes_equal_the_direct_model_exactly() {
    let (model, plate) = setup();
    // coarse and small: these tests check exactness at nodes and the cache, not accuracy
    let spec = TableSpec {
        spacing_xy_m: 0.025 / 6.0,
        xy_half_range_m: Some(0.0085),
        gap_range_m: Some([0.001, 0.0022]),
        ..TableSpec::default()
    };
    let tables = CouplingTables::build(&model, &plate, &spec, 2, &|_| {}).unwrap();
    let tab = &tables.top;
    let g = &tab.grid;
    let mut out = vec![0.0; tab.n_out];
    let t0 = std::time::Instant::now();
    let n = 100_000;
    let mut acc = 0.0;
    for i in 0..n {
        let u = i as f64 / n as f64;
        let d = [
            g.origin_m[0] + u * (g.upper_m(0) - g.origin_m[0]),
            g.origin_m[1] + (1.0 - u) * (g.upper_m(1) - g.origin_m[1]),
            g.origin_m[2] + 0.5 * u * (g.upper_m(2) - g.origin_m[2]),
        ];
        tab.eval(&d, &mut out).unwrap();
        acc += out[2];
    }
    println!(
        "eval {:.0} ns per coil ({acc:.3e})",
        t0.elapsed().as_nanos() as f64 / n as f64
    );
    for (i, j, k) in [(0, 0, 0), (1, 2, 3), (2, 1, 1)] {
        let d = [
            g.origin_m[0] + i as f64 * g.spacing_m[0],
            g.origin_m[1] + j as f64 * g.spacing_m[1],
            g.origin_m[2] + k as f64 * g.spacing_m[2],
        ];
        tab.eval(&d, &mut out).unwrap();
        let r = direct_outputs(&model, &plate, Layer::Top, &d).unwrap();
        for o in 0..tab.n_out {
            assert!(
                (out[o] - r[o]).abs() <= 1e-6 * tab.peak[o] + 1e-12,
                "{o}: {} {}",
                out[o],
                r[o]
            );
        }
    }
}

#[test]
fn eval_many_columns_equal_single_lookups_and_bad_queries_are_errors() {
    let (model, plate) = setup();
    let spec = TableSpec {
        spacing_xy_m: 0.025 / 6.0,
        xy_half_range_m: Some(0.0085),
        gap_range_m: Some([0.001, 0.0022]),
        ..TableSpec::default()
    };
    let tables = CouplingTables::build(&model, &plate, &spec, 2, &|_| {}).unwrap();
    let n_out = tables.top.n_out;
    let mut rng = Rng::new(5);
    let queries: Vec<(Layer, [f64; 3])> = (0..11)
        .map(|i| {
            let layer = if i % 3 == 0 {
                Layer::Bottom
            } else {
                Layer::Top
            };
            let g = &tables.table(layer).grid;
            let d = std::array::from_fn(|a| {
                g.origin_m[a] + rng.uniform() * (g.upper_m(a) - g.origin_m[a])
            });
            (layer, d)
        })
        .collect();
    let mut many = vec![0.0; n_out * queries.len()];
    let mut warm = vec![0.0; n_out * queries.len()];
    tables.eval_many(&queries, &mut many).unwrap();
    tables.eval_many_warm(&queries, &mut warm).unwrap();
    let mut one = vec![0.0; n_out];
    for (q, (layer, d)) in queries.iter().enumerate() {
        tables.eval(*layer, d, &mut one).unwrap();
        assert_eq!(&many[q * n_out..(q + 1) * n_out], &one[..], "query {q}");
        assert_eq!(
            &warm[q * n_out..(q + 1) * n_out],
            &one[..],
            "warm query {q}"
        );
    }
    assert!(tables.eval_many(&queries, &mut many[1..]).is_err());
    assert!(tables.eval_many_warm(&queries, &mut many[1..]).is_err());
    let mut bad = queries.clone();
    bad[7].1[2] = 1.0;
    let e = tables.eval_many(&bad, &mut many).unwrap_err();
    assert!(e.contains("query 7") && e.contains("Δz"), "{e}");
    let e = tables.eval_many_warm(&bad, &mut many).unwrap_err();
    assert!(e.contains("query 7") && e.contains("Δz"), "{e}");
}

fn coarse_spec() -> TableSpec {
    TableSpec {
        spacing_xy_m: 0.025 / 6.0,
        xy_half_range_m: Some(0.0085),
        gap_range_m: Some([0.001, 0.0022]),
        ..TableSpec::default()
    }
}

/// The one-pass assembly as it was before the two-stage split (Vector3 sums, cross
/// product, Φ rows from `magnet_data`), on the same pair lattice.
fn one_pass_assembly(model: &DirectModel, plate: &PlateModel, pairs: &PairLattice) -> Vec<f32> {
    let (centers, phi_rows) = magnet_data(model, plate);
    let [nx, ny, nz] = pairs.grid.n;
    let n_out = N_WRENCH + plate.n_flexible();
    let mut values = Vec::with_capacity(nx * ny * nz * n_out);
    for iz in 0..nz {
        for iy in 0..ny {
            for ix in 0..nx {
                let mut acc = vec![0.0; n_out];
                for ty in &pairs.types {
                    for &(j, m, s) in &ty.members {
                        let ux = (ix as i64 - m[0] - ty.k_lo[0]) as usize;
                        let uy = (iy as i64 - m[1] - ty.k_lo[1]) as usize;
                        let p = ty.force[(iz * ty.nk[1] + uy) * ty.nk[0] + ux];
                        let f = s * Vector3::from(p);
                        let tq = centers[j].cross(&f);
                        for c in 0..3 {
                            acc[c] += f[c];
                            acc[3 + c] += tq[c];
                        }
                        for (k, ph) in phi_rows[j].iter().enumerate() {
                            acc[N_WRENCH + k] += ph[0] * f.x + ph[1] * f.y + ph[2] * f.z;
                        }
                    }
                }
                values.extend(acc.iter().map(|a| *a as f32));
            }
        }
    }
    values
}

#[test]
fn two_stage_nominal_tables_equal_the_one_pass_sum_bit_for_bit() {
    let (model, plate) = setup();
    let spec = coarse_spec();
    let pairs = PairLattices::build(&model, &spec, 2, &|_| {}).unwrap();
    let t = CouplingTables::assemble(&pairs, &model, &plate, None, 2, &|_| {}).unwrap();
    for layer in [Layer::Top, Layer::Bottom] {
        let reference = one_pass_assembly(&model, &plate, pairs.layer(layer));
        let tab = t.table(layer);
        for (i, node) in reference.chunks_exact(tab.n_out).enumerate() {
            for (o, v) in node.iter().enumerate() {
                assert_eq!(
                    tab.node_value(i, o),
                    *v,
                    "{} node {i} output {o}",
                    layer.name()
                );
            }
        }
    }
    // explicit unit errors are the nominal plate: same key, same numbers
    let n = model.n_magnets();
    let unit = MagnetErrors {
        remanence_scale: vec![1.0; n],
        shift_m: vec![[0.0; 3]; n],
    };
    let t1 = CouplingTables::assemble(&pairs, &model, &plate, Some(&unit), 2, &|_| {}).unwrap();
    assert_eq!(t1, t);
    assert_eq!(t.key, table_key(&model, &plate, &spec).unwrap());
}

/// §3.7 scatter (1 % remanence, 50 µm placement in x, y and z) on every magnet: stage 2's
/// first-order shift against the direct model with the magnets displaced, at table nodes
/// (no interpolation error), relative to each output's peak; and the size of the effect.
#[test]
fn magnet_scatter_tables_match_the_direct_model_with_displaced_magnets_at_nodes() {
    let (model, plate) = setup();
    let spec = coarse_spec();
    // the coarse xy spacing τ_p/6 keeps the test fast; the gradient is a difference on the
    // pair lattice, so the default τ_p/12 is a little better (docs/coupling.md)
    let n = model.n_magnets();
    let errors = MagnetErrors::random(n, 0.01, [50e-6; 3], 42);
    let pairs = PairLattices::build(&model, &spec, 2, &|_| {}).unwrap();
    let t0 = std::time::Instant::now();
    let t = CouplingTables::assemble(&pairs, &model, &plate, Some(&errors), 2, &|_| {}).unwrap();
    println!("stage 2 with errors: {:.2} s", t0.elapsed().as_secs_f64());
    let nominal = CouplingTables::assemble(&pairs, &model, &plate, None, 2, &|_| {}).unwrap();
    assert_ne!(t.key, nominal.key);
    for layer in [Layer::Top, Layer::Bottom] {
        let tab = t.table(layer);
        let g = &tab.grid;
        let (mut worst, mut effect) = (0.0f64, f64::INFINITY);
        let mut out = vec![0.0; tab.n_out];
        let mut out0 = vec![0.0; tab.n_out];
        // interior and edge nodes (the z ends use one-sided differences)
        for (i, j, k) in [(0, 0, 0), (3, 2, 1), (2, 4, 3), (1, 1, 3)] {
            let d = [
                g.origin_m[0] + i as f64 * g.spacing_m[0],
                g.origin_m[1] + j as f64 * g.spacing_m[1],
                g.origin_m[2] + k as f64 * g.spacing_m[2],
            ];
            tab.eval(&d, &mut out).unwrap();
            nominal.eval(layer, &d, &mut out0).unwrap();
            let r = direct_outputs_with_errors(&model, &plate, layer, &d, &errors).unwrap();
            let (mut w, mut e) = (0.0f64, 0.0f64);
            for o in 0..tab.n_out {
                w = w.max((out[o] - r[o]).abs() / tab.peak[o]);
                e = e.max((out0[o] - r[o]).abs() / tab.peak[o]);
            }
            worst = worst.max(w);
            effect = effect.min(e);
        }
        println!(
                "{}: first-order shift error / peak {worst:.2e}; smallest effect of the errors {effect:.2e}",
                layer.name()
            );
        assert!(worst < 4e-4 && worst < 0.1 * effect, "{worst} {effect}");
    }
}

#[test]
fn magnet_errors_of_the_wrong_length_or_too_large_are_errors() {
    let g = Geometry::reference();
    let n = g.plate.magnets.len();
    let h = [0.002, 0.002, 0.0004];
    let e = MagnetErrors {
        remanence_scale: vec![1.0; n - 1],
        shift_m: vec![],
    };
    let msg = e.validate(n, &h).unwrap_err();
    assert!(
        msg.contains("remanence_scale") && msg.contains(&format!("{}", n - 1)),
        "{msg}"
    );
    let mut e = MagnetErrors::random(n, 0.01, [50e-6; 3], 1);
    assert!(e.validate(n, &h).is_ok());
    e.shift_m[3][2] = 0.0003;
    let msg = e.validate(n, &h).unwrap_err();
    assert!(msg.contains("shift_m[3][2]"), "{msg}");
}

/// C¹: at interior cell boundaries in x, y and z the one-sided slopes (second-order
/// differences over ε = h/100 on each side) agree to 1e-3 of peak/h for every output; a
/// C⁰-only interpolant (e.g. a wrong derivative weight) jumps by O(h·f″).
#[test]
fn lookup_first_derivative_is_continuous_across_cell_boundaries() {
    let (model, plate) = setup();
    let tables = CouplingTables::build(&model, &plate, &coarse_spec(), 2, &|_| {}).unwrap();
    let tab = &tables.top;
    let g = &tab.grid;
    let n = tab.n_out;
    let (mut fm, mut fp) = (vec![vec![0.0; n]; 3], vec![vec![0.0; n]; 3]);
    let mut worst = 0.0f64;
    for axis in 0..3 {
        let h = g.spacing_m[axis];
        let eps = 0.01 * h;
        for node in [1, 2] {
            let mut b = [
                g.origin_m[0] + 1.37 * g.spacing_m[0],
                g.origin_m[1] + 2.61 * g.spacing_m[1],
                g.origin_m[2] + 1.45 * g.spacing_m[2],
            ];
            b[axis] = g.origin_m[axis] + node as f64 * h;
            for k in 0..3 {
                let (mut m, mut p) = (b, b);
                m[axis] -= k as f64 * eps;
                p[axis] += k as f64 * eps;
                tab.eval(&m, &mut fm[k]).unwrap();
                tab.eval(&p, &mut fp[k]).unwrap();
            }
            for o in 0..n {
                let left = (3.0 * fm[0][o] - 4.0 * fm[1][o] + fm[2][o]) / (2.0 * eps);
                let right = (-3.0 * fp[0][o] + 4.0 * fp[1][o] - fp[2][o]) / (2.0 * eps);
                worst = worst.max((left - right).abs() * h / tab.peak[o]);
            }
        }
    }
    println!("worst slope jump · h / peak: {worst:.2e}");
    assert!(worst < 1e-3, "{worst}");
}

#[test]
fn a_truncated_or_corrupted_cache_is_rejected_and_rebuilt() {
    let (model, plate) = setup();
    // coarse and small: these tests check exactness at nodes and the cache, not accuracy
    let spec = TableSpec {
        spacing_xy_m: 0.025 / 6.0,
        xy_half_range_m: Some(0.0085),
        gap_range_m: Some([0.001, 0.0022]),
        ..TableSpec::default()
    };
    let dir = std::env::temp_dir().join(format!("dlpm-coupling-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let t = CouplingTables::load_or_build(&dir, &model, &plate, &spec, 2, &|_| {}).unwrap();
    let path = CouplingTables::cache_path(&dir, t.key);
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(CouplingTables::from_bytes(&bytes, t.key).unwrap(), t);
    assert!(CouplingTables::from_bytes(&bytes[..bytes.len() - 1], t.key).is_err());
    let mut bad = bytes.clone();
    bad[100] ^= 1;
    assert!(CouplingTables::from_bytes(&bad, t.key).is_err());
    assert!(CouplingTables::from_bytes(&bytes, t.key ^ 1).is_err());
    std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
    let log = std::sync::Mutex::new(String::new());
    let t2 = CouplingTables::load_or_build(&dir, &model, &plate, &spec, 2, &|s| {
        log.lock().unwrap().push_str(s)
    })
    .unwrap();
    assert_eq!(t2, t);
    assert!(log.lock().unwrap().contains("rebuilding"));
    let t3 = CouplingTables::load_or_build(&dir, &model, &plate, &spec, 2, &|_| {}).unwrap();
    assert_eq!(t3, t);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Full range, full gap range: build time, size, interpolation time and the worst errors at
/// 200 random positions per layer. `cargo test -p dlpm --lib full_range -- --ignored --nocapture`
#[test]
#[ignore]
fn full_range_tables_match_the_direct_model_within_0_2_percent() {
    let (model, plate) = setup();
    let spec = TableSpec::default();
    // the default tables from the one cache of the FMUs and the CLI (built there, ~90 s, when missing)
    let dir = crate::em::actuation::cache_dir();
    let t0 = std::time::Instant::now();
    let tables =
        CouplingTables::load_or_build(&dir, &model, &plate, &spec, 2, &|s| eprintln!("{s}"))
            .unwrap();
    println!("load or build {:.1} s", t0.elapsed().as_secs_f64());
    let bytes = tables.to_bytes().unwrap();
    println!("size {} bytes; grid {:?}", bytes.len(), tables.top.grid);
    let mut out = vec![0.0; tables.top.n_out];
    let n = 200_000;
    let t1 = std::time::Instant::now();
    let mut s = 0.0;
    for i in 0..n {
        let x = -0.17 + 0.34 * (i as f64 / n as f64);
        let d = [x, 0.3 * x, tables.top.grid.origin_m[2] + 0.001];
        tables.eval(Layer::Top, &d, &mut out).unwrap();
        s += out[2];
    }
    println!(
        "eval {:.0} ns per coil ({s:.3})",
        t1.elapsed().as_nanos() as f64 / n as f64
    );
    for (layer, seed) in [(Layer::Top, 11), (Layer::Bottom, 12)] {
        let worst = compare(&model, &plate, &tables, layer, 200, seed);
        let max = worst.iter().cloned().fold(0.0, f64::max);
        println!("{} peaks {}", layer.name(), fmt(&tables.table(layer).peak));
        println!(
            "{} worst error / peak: {}; max {max:.2e}",
            layer.name(),
            fmt(&worst)
        );
        assert!(max < 2e-3);
    }
}

/// The error of neglecting the coil's orientation relative to the plate: the direct model at
/// rotated poses (|χ|, |ψ| = 1 mrad, |ζ| = 10 mrad) vs [R·F; R·τ; F_f] from the table at
/// Δ = Rᵀ(c − t). `cargo test -p dlpm --lib coupling::tests::rotation -- --ignored --nocapture`
#[test]
#[ignore]
fn rotation_neglect_error_is_below_0_3_percent_for_1_mrad_tilt_and_below_5_percent_for_10_mrad_yaw()
{
    let (model, plate) = setup();
    let spec = TableSpec {
        xy_half_range_m: Some(0.0125),
        gap_range_m: Some([0.0005, 0.003]),
        ..TableSpec::default()
    };
    let tab = build_layer(&model, &plate, &spec, Layer::Top, 2, &|_| {}).unwrap();
    let (_, phi_rows) = magnet_data(&model, &plate);
    let coil = model.layer_coil(Layer::Top).unwrap();
    let c = Vector3::from(coil.center_m);
    let com_z = model.geometry().plate.mass_properties().com_build_m.z;
    for rot in [
        [1e-3, 0.0, 0.0],
        [0.0, 1e-3, 0.0],
        [0.0, 0.0, 10e-3],
        [1e-3, -1e-3, 10e-3],
    ] {
        let mut worst = vec![0.0f64; tab.n_out];
        for d0 in [[0.004, -0.003], [-0.008, 0.006], [0.0, 0.0]] {
            let pose = Pose::from_array([
                c.x - d0[0],
                c.y - d0[1],
                0.0015 + com_z,
                rot[0],
                rot[1],
                rot[2],
            ]);
            let r = pose.rotation();
            let delta = r.transpose() * (c - pose.translation());
            let mut out = vec![0.0; tab.n_out];
            tab.eval(&[delta.x, delta.y, delta.z], &mut out).unwrap();
            let f_t = r * Vector3::new(out[0], out[1], out[2]);
            let tq_t = r * Vector3::new(out[3], out[4], out[5]);
            let (f, w) = model.coil_forces(&pose, &coil).unwrap();
            let mut direct = w.to_vec();
            for k in 0..plate.n_flexible() {
                direct.push(
                    f.iter()
                        .zip(&phi_rows)
                        .map(|(fj, ph)| {
                            let fp = r.transpose() * fj;
                            ph[k][0] * fp.x + ph[k][1] * fp.y + ph[k][2] * fp.z
                        })
                        .sum::<f64>(),
                );
            }
            let mut table = vec![f_t.x, f_t.y, f_t.z, tq_t.x, tq_t.y, tq_t.z];
            table.extend_from_slice(&out[6..]);
            for o in 0..tab.n_out {
                worst[o] = worst[o].max((table[o] - direct[o]).abs() / tab.peak[o]);
            }
        }
        let max = worst.iter().cloned().fold(0.0, f64::max);
        println!(
            "rotation {rot:?}: worst / peak {}; max {max:.2e}",
            fmt(&worst)
        );
        let bound = if rot[2] == 0.0 { 3e-3 } else { 5e-2 };
        assert!(max < bound, "{rot:?}: {max} ≥ {bound}");
    }
}

#[test]
fn the_table_key_ignores_the_damping_but_not_the_mode_shapes() {
    let g = Geometry::reference();
    let q = Quadrature::default();
    let t = TableSpec::default();
    let key = |p: &PlateSpec| table_key_of(&g, &q, p, &t, None).unwrap();
    let base = PlateSpec::default();
    let damped = PlateSpec {
        damping_ratio: 2.0 * base.damping_ratio,
        damping_ratio_per_mode: vec![0.02, 0.03],
        ..base.clone()
    };
    assert_ne!(base.damping_ratio, damped.damping_ratio);
    assert_eq!(key(&base), key(&damped));
    assert_eq!(key(&base), default_tables_key().unwrap());
    let stiffer = PlateSpec {
        modulus_factor: 0.97,
        ..base.clone()
    };
    assert_ne!(key(&base), key(&stiffer));
}
