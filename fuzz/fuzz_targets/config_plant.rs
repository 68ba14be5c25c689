//! Fuzz target: `dlpm::config::apply_text` (JSON and TOML) over `PlantConfig::default()`, then
//! the cheap checks of what it returns. Errors are fine, panics are not.
#![no_main]

use dlpm::config::apply_text;
use dlpm::geometry::Geometry;
use dlpm::mechanics::plate::PlateSpec;
use dlpm::plant::PlantConfig;
use std::sync::OnceLock;

fn base() -> &'static (PlantConfig, Option<PlateSpec>) {
    static B: OnceLock<(PlantConfig, Option<PlateSpec>)> = OnceLock::new();
    B.get_or_init(|| {
        (
            PlantConfig::default(),
            PlateSpec::from_geometry(&Geometry::reference()).ok(),
        )
    })
}

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let (default, spec) = base();
    let text = String::from_utf8_lossy(data);
    for is_toml in [false, true] {
        let Ok(c) = apply_text(default, &text, is_toml) else {
            continue;
        };
        // What was accepted survives its own serialisation: writing the effective config
        // and reading it back gives it again (no NaN/∞ can get in: JSON has none, and TOML's
        // become null on the way through serde_json).
        let json = serde_json::to_string(&c).expect("a PlantConfig serialises");
        let again = apply_text(default, &json, false)
            .unwrap_or_else(|e| panic!("the effective config {json} is refused: {e}"));
        assert_eq!(again, c, "config round trip");
        // The plate part of Plant::new's validation (cheap: no eigenproblem, no tables).
        if let Some(spec) = spec {
            let mut s = spec.clone();
            s.damping_ratio = c.damping_ratio;
            s.modulus_factor = c.realism.modulus_factor;
            s.corner_mass_kg = c.realism.corner_mass_kg;
            if let Some(p) = c.realism.corner_mass_position_g_m {
                s.corner_mass_position_g_m = p;
            }
            let _ = s.validate();
        }
    }
});
