//! The controller's sample (docs/design.md §4; paper Section III and IV-A, Figs. 3 and 5): one
//! call of [`Controller::step`] per T_s turns the nine interferometer readings into the 40
//! amplifier currents and the coil selection.
//!
//! Per sample t_k = k·T_s, from y(t_k):
//! 1. estimation q̂_r (geometric least squares, `estimation`, warm-started from the last
//!    sample), mapped into the stator frame with the *assumed* metrology offset;
//! 2. reference r(t_k): the set-point (x_ref, y_ref, z_ref, 0, 0, 0) plus the fourth-order move
//!    along x (`trajectory::Move`);
//! 3. wrench demand Ŵ = C(z)(r − q̂_r) + m·r̈(t_k + lead) + m·g e_z (`feedback`), plus the
//!    learned feedforward f(t_k − t_move) if the config has one (`learning`, ILC);
//! 4. modal-force demand F̂_f = 0 for the S_f-selected modes (the paper's "modal forces zero");
//!    with `ff_oa`, the overactuation feedforward (13): [Ŵ; F̂_f] −= Γ̂_d(q̂_r)·i_d;
//! 5. switching: per amplifier the coil copy nearest the plate (`CoilArray::active_coils`'
//!    rule, evaluated here without allocation), `sel`;
//! 6. Γ̂(q̂_T^c, sel) from the NOMINAL coupling tables (`actuation::Actuation::gamma`); 5 and 6
//!    at the commutation pose q̂_T^c: q̂_r through the measured metrology offset (the input
//!    `offset_meas`, low-passed by `offset_filter_s`; zero when not connected) into the stator
//!    frame, advanced by the reference's motion over the feedforward lead (`predict_pose`),
//!    where the plate is while the currents act;
//! 7. commutation: rigid-body (5)–(6) on M̂^r, or overactuated (10)–(12) on
//!    Γ̂_ext = [M̂^r; S_f Φ̂_f^{I⊤} M̂^M] with the first `nf_ctrl` modal rows, minimum-norm, the
//!    disturbance amplifier taken out (`commutation`);
//! 8. disturbance: i[dist_coil] = i_d = dist_amp·sin(2π·dist_freq·t_k).
//!
//! Timing. The outputs of the sample at t_k are computed from y(t_k). Through a master they
//! become visible at the next communication point t_{k+1} and act on the plant during
//! [t_{k+1}, t_{k+2}): the one-sample computational delay of a real controller, which the
//! feedforward's lead of 1.5 samples (`feedback::FEEDFORWARD_LEAD_SAMPLES`) compensates.
//!
//! Units: SI (m, rad, N, N·m, A, s, Hz); modal forces in N/√kg per mass-normalised mode.

mod config;
mod model;
mod sample;
mod state;

pub use config::*;
pub use model::*;
pub use sample::*;
pub use state::*;

#[cfg(test)]
mod tests;
