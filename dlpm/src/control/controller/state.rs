//! What the controller keeps between samples ([`ControllerState`], serialisable: the FMU's
//! state) and what one sample writes ([`ControllerOutputs`]).

use super::*;
use crate::control::commutation::SolveStatus;
use crate::control::feedback::Feedback;
use crate::metrology::estimation::MAX_EST_MODES;
use serde::{Deserialize, Serialize};

/// Everything that evolves from sample to sample (what get/set FMU state saves): the feedback
/// filters (integrators, lead and low-pass states; the struct carries its coefficients, which
/// the parameters fix), the estimator's warm start (metrology frame), whether the rank failure
/// was reported, and the sample count. The solver's power-iteration vectors are not in it: they
/// change only its σ estimates, not the currents (docs/controller.md §7).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ControllerState {
    pub feedback: Feedback,
    pub warm_start: Option<[f64; 6]>,
    pub rank_warned: bool,
    pub samples: u64,
    /// The selection the last sample sent (quadrant per amplifier; empty before the first
    /// sample): what the switching hysteresis holds on to.
    #[serde(default)]
    pub sel: Vec<i32>,
    /// q̂_f of the last sample (for the modal damping's difference); None before the first.
    #[serde(default)]
    pub qf_last: Option<[f64; MAX_EST_MODES]>,
    /// The low-passed offset reading (`offset_meas`, `offset_filter_s`), [d_x d_y d_z χ ψ γ] m
    /// and rad; None before the first sample, which starts the filter at its reading.
    #[serde(default)]
    pub offset_filtered: Option<[f64; 6]>,
}

/// One sample's outputs; sized once by [`ControllerOutputs::new`], overwritten by every step.
#[derive(Clone, Debug, PartialEq)]
pub struct ControllerOutputs {
    /// Amplifier currents i (A), amplifier k + 1 at index k; the disturbance amplifier carries
    /// i_d.
    pub i: Vec<f64>,
    /// Quadrant 1..4 of the coil copy each amplifier drives (the FMU's `sel`).
    pub sel: Vec<i32>,
    /// q̂_r in the stator frame, [m m m rad rad rad].
    pub qhat: [f64; 6],
    /// q̂_f of modes 1..nf_est (√kg·m), zero beyond.
    pub qfhat: [f64; MAX_EST_MODES],
    /// Reference pose r(t_k).
    pub r: [f64; 6],
    /// Wrench demand Ŵ (feedback + feedforward + gravity + learned), N and N·m, before (13).
    pub what: [f64; 6],
    /// Its feedback part u_fb = C(z)(r − q̂), N and N·m (what the ILC update needs).
    pub w_feedback: [f64; 6],
    /// Its learned part (`learned_ff` at this sample; zero without one), N and N·m.
    pub w_learned: [f64; 6],
    /// Modal-force demand F̂_f of all n_f modes (zero: the S_f modes are demanded zero, the
    /// others carry no demand), before (13).
    pub ffhat: Vec<f64>,
    /// Γ̂(q̂_r) i over all amplifiers (disturbance included): the wrench and every modal force
    /// the nominal model predicts for these currents.
    pub w_pred: [f64; 6],
    pub ff_pred: Vec<f64>,
    /// i_d of this sample (A).
    pub i_dist: f64,
    /// The commutation solve.
    pub status: SolveStatus,
    /// True on the first sample whose solve failed the rank condition (11) since
    /// (re-)initialisation: the caller reports it once (see [`Controller::rank_warning`]).
    pub rank_warning_due: bool,
}

impl ControllerOutputs {
    pub fn new(c: &Controller) -> Self {
        let (n_c, n_f) = (c.n_amplifiers(), c.n_flexible());
        ControllerOutputs {
            i: vec![0.0; n_c],
            sel: vec![1; n_c],
            qhat: [0.0; 6],
            qfhat: [0.0; MAX_EST_MODES],
            r: [0.0; 6],
            what: [0.0; 6],
            w_feedback: [0.0; 6],
            w_learned: [0.0; 6],
            ffhat: vec![0.0; n_f],
            w_pred: [0.0; 6],
            ff_pred: vec![0.0; n_f],
            i_dist: 0.0,
            status: SolveStatus {
                rank_deficient: false,
                sigma_min: f64::NAN,
                sigma_max: f64::NAN,
                rank: 0,
            },
            rank_warning_due: false,
        }
    }
}
