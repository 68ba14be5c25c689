//! Command-line front end of the electromagnetic model: `dlpm geometry`, `dlpm force`,
//! `dlpm coupling --rank-map` (docs/design.md §1). SI units throughout; `--json` prints a stable
//! schema (fields may be added, none renamed).

use dlpm::em::force::{rank_entry, stroke_grid, DirectModel, Quadrature, RankEntry};
use dlpm::geometry::{Geometry, Pose};
use serde_json::{json, Value};

/// Options shared by the electromagnetic subcommands.
#[derive(Clone, Debug, Default, clap::Args)]
pub struct EmArgs {
    /// Geometry override file (JSON or TOML, the `Geometry` schema; unknown keys are errors).
    #[arg(long)]
    pub config: Option<std::path::PathBuf>,
    /// Gauss–Legendre points per panel and direction (quadrature order).
    #[arg(long, default_value_t = Quadrature::default().order)]
    pub order: usize,
    /// Worker threads for M^M (0: all available cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// `geometry` only: print the full configuration (the `--config` schema, build frame) as
    /// JSON instead of the summary.
    #[arg(long)]
    pub print_config: bool,
}

impl EmArgs {
    fn geometry(&self) -> Result<Geometry, String> {
        match &self.config {
            Some(p) => Geometry::from_file(p),
            None => Ok(Geometry::reference()),
        }
    }

    fn threads(&self) -> usize {
        if self.threads > 0 {
            self.threads
        } else {
            std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1)
        }
    }
}

fn v3(v: &nalgebra::Vector3<f64>) -> Value {
    json!([v.x, v.y, v.z])
}

fn m3(m: &nalgebra::Matrix3<f64>) -> Value {
    json!([
        [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
        [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        [m[(2, 0)], m[(2, 1)], m[(2, 2)]]
    ])
}

fn pose_or_nominal(g: &Geometry, pose: Option<&str>) -> Result<Pose, String> {
    match pose {
        Some(t) => Pose::parse(t),
        None => Ok(g.nominal_pose(0.0, 0.0)),
    }
}

/// `dlpm geometry [--pose ...] [--json]`: plate mass properties, magnets (plate frame), coils
/// (stator frame) and the active coils at the pose (default: nominal levitation at x = y = 0).
pub fn geometry(args: &EmArgs, pose: Option<&str>, as_json: bool) -> Result<String, String> {
    let g = args.geometry()?;
    if args.print_config {
        return serde_json::to_string_pretty(&g).map_err(|e| e.to_string());
    }
    let pose = pose_or_nominal(&g, pose)?;
    let mp = g.plate.mass_properties();
    let r = pose.rotation();
    let inertia_stator = r * mp.inertia_kg_m2 * r.transpose();
    let centers = g.plate.magnet_centers_plate_m();
    let magnets: Vec<Value> = g
        .plate
        .magnets
        .iter()
        .zip(&centers)
        .map(|(m, c)| {
            json!({
                "center": v3(c),
                "size": m.size_m,
                "rotation_z_deg": m.rotation_z_deg,
                "polarization_T": m.polarization_t,
                "kind": m.kind,
                "mu_r": m.mu_r,
            })
        })
        .collect();
    let coils: Vec<Value> = g
        .coils
        .coils
        .iter()
        .map(|c| {
            json!({
                "id": c.id,
                "layer": c.layer.name(),
                "quadrant": c.quadrant,
                "amplifier": c.amplifier,
                "center": c.center_m,
                "outer_x": c.outer_x_m,
                "outer_y": c.outer_y_m,
                "bundle_width": c.bundle_width_m,
                "height": c.height_m,
                "turns": c.turns,
                "conductor_axis": c.conductor_axis.name(),
                "corner_inner_radius": c.corner_inner_radius_m,
                "current_sense": "counter-clockwise seen from +z for positive current",
            })
        })
        .collect();
    let active = g.coils.active_coils(&pose);
    if as_json {
        let out = json!({
            "units": "SI (m, kg, T, A); magnets in the plate frame, coils in the stator frame",
            "pose": pose.to_array(),
            "pose_rotation": m3(&r),
            "plate": {
                "mass_kg": mp.mass_kg,
                "com": v3(&pose.translation()),
                "inertia": m3(&inertia_stator),
                "inertia_plate_axes": m3(&mp.inertia_kg_m2),
                "com_in_build_frame": v3(&mp.com_build_m),
                "lattice_center_in_plate_frame": v3(&(-mp.com_build_m)),
                "top_mirror_corners_from_com": g.plate.top_mirror_corners_from_com_m().iter().map(v3).collect::<Vec<_>>(),
            },
            "magnets": magnets,
            "coils": coils,
            "active_coils": active,
            "amplifier_limit_A": g.coils.amplifier_limit_a,
        });
        return serde_json::to_string_pretty(&out).map_err(|e| e.to_string());
    }
    let i = mp.inertia_kg_m2;
    Ok(format!(
        "plate: {} magnets, mass {:.4} kg, centre of mass {:?} m (build frame)\n\
         inertia about the centre of mass (kg·m²): Ixx {:.5} Iyy {:.5} Izz {:.5} Ixy {:.2e}\n\
         coils: {} ({} amplifiers, limit {} A); nominal gap {} m\n\
         pose {:?}: active coils {:?}",
        g.plate.magnets.len(),
        mp.mass_kg,
        mp.com_build_m.as_slice(),
        i[(0, 0)],
        i[(1, 1)],
        i[(2, 2)],
        i[(0, 1)],
        g.coils.coils.len(),
        g.coils.n_amplifiers,
        g.coils.amplifier_limit_a,
        g.stroke.nominal_gap_m,
        pose.to_array(),
        active
    ))
}

/// `dlpm force --pose ... --coil ID --direct [--json]`: force per ampere on every magnet and the
/// wrench about the centre of mass, stator frame, from the direct model.
pub fn force(args: &EmArgs, pose: &str, coil_id: usize, as_json: bool) -> Result<String, String> {
    let g = args.geometry()?;
    let pose = Pose::parse(pose)?;
    let coil = g
        .coils
        .coil(coil_id)
        .ok_or_else(|| {
            format!(
                "--coil: expected 1..={}, got {coil_id}",
                g.coils.coils.len()
            )
        })?
        .clone();
    let model = DirectModel::new(&g, Quadrature::with_order(args.order))?;
    let (f, w) = model.coil_forces(&pose, &coil)?;
    let evaluations = model.count_evaluations(&model.place(&pose), &[coil_id]);
    if as_json {
        let per: Vec<Value> = f.iter().map(v3).collect();
        let out = json!({
            "pose": pose.to_array(),
            "coil": coil_id,
            "quadrature_order": args.order,
            "field_evaluations": evaluations,
            "per_magnet_N_per_A": per,
            "wrench_per_A": w,
        });
        return serde_json::to_string_pretty(&out).map_err(|e| e.to_string());
    }
    Ok(format!(
        "coil {coil_id} at pose {:?}: force on the plate per ampere [{:.5} {:.5} {:.5}] N/A, \
         torque about the centre of mass [{:.5} {:.5} {:.5}] N·m/A",
        pose.to_array(),
        w[0],
        w[1],
        w[2],
        w[3],
        w[4],
        w[5]
    ))
}

/// `dlpm coupling --rank-map`: rank of M^r with any single coil removed over a stroke grid,
/// the smallest singular value, and the minimum-norm levitation current (6).
pub fn rank_map(args: &EmArgs, n_xy: usize, as_json: bool) -> Result<String, String> {
    let g = args.geometry()?;
    let model = DirectModel::new(&g, Quadrature::with_order(args.order))?;
    let poses = stroke_grid(&g, n_xy);
    let threads = args.threads();
    let entries: Vec<RankEntry> = poses
        .iter()
        .map(|p| rank_entry(&model, p, threads))
        .collect::<Result<_, _>>()?;
    let by = |f: fn(&RankEntry) -> f64, min: bool| {
        entries
            .iter()
            .min_by(|a, b| {
                let (x, y) = (f(a), f(b));
                if min {
                    x.total_cmp(&y)
                } else {
                    y.total_cmp(&x)
                }
            })
            .cloned()
    };
    let worst_raw = by(|e| e.sigma_min_drop_one, true).ok_or("rank map: no poses")?;
    let worst_rel = by(|e| e.sigma_min_drop_one_scaled / e.sigma_max_scaled, true)
        .ok_or("rank map: no poses")?;
    let peak = by(|e| e.levitation_peak_a, false).ok_or("rank map: no poses")?;
    let nominal = rank_entry(&model, &g.nominal_pose(0.0, 0.0), threads)?;
    let limit = g.coils.amplifier_limit_a;
    if as_json {
        let list: Vec<Value> = entries
            .iter()
            .map(|e| {
                json!({
                    "pose": e.pose.to_array(),
                    "sigma_min_all": e.sigma_min_all,
                    "sigma_min_drop_one": e.sigma_min_drop_one,
                    "sigma_min_drop_one_scaled": e.sigma_min_drop_one_scaled,
                    "sigma_max_scaled": e.sigma_max_scaled,
                    "worst_dropped_amplifier": e.worst_dropped_amplifier,
                    "levitation_peak_A": e.levitation_peak_a,
                })
            })
            .collect();
        let out = json!({
            "poses": entries.len(),
            "quadrature_order": args.order,
            "torque_scale_m": dlpm::em::force::TORQUE_SCALE_M,
            "sigma_min_drop_one_min": worst_raw.sigma_min_drop_one,
            "sigma_min_drop_one_min_pose": worst_raw.pose.to_array(),
            "relative_sigma_min_drop_one_min": worst_rel.sigma_min_drop_one_scaled / worst_rel.sigma_max_scaled,
            "relative_sigma_min_pose": worst_rel.pose.to_array(),
            "rank6_everywhere": entries.iter().all(|e| e.sigma_min_drop_one_scaled > 1e-6 * e.sigma_max_scaled),
            "levitation_peak_A_max": peak.levitation_peak_a,
            "levitation_peak_A_pose": peak.pose.to_array(),
            "levitation_peak_A_nominal": nominal.levitation_peak_a,
            "amplifier_limit_A": limit,
            "entries": list,
        });
        return serde_json::to_string_pretty(&out).map_err(|e| e.to_string());
    }
    Ok(format!(
        "rank map over {} poses of the stroke (quadrature order {}):\n\
         min over the stroke of σ_min(M^r with one coil removed) = {:.4} (mixed N/A, N·m/A) at pose {:?}\n\
         min of σ_min/σ_max with torque rows / {} m = {:.4} at pose {:?} (amplifier {} removed)\n\
         rank 6 with any single coil removed: {}\n\
         levitation (weight {:.2} N) by minimum-norm currents (6): peak {:.3} A at nominal pose, \
         max {:.3} A over the stroke at {:?}; amplifier limit {} A",
        entries.len(),
        args.order,
        worst_raw.sigma_min_drop_one,
        worst_raw.pose.to_array(),
        dlpm::em::force::TORQUE_SCALE_M,
        worst_rel.sigma_min_drop_one_scaled / worst_rel.sigma_max_scaled,
        worst_rel.pose.to_array(),
        worst_rel.worst_dropped_amplifier,
        if entries.iter().all(|e| e.sigma_min_drop_one_scaled > 1e-6 * e.sigma_max_scaled) {
            "yes"
        } else {
            "NO"
        },
        g.plate.mass_properties().mass_kg * dlpm::em::force::GRAVITY_M_S2,
        nominal.levitation_peak_a,
        peak.levitation_peak_a,
        peak.pose.to_array(),
        limit
    ))
}

/// `dlpm coupling --build-tables DIR`: loads or builds (progress on stderr) the coupling tables
/// of the geometry (default: the reference), the default plate model and the default table
/// spec into DIR, file name `CouplingTables::cache_path`, and writes that plate model beside
/// them (`PlateModel::file_name`). Fast when the tables are already there.
pub fn build_tables(args: &EmArgs, dir: &std::path::Path, as_json: bool) -> Result<String, String> {
    use dlpm::em::coupling::{CouplingTables, TableSpec};
    use dlpm::mechanics::plate::{PlateModel, PlateSpec};
    // the directory first: a wrong one is refused before any minute of work
    std::fs::create_dir_all(dir).map_err(|e| format!("coupling cache dir {dir:?}: {e}"))?;
    let g = args.geometry()?;
    let model = DirectModel::new(&g, Quadrature::with_order(args.order))?;
    let spec = PlateSpec::default();
    let plate = PlateModel::new(&spec)?;
    // the plate model beside the tables: an FMU shipping both starts without solving it
    let plate_path = dir.join(PlateModel::file_name(&spec)?);
    dlpm::shared::save_atomic(dir, &plate_path, &plate.to_bytes()?, "plate model")?;
    let t0 = std::time::Instant::now();
    let built = std::cell::Cell::new(true);
    let tables = CouplingTables::load_or_build(
        dir,
        &model,
        &plate,
        &TableSpec::default(),
        args.threads(),
        &|s| {
            if s.starts_with("coupling tables loaded") {
                built.set(false);
            }
            eprintln!("{s}");
        },
    )?;
    let build_s = t0.elapsed().as_secs_f64();
    let path = CouplingTables::cache_path(dir, tables.key);
    let bytes = std::fs::metadata(&path)
        .map_err(|e| format!("coupling tables {path:?}: {e}"))?
        .len();
    let key = format!("{:016x}", tables.key);
    let how = if built.get() { "built" } else { "loaded" };
    if as_json {
        Ok(
            json!({"path": path, "key": key, "bytes": bytes, "build_s": build_s, "status": how,
                   "plate_path": plate_path})
            .to_string(),
        )
    } else {
        Ok(format!(
            "{}\nkey {key}, {bytes} bytes, {how} in {build_s:.1} s",
            path.display()
        ))
    }
}

/// `dlpm coupling --modal-choice [--half-range M] [--step M] [--controlled N] [--max-leak R]
/// [--json]`: per flexible mode the plate position and amplifier with the strongest modal
/// coupling among the selective ones (`actuation::modal_coupling_choice`).
pub fn modal_choice(
    args: &EmArgs,
    half_range_m: f64,
    step_m: f64,
    n_controlled: usize,
    max_leak: f64,
    as_json: bool,
) -> Result<String, String> {
    use dlpm::em::actuation::{load_tables, modal_coupling_choices, Actuation, Selectivity};
    use dlpm::em::coupling::TableSpec;
    use dlpm::mechanics::plate::{PlateModel, PlateSpec};
    if !(half_range_m.is_finite() && half_range_m >= 0.0) {
        return Err(format!(
            "--half-range: expected a finite value >= 0, got {half_range_m}"
        ));
    }
    if !(step_m.is_finite() && step_m > 0.0) {
        return Err(format!("--step: expected a finite value > 0, got {step_m}"));
    }
    if max_leak.is_nan() || max_leak < 0.0 {
        return Err(format!(
            "--max-leak: expected a value >= 0 (or inf), got {max_leak}"
        ));
    }
    let g = args.geometry()?;
    let model = DirectModel::new(&g, Quadrature::with_order(args.order))?;
    let plate = PlateModel::new(&PlateSpec::from_geometry(&g)?)?;
    let tables = load_tables(
        None,
        &model,
        &plate,
        &TableSpec::default(),
        None,
        args.threads(),
        &|s| eprintln!("{s}"),
    )?;
    let act = Actuation::new(&g.coils, &tables)?;
    let n = (half_range_m / step_m).floor() as i64;
    let positions: Vec<(f64, f64)> = (-n..=n)
        .flat_map(|i| (-n..=n).map(move |j| (i as f64 * step_m, j as f64 * step_m)))
        .collect();
    let f = plate.frequencies_hz();
    if n_controlled > plate.n_flexible() {
        return Err(format!(
            "--controlled: expected 0..={}, got {n_controlled}",
            plate.n_flexible()
        ));
    }
    let layout = dlpm::metrology::sensors::SensorLayout::default();
    let aux: Vec<[f64; 2]> = layout
        .aux_y_m
        .iter()
        .flat_map(|y| layout.aux_x_m.iter().map(move |x| [*x, *y]))
        .collect();
    let sel = Selectivity {
        plate: &plate,
        aux_xy_m: &aux,
        n_controlled,
        max_leak_ratio: max_leak,
    };
    let modes: Vec<usize> = (1..=plate.n_flexible()).collect();
    let choices: Vec<(_, f64)> =
        modal_coupling_choices(&act, &tables, &g, &modes, &positions, Some(&sel))?
            .into_iter()
            .map(|c| {
                let fh = f[c.mode - 1];
                (c, fh)
            })
            .collect();
    if as_json {
        let modes: Vec<Value> = choices
            .iter()
            .map(|(c, fh)| {
                json!({"mode": c.mode, "frequency_hz": fh, "x_m": c.x_m, "y_m": c.y_m,
                       "amplifier": c.amplifier, "quadrant": c.quadrant,
                       "modal_force_per_a": c.modal_force_per_a, "leak_ratio": c.leak_ratio})
            })
            .collect();
        return serde_json::to_string_pretty(&json!({
            "half_range_m": half_range_m, "step_m": step_m, "candidates": positions.len(),
            "controlled": n_controlled, "max_leak": if max_leak.is_finite() { json!(max_leak) } else { json!("inf") },
            "modes": modes,
        }))
        .map_err(|e| e.to_string());
    }
    let mut out = format!(
        "strongest modal coupling over {} positions (±{half_range_m} m, step {step_m} m) with the \
         modes above {n_controlled} leaking at most {max_leak}:\n",
        positions.len()
    );
    for (c, fh) in &choices {
        out.push_str(&format!(
            "mode {} ({fh:.1} Hz): plate at ({:.3}, {:.3}) m, amplifier {} (quadrant {}), {:.4e} per A, leak {:.3}\n",
            c.mode, c.x_m, c.y_m, c.amplifier, c.quadrant, c.modal_force_per_a, c.leak_ratio
        ));
    }
    Ok(out)
}
