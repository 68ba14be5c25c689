//! `dlpm modes`: the plate's modal model (3) from the command line: flexible frequencies,
//! damping ratios, effective masses, the Table I updating and the rigid body; `--plate` for a
//! plain homogeneous free rectangular plate; `--shapes out.png` for a Fig. 4-like plot of the
//! first four mode shapes (drawn by matplotlib through `python/plot_mode_shapes.py`);
//! `--geometry g.json` for the plate model of a geometry file (`PlateSpec::from_geometry`).
//! The rigid body printed is the plant's (`PlateModel::rigid`: the discrete magnet plate's
//! mass properties by default), with the smeared layers' inertia (the Ritz model's rigid part)
//! beside it.

use clap::Args;
use dlpm::geometry::Geometry;
use dlpm::mechanics::plate::{PlateModel, PlateSpec};
use dlpm::mechanics::rigid_body::RigidBody;
use serde_json::json;
use std::path::{Path, PathBuf};

/// The script that draws the shapes; embedded so the binary works from any directory.
/// Appends a line to the output text (printed at once, so a closed pipe is not a panic).
macro_rules! say {
    ($buf:expr, $($t:tt)*) => {{
        use std::fmt::Write as _;
        let _ = writeln!($buf, $($t)*);
    }};
}

const PLOT_SCRIPT: &str = include_str!("../../../../python/plot_mode_shapes.py");

#[derive(Args, Debug)]
pub struct ModesArgs {
    /// Print JSON: {"modes": [{"index", "frequency_hz", "damping", ..., "w_at_aux" (top-surface
    /// z per unit modal coordinate at the 25 auxiliary beams, plate centred)}], "rigid_body", ...}.
    #[arg(long)]
    pub json: bool,
    /// A homogeneous free rectangular plate instead of the magnet plate (SI, no updating):
    /// LENGTH,WIDTH,THICKNESS,E,NU,RHO (m, m, m, Pa, -, kg/m³).
    #[arg(long, value_name = "L,W,T,E,NU,RHO")]
    pub plate: Option<String>,
    /// JSON or TOML file overriding any key of the plate spec (`dlpm::mechanics::plate::PlateSpec`).
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Geometry file (JSON/TOML, `dlpm::geometry::Geometry`) whose magnet plate gives the plate
    /// model (planform, layers, mirrors, discrete rigid body); other keys at their defaults.
    #[arg(long, value_name = "FILE")]
    pub geometry: Option<PathBuf>,
    /// The plant's plate with the realism model on (docs/design.md §3.7: modulus factor and
    /// corner mass of the typical realism, the plant's default seed), applied to the plate
    /// chosen by the other options: the shapes the plant has, beside those the controller
    /// assumes (`dlpm modes`).
    #[arg(long)]
    pub realism: bool,
    /// Draw the z deflection of the top surface of the first four modes (like Fig. 4) to a PNG.
    #[arg(long, value_name = "OUT.png")]
    pub shapes: Option<PathBuf>,
}

fn parse_plate(s: &str) -> Result<PlateSpec, String> {
    let names = ["LENGTH", "WIDTH", "THICKNESS", "E", "NU", "RHO"];
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 6 {
        return Err(format!(
            "--plate: expected 6 comma-separated values {}, got {} ({s:?})",
            names.join(","),
            parts.len()
        ));
    }
    let mut v = [0.0; 6];
    for (i, p) in parts.iter().enumerate() {
        v[i] = p
            .parse::<f64>()
            .map_err(|_| format!("--plate {}: expected a number, got {p:?}", names[i]))?;
    }
    let spec = PlateSpec::homogeneous(v[0], v[1], v[2], v[3], v[4], v[5]);
    spec.validate().map_err(|e| format!("--plate: {e}"))?;
    Ok(spec)
}

fn load_config(path: &Path) -> Result<PlateSpec, String> {
    let text =
        std::fs::read_to_string(path).map_err(|e| format!("--config {}: {e}", path.display()))?;
    let is_toml = path.extension().and_then(|e| e.to_str()) == Some("toml");
    if is_toml {
        toml::from_str(&text).map_err(|e| format!("--config {}: {e}", path.display()))
    } else {
        serde_json::from_str(&text).map_err(|e| format!("--config {}: {e}", path.display()))
    }
}

/// Smallest effective mass of mode k over the top surface, 1/max|φ_z|² (kg): the mass of the
/// single-degree-of-freedom oscillator with the same receptance as the mode at its most mobile
/// point of the top mirror, and that point (frame T).
fn effective_mass(model: &PlateModel, k: usize) -> (f64, [f64; 2]) {
    let n = 41;
    let (xs, ys, w) = model.top_surface_grid(k, n, n);
    let (i, wmax) = w.iter().enumerate().fold((0, 0.0f64), |acc, (i, v)| {
        if v.abs() > acc.1 {
            (i, v.abs())
        } else {
            acc
        }
    });
    (1.0 / (wmax * wmax), [xs[i % n], ys[i / n]])
}

pub fn run(args: &ModesArgs) -> Result<(), String> {
    let mut text = String::new();
    let homogeneous = args.plate.is_some();
    let given = [
        args.plate.is_some(),
        args.config.is_some(),
        args.geometry.is_some(),
    ];
    if given.iter().filter(|g| **g).count() > 1 {
        return Err("--plate, --config, --geometry: expected at most one of them, got more".into());
    }
    let spec = if let Some(p) = &args.plate {
        parse_plate(p)?
    } else if let Some(c) = &args.config {
        load_config(c)?
    } else if let Some(g) = &args.geometry {
        PlateSpec::from_geometry(&Geometry::from_file(g)?)?
    } else {
        PlateSpec::default()
    };
    let spec = if args.realism {
        let mut s = spec;
        dlpm::plant::Realism::typical().apply_to_plate(&mut s);
        s
    } else {
        spec
    };
    let model = PlateModel::new(&spec)?;
    let f = model.frequencies_hz();
    let two_pi = 2.0 * std::f64::consts::PI;
    // λ = ω L² √(ρh/D) for a homogeneous plate (Leissa's parameter, L = length along x).
    let lambda = |w: f64| -> Option<f64> {
        if !homogeneous {
            return None;
        }
        let l = &spec.layers[0];
        let d =
            l.youngs_modulus_pa * l.thickness_m.powi(3) / (12.0 * (1.0 - l.poisson_ratio.powi(2)));
        Some(w * spec.length_x_m.powi(2) * (l.density_kg_m3 * l.thickness_m / d).sqrt())
    };
    // Top-surface z deflection per unit modal coordinate at the default auxiliary grid, plate
    // centred under it (centre of mass at the metrology origin, no rotation): zaux index
    // 5·iy + ix, what the plant FMU's zaux[1..25] see of each mode.
    let layout = dlpm::metrology::sensors::SensorLayout::default();
    let (z_top, _) = model.top_and_bottom_z_t_m();
    let mut buf = vec![0.0; dlpm::mechanics::plate::MAX_MODES];
    let mut at_aux = vec![vec![0.0; 25]; model.n_flexible()];
    for (iy, y) in layout.aux_y_m.iter().enumerate() {
        for (ix, x) in layout.aux_x_m.iter().enumerate() {
            model.mode_component([*x, *y, z_top], 2, &mut buf);
            for (k, a) in at_aux.iter_mut().enumerate() {
                a[5 * iy + ix] = buf[k];
            }
        }
    }
    let modes: Vec<serde_json::Value> = (0..model.n_flexible())
        .map(|k| {
            let (m_eff, at) = effective_mass(&model, k);
            let mut v = json!({
                "index": k + 1,
                "frequency_hz": f[k],
                "damping": model.zeta[k],
                "model_frequency_hz": model.model_omega_rad_s[k] / two_pi,
                "effective_mass_kg": m_eff,
                "effective_mass_at_t_m": at,
                "w_at_aux": at_aux[k],
            });
            if let Some(l) = lambda(model.omega_rad_s[k]) {
                v["frequency_parameter"] = json!(l);
            }
            v
        })
        .collect();
    let rb = &model.rigid;
    let rb_source = if spec.discrete_rigid_body.is_some() {
        "discrete magnet plate (geometry)"
    } else {
        "smeared layers"
    };
    let smeared = RigidBody::smeared(&spec)?;
    let gaps: Vec<f64> = f.windows(2).map(|w| w[1] / w[0] - 1.0).collect();
    let tol = spec.updating.pair_tolerance;
    let near_pairs: Vec<[usize; 2]> = gaps
        .iter()
        .enumerate()
        .filter(|(_, g)| **g < tol)
        .map(|(i, _)| [i + 1, i + 2])
        .collect();
    let out = json!({
        "plate": if homogeneous { "homogeneous" } else { "magnet plate" },
        "realism": args.realism,
        "modes": modes,
        "rigid_body": {
            "mass_kg": rb.mass_kg,
            "com_g_m": rb.com_g_m,
            "inertia_kg_m2": rb.inertia_kg_m2,
            "source": rb_source,
        },
        // The smeared layers' body = the rigid part of the Ritz mass matrix of the flexible
        // modes (differs from the discrete one by the magnets' overhang, docs/plate.md).
        "ritz_rigid_body": smeared,
        "updating": model.update,
        "relative_gap_after_mode": gaps,
        // Last controlled (4, paper) → first uncontrolled mode, docs/design.md §3.4.
        "gap_mode4_to_mode5": gaps.get(3),
        "near_degenerate_pairs": near_pairs,
        "basis_degree": spec.basis_degree,
    });
    if args.json {
        say!(
            text,
            "{}",
            serde_json::to_string_pretty(&out).map_err(|e| e.to_string())?
        );
    } else {
        say!(
            text,
            "{} plate, {} flexible modes (Ritz, Legendre degree {}):",
            if homogeneous { "homogeneous" } else { "magnet" },
            model.n_flexible(),
            spec.basis_degree
        );
        say!(
            text,
            "{:>5} {:>12} {:>9} {:>12} {:>10} {:>16}{}",
            "mode",
            "f [Hz]",
            "zeta",
            "model [Hz]",
            "m_eff [kg]",
            "at (x, y) [mm]",
            if homogeneous { "     lambda" } else { "" }
        );
        for (k, fk) in f.iter().enumerate() {
            let (m_eff, at) = effective_mass(&model, k);
            let l = lambda(model.omega_rad_s[k])
                .map(|l| format!(" {l:>10.4}"))
                .unwrap_or_default();
            say!(
                text,
                "{:>5} {:>12.2} {:>9.4} {:>12.2} {:>10.3} {:>7.1}, {:>6.1}{l}",
                k + 1,
                fk,
                model.zeta[k],
                model.model_omega_rad_s[k] / two_pi,
                m_eff,
                1e3 * at[0],
                1e3 * at[1]
            );
        }
        say!(
            text,
            "rigid body ({rb_source}): m = {:.4} kg, centre of mass (frame G) = ({:.2}, {:.2}, {:.2}) mm",
            rb.mass_kg,
            1e3 * rb.com_g_m[0],
            1e3 * rb.com_g_m[1],
            1e3 * rb.com_g_m[2]
        );
        let i = rb.inertia_kg_m2;
        say!(
            text,
            "            I = [{:.5} {:.5} {:.5}; {:.5} {:.5} {:.5}; {:.5} {:.5} {:.5}] kg m^2",
            i[0][0],
            i[0][1],
            i[0][2],
            i[1][0],
            i[1][1],
            i[1][2],
            i[2][0],
            i[2][1],
            i[2][2]
        );
        let si = smeared.inertia_kg_m2;
        say!(
            text,
            "smeared layers (Ritz rigid part): m = {:.4} kg, I diag = ({:.5}, {:.5}, {:.5}) kg m^2",
            smeared.mass_kg,
            si[0][0],
            si[1][1],
            si[2][2]
        );
        if let Some(u) = &model.update {
            say!(
                text,
                "updating: global stiffness factor {:.4}; per-mode factors {:?}",
                u.stiffness_factor,
                u.per_mode_factor
                    .iter()
                    .map(|x| (x * 1e4).round() / 1e4)
                    .collect::<Vec<_>>()
            );
        }
        if gaps.len() >= 4 {
            say!(text, "gap mode 4 -> mode 5: {:.3} %", 100.0 * gaps[3]);
        }
        for p in &near_pairs {
            say!(text,
                "warning: modes {} and {} are a near-degenerate pair (gap < {:.1} %): do not control one without the other",
                p[0],
                p[1],
                100.0 * tol
            );
        }
    }
    if let Some(png) = &args.shapes {
        draw_shapes(&model, png)?;
        if !args.json {
            say!(text, "mode shapes written to {}", png.display());
        }
    }
    use std::io::Write as _;
    match std::io::stdout().lock().write_all(text.as_bytes()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(format!("writing the output: {e}"))
        }
        _ => Ok(()),
    }
}

/// The Python interpreter with matplotlib: $DLPM_PYTHON, else ./.venv/bin/python, else the
/// repository's .venv (known at build time), else python3 on the PATH.
fn python() -> PathBuf {
    if let Some(p) = std::env::var_os("DLPM_PYTHON") {
        return PathBuf::from(p);
    }
    let candidates = [
        PathBuf::from(".venv/bin/python"),
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../.venv/bin/python"),
    ];
    candidates
        .into_iter()
        .find(|p| p.exists())
        .unwrap_or_else(|| PathBuf::from("python3"))
}

fn draw_shapes(model: &PlateModel, png: &Path) -> Result<(), String> {
    let n = 61;
    let count = model.n_flexible().min(4);
    let f = model.frequencies_hz();
    let shapes: Vec<serde_json::Value> = (0..count)
        .map(|k| {
            let (xs, ys, w) = model.top_surface_grid(k, n, n);
            json!({"index": k + 1, "frequency_hz": f[k], "x_m": xs, "y_m": ys, "w": w})
        })
        .collect();
    let layout = dlpm::metrology::sensors::SensorLayout::default();
    let data = json!({
        "shapes": shapes,
        "aux_x_m": layout.aux_x_m,
        "aux_y_m": layout.aux_y_m,
        "title": "z deflection of the top surface (mass-normalised, scaled to max |w| = 1)",
    });
    let dir = std::env::temp_dir().join(format!("dlpm-modes-{}", std::process::id()));
    std::fs::create_dir_all(&dir)
        .map_err(|e| format!("--shapes: cannot create {}: {e}", dir.display()))?;
    let script = dir.join("plot_mode_shapes.py");
    let input = dir.join("shapes.json");
    std::fs::write(&script, PLOT_SCRIPT).map_err(|e| format!("--shapes: {e}"))?;
    std::fs::write(&input, data.to_string()).map_err(|e| format!("--shapes: {e}"))?;
    let py = python();
    let status = std::process::Command::new(&py)
        .arg(&script)
        .arg(&input)
        .arg(png)
        .output()
        .map_err(|e| {
            format!(
                "--shapes: cannot run {} ({e}); set DLPM_PYTHON to a Python with matplotlib",
                py.display()
            )
        });
    let _ = std::fs::remove_dir_all(&dir);
    let out = status?;
    if !out.status.success() {
        return Err(format!(
            "--shapes: {} {} failed: {}",
            py.display(),
            "plot_mode_shapes.py",
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    Ok(())
}
