//! `dlpm controller`: prints the per-DOF loop design of `feedback` (DESIGN.md §4, issue 6
//! item 7) so that any tool can check it: the plant gain used, the continuous controller
//! (descending powers of s) and the discrete second-order sections at T_s.

use crate::feedback::{ControllerSpec, DofDesign};
use serde_json::json;

/// Arguments of `dlpm controller`.
#[derive(clap::Args, Debug, Clone)]
pub struct ControllerArgs {
    /// Print JSON: {"Ts", "dofs": [{"name", "inertia", "num", "den", "sos", kp, ki, kd, …}]}.
    #[arg(long)]
    pub json: bool,
    /// Target crossover frequency f_c (Hz).
    #[arg(long, default_value_t = 9.5)]
    pub bandwidth: f64,
    /// Plate mass (kg); default: the ControllerSpec estimate (8.81 kg) until the geometry
    /// module provides the computed value.
    #[arg(long)]
    pub mass: Option<f64>,
    /// Principal inertia about the centre of mass, IXX,IYY,IZZ (kg·m²); default: the
    /// ControllerSpec estimate (0.0806,0.0806,0.1607).
    #[arg(long, value_delimiter = ',', num_args = 1)]
    pub inertia: Option<Vec<f64>>,
    /// Controller sample time (s).
    #[arg(long, default_value_t = crate::feedback::TS_S)]
    pub ts: f64,
}

impl ControllerArgs {
    /// The design inputs: defaults of [`ControllerSpec`] overridden by the arguments.
    pub fn spec(&self) -> Result<ControllerSpec, String> {
        let mut spec = ControllerSpec {
            ts_s: self.ts,
            bandwidth_hz: self.bandwidth,
            ..ControllerSpec::default()
        };
        if let Some(m) = self.mass {
            spec.mass_kg = m;
        }
        if let Some(i) = &self.inertia {
            let arr: [f64; 3] = i.as_slice().try_into().map_err(|_| {
                format!(
                    "option --inertia: expected three values IXX,IYY,IZZ, got {}",
                    i.len()
                )
            })?;
            spec.inertia_kg_m2 = arr;
        }
        Ok(spec)
    }
}

fn dof_json(d: &DofDesign) -> serde_json::Value {
    json!({
        "name": d.name,
        "inertia": d.inertia,
        "num": d.num,
        "den": d.den,
        "sos": d.sos,
        "kp": d.kp,
        "ki": d.ki,
        "kd": d.kd,
        "gain": d.gain,
        "f_c_hz": d.f_c_hz,
        "f_i_hz": d.f_i_hz,
        "f_z_hz": d.f_z_hz,
        "f_p_hz": d.f_p_hz,
        "f_lp_hz": d.f_lp_hz,
        "zeta_lp": d.zeta_lp,
        "phase_margin_deg": d.phase_margin_deg,
        "phase_margin_discrete_deg": d.phase_margin_discrete_deg,
        "f_c_discrete_hz": d.f_c_discrete_hz,
    })
}

/// Runs `dlpm controller`.
pub fn run(args: &ControllerArgs) -> Result<(), String> {
    let spec = args.spec()?;
    let designs = spec.design()?;
    if args.json {
        let out = json!({
            "Ts": spec.ts_s,
            "bandwidth_hz": spec.bandwidth_hz,
            "plant_source": if args.mass.is_some() && args.inertia.is_some() {
                "command line"
            } else {
                "ControllerSpec default (cuboid estimate) where not given on the command line"
            },
            "dofs": designs.iter().map(dof_json).collect::<Vec<_>>(),
        });
        let text = serde_json::to_string_pretty(&out).map_err(|e| format!("JSON: {e}"))?;
        println!("{text}");
    } else {
        println!(
            "controller: Ts = {} s, crossover {} Hz, PID (f_i, f_z, f_p) + low-pass (f_lp, ζ)",
            spec.ts_s, spec.bandwidth_hz
        );
        println!(
            "{:>3} {:>10} {:>12} {:>12} {:>12} {:>7} {:>7} {:>7} {:>7} {:>9}",
            "dof", "m|I", "kp", "ki", "kd", "f_i", "f_z", "f_p", "f_lp", "PM [deg]"
        );
        for d in &designs {
            println!(
                "{:>3} {:>10.5} {:>12.5e} {:>12.5e} {:>12.5e} {:>7.3} {:>7.3} {:>7.3} {:>7.2} {:>9.2}",
                d.name, d.inertia, d.kp, d.ki, d.kd, d.f_i_hz, d.f_z_hz, d.f_p_hz, d.f_lp_hz,
                d.phase_margin_deg
            );
        }
    }
    Ok(())
}
