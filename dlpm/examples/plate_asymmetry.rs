//! The plate asymmetry options measured for the reference design (docs/plate.md, "Breaking the
//! diagonal symmetry"): for each candidate change of the side mirrors, the updated frequencies
//! of modes 1–9, the gap between modes 4 and 5, the closest pair among modes 1–6, and the MAC of
//! modes 1–5 between the nominal plate and the realism plate (corner mass and modulus factor of
//! docs/design.md §3.7), on the z deflection of the top surface.
//!
//! The reference plate is the square one extended by 25 mm along y.
//!
//! `cargo run --release -p dlpm --example plate_asymmetry`
use dlpm::geometry::{Geometry, HalbachDesign};
use dlpm::mechanics::plate::{PlateModel, PlateSpec};
use dlpm::plant::Realism;

/// The reference geometry with the plate extended by `extra_y_m` along y (0: square).
fn with_extra_y(extra_y_m: f64) -> Geometry {
    let mut d = HalbachDesign::reference();
    d.plate_extra_y_m = extra_y_m;
    Geometry {
        plate: d.build(),
        ..Geometry::reference()
    }
}

/// The square plate with its y side mirror changed: thickness and height (m); `None` keeps.
fn with_y_mirror(thickness_m: Option<f64>, height_m: Option<f64>) -> Geometry {
    let mut g = with_extra_y(0.0);
    let side = g.plate.design.plate_side_m;
    let m = &mut g.plate.side_mirrors[1];
    assert_eq!(m.name, "side_mirror_y");
    if let Some(t) = thickness_m {
        m.size_m[1] = t;
        m.center_m[1] = 0.5 * side + 0.5 * t;
    }
    if let Some(h) = height_m {
        m.size_m[2] = h;
        m.center_m[2] = 0.5 * h;
    }
    g
}

/// The square plate with its y side mirror shortened to `length_m`, centred on its face.
fn with_short_y_mirror(length_m: f64) -> Geometry {
    let mut g = with_extra_y(0.0);
    g.plate.side_mirrors[1].size_m[0] = length_m;
    g
}

fn main() -> Result<(), String> {
    let realism = Realism::typical();
    let mut cases: Vec<(String, Geometry)> = vec![("square".into(), with_extra_y(0.0))];
    for t in [0.004, 0.006, 0.008, 0.012, 0.014, 0.016, 0.020] {
        cases.push((
            format!("y mirror {:.0} mm thick", t * 1e3),
            with_y_mirror(Some(t), None),
        ));
    }
    for h in [0.012, 0.015, 0.021, 0.024] {
        cases.push((
            format!("y mirror {:.0} mm high", h * 1e3),
            with_y_mirror(None, Some(h)),
        ));
    }
    for l in [0.25, 0.20, 0.15, 0.10] {
        cases.push((
            format!("y mirror {:.0} mm long", l * 1e3),
            with_short_y_mirror(l),
        ));
    }
    for e in [
        0.010, 0.020, 0.022, 0.024, 0.025, 0.026, 0.028, 0.030, 0.040,
    ] {
        cases.push((
            format!("plate {:.0} mm longer in y", e * 1e3),
            with_extra_y(e),
        ));
    }
    println!(
        "{:<24} {:>62}  {:>6} {:>9}  MAC 1..5 (nominal vs realism), worst off-diagonal",
        "case", "f1..f9 [Hz]", "gap45", "min 1-6"
    );
    for (name, g) in cases {
        let spec = PlateSpec::from_geometry(&g)?;
        let nominal = PlateModel::new(&spec)?;
        let mut rs = spec.clone();
        rs.modulus_factor = realism.modulus_factor;
        rs.corner_mass_kg = realism.corner_mass_kg;
        let real = PlateModel::new(&rs)?;
        let f = nominal.frequencies_hz();
        let gap45 = f[4] / f[3] - 1.0;
        let min16 = (1..6)
            .map(|k| f[k] / f[k - 1] - 1.0)
            .fold(f64::MAX, f64::min);
        let mac = nominal.mac_matrix(&real, 6);
        let diag: Vec<String> = (0..5).map(|k| format!("{:.4}", mac[k][k])).collect();
        let off = (0..6)
            .flat_map(|k| (0..6).filter(move |l| *l != k).map(move |l| (k, l)))
            .map(|(k, l)| mac[k][l])
            .fold(0.0, f64::max);
        let fs: Vec<String> = f.iter().map(|v| format!("{v:.1}")).collect();
        println!(
            "{name:<24} {:>62}  {:>5.2}% {:>8.2}%  {}  {off:.3}",
            fs.join(" "),
            100.0 * gap45,
            100.0 * min16,
            diag.join(" ")
        );
    }
    Ok(())
}
