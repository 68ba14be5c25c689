//! `dlpm controller`: prints the per-DOF loop design of `feedback` (docs/design.md §4) so that any tool can check it: the plant gain used, the continuous controller
//! (descending powers of s) and the discrete second-order sections at T_s.

use dlpm::control::feedback::{ControllerSpec, DofDesign};
use serde_json::json;

/// Arguments of `dlpm controller`.
#[derive(clap::Args, Debug, Clone)]
pub struct ControllerArgs {
    /// Print JSON: {"Ts", "dofs": [{"name", "inertia", "num", "den", "sos", kp, ki, kd, …}]}.
    #[arg(long)]
    pub json: bool,
    /// Target crossover frequency f_c (Hz).
    #[arg(long, default_value_t = 9.5, allow_negative_numbers = true)]
    pub bandwidth: f64,
    /// Plate mass (kg); default: computed by the geometry from volumes and densities.
    #[arg(long, allow_negative_numbers = true)]
    pub mass: Option<f64>,
    /// Principal inertia about the centre of mass, IXX,IYY,IZZ (kg·m²); default: computed by
    /// the geometry.
    #[arg(
        long,
        value_delimiter = ',',
        num_args = 1,
        allow_negative_numbers = true
    )]
    pub inertia: Option<Vec<f64>>,
    /// Controller sample time (s).
    #[arg(long, default_value_t = dlpm::control::feedback::TS_S, allow_negative_numbers = true)]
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

/// The JSON document of `dlpm controller --json` for these arguments.
pub fn design_json(args: &ControllerArgs) -> Result<serde_json::Value, String> {
    let spec = args.spec()?;
    let designs = spec.design()?;
    Ok(json!({
        "Ts": spec.ts_s,
        "bandwidth_hz": spec.bandwidth_hz,
        "plant_source": if args.mass.is_some() && args.inertia.is_some() {
            "command line"
        } else {
            "ControllerSpec default (cuboid estimate) where not given on the command line"
        },
        "dofs": designs.iter().map(dof_json).collect::<Vec<_>>(),
    }))
}

/// Runs `dlpm controller`.
pub fn run(args: &ControllerArgs) -> Result<(), String> {
    let spec = args.spec()?;
    let designs = spec.design()?;
    if args.json {
        let out = design_json(args)?;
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

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Wrap {
        #[command(flatten)]
        args: ControllerArgs,
    }

    fn parse(argv: &[&str]) -> ControllerArgs {
        Wrap::try_parse_from(std::iter::once("controller").chain(argv.iter().copied()))
            .unwrap()
            .args
    }

    #[test]
    fn json_has_the_documented_schema_for_each_dof() {
        let v = design_json(&parse(&["--json", "--bandwidth", "12"])).unwrap();
        assert_eq!(v["Ts"], 1e-4);
        let dofs = v["dofs"].as_array().unwrap();
        assert_eq!(dofs.len(), 6);
        for (d, name) in dofs.iter().zip(dlpm::control::feedback::DOF_NAMES) {
            assert_eq!(d["name"], name);
            assert!(d["inertia"].as_f64().unwrap() > 0.0);
            assert_eq!(d["num"].as_array().unwrap().len(), 3);
            assert_eq!(d["den"].as_array().unwrap().len(), 5);
            let sos = d["sos"].as_array().unwrap();
            assert_eq!(sos.len(), 2);
            assert!(sos.iter().all(|r| r.as_array().unwrap().len() == 6));
            assert_eq!(d["f_c_hz"], 12.0);
            for key in ["kp", "ki", "kd", "f_i_hz", "f_z_hz", "f_p_hz", "f_lp_hz"] {
                assert!(d[key].as_f64().unwrap() > 0.0, "{key}");
            }
        }
    }

    #[test]
    fn mass_and_inertia_options_set_the_plant_gains() {
        let v = design_json(&parse(&["--mass", "5", "--inertia", "0.1,0.2,0.3"])).unwrap();
        let g: Vec<f64> = v["dofs"]
            .as_array()
            .unwrap()
            .iter()
            .map(|d| d["inertia"].as_f64().unwrap())
            .collect();
        assert_eq!(g, [5.0, 5.0, 5.0, 0.1, 0.2, 0.3]);
        assert_eq!(v["plant_source"], "command line");
    }

    #[test]
    fn bad_options_are_errors_naming_them() {
        let e = design_json(&parse(&["--inertia", "0.1,0.2"])).unwrap_err();
        assert!(e.contains("--inertia") && e.contains("got 2"), "{e}");
        let e = design_json(&parse(&["--mass", "-3"])).unwrap_err();
        assert!(e.contains("-3"), "{e}");
        let e = design_json(&parse(&["--bandwidth", "0"])).unwrap_err();
        assert!(e.contains("bandwidth_hz"), "{e}");
    }
}
