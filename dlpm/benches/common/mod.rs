//! What the plant benches share: the plate hovering at its initial pose.

use dlpm::em::force::minimum_norm_currents;
use dlpm::geometry::{Geometry, Pose};
use dlpm::plant::{Plant, N_AMPLIFIERS};
use nalgebra::DMatrix;

/// The plant at its initial pose: q_r (m, rad), the switching there (`sel`, 1..4 per
/// amplifier), Γ(q) of the 40 selected coils (n_out per amplifier, per A) and the
/// minimum-norm currents that carry the plate's weight (A). Each bench reads what it needs.
#[allow(dead_code)]
pub struct Hover {
    pub q0: [f64; 6],
    pub sel: Vec<i32>,
    pub gamma: Vec<f64>,
    pub i_lev: Vec<f64>,
}

pub fn hover(plant: &Plant, g: &Geometry) -> Hover {
    let q0 = plant.state().plate.q_r;
    let sel: Vec<i32> = g
        .coils
        .selection(&Pose::from_array(q0))
        .iter()
        .map(|s| *s as i32)
        .collect();
    let n = plant.actuation().n_out();
    let mut gamma = vec![0.0; n * N_AMPLIFIERS];
    plant
        .actuation()
        .gamma(plant.tables(), &q0, &sel, &mut gamma)
        .expect("gamma");
    let mr = DMatrix::from_fn(6, N_AMPLIFIERS, |r, k| gamma[k * n + r]);
    let weight = plant.plate().rigid.mass_kg * 9.80665;
    let i_lev = minimum_norm_currents(&mr, &[0.0, 0.0, weight, 0.0, 0.0, 0.0]).expect("currents");
    Hover {
        q0,
        sel,
        gamma,
        i_lev,
    }
}
