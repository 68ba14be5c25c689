//! Model updating to the measured frequencies of Table I: the settings ([`Updating`]), what was
//! done ([`UpdateReport`]) and the frequency update itself.

use serde::{Deserialize, Serialize};

/// Model updating to measured frequencies (Table I).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Updating {
    pub enabled: bool,
    /// Measured flexible frequencies, ascending, Hz (Table I: 226.5, 546.5, 698.5, 1050).
    pub target_frequencies_hz: Vec<f64>,
    /// Neighbouring model modes closer than this relative gap are a near-degenerate pair and
    /// get one common correction factor, so the update never splits (or merges) a pair.
    pub pair_tolerance: f64,
}

impl Default for Updating {
    fn default() -> Self {
        Updating {
            enabled: true,
            target_frequencies_hz: vec![226.5, 546.5, 698.5, 1050.0],
            pair_tolerance: 0.01,
        }
    }
}

/// What the updating did (reported by `dlpm modes`).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct UpdateReport {
    /// Global stiffness factor s (frequencies × √s) fitted to the targets.
    pub stiffness_factor: f64,
    /// Nominal model frequencies before updating, Hz.
    pub nominal_model_hz: Vec<f64>,
    /// Per-mode factor applied after the global one (modes beyond the targets: the last one's).
    pub per_mode_factor: Vec<f64>,
}

impl Updating {
    /// The updated ω_k (rad/s) of a model whose own frequencies are `model_omega` (rad/s, n_f
    /// of them), with the factors computed on the nominal plate's `nominal_omega`: one global
    /// stiffness factor fitted in the least-squares sense to the logarithms of the targets, then
    /// the residual of each measured mode, modes beyond the targets taking the last one's.
    /// Computing the factors on the nominal plate and applying them to a perturbed one keeps the
    /// perturbation's frequency shifts.
    pub fn update(&self, nominal_omega: &[f64], model_omega: &[f64]) -> (Vec<f64>, UpdateReport) {
        let nf = model_omega.len();
        let targets: Vec<f64> = self
            .target_frequencies_hz
            .iter()
            .map(|f| 2.0 * std::f64::consts::PI * f)
            .collect();
        let nt = targets.len();
        let mean_log: f64 = targets
            .iter()
            .zip(nominal_omega)
            .map(|(t, m)| (t / m).ln())
            .sum::<f64>()
            / nt as f64;
        let freq_scale = mean_log.exp();
        let mut per_mode: Vec<f64> = (0..nf)
            .map(|k| {
                let j = k.min(nt - 1);
                targets[j] / (freq_scale * nominal_omega[j])
            })
            .collect();
        // Near-degenerate clusters share one factor (geometric mean over their measured
        // members), so a pair keeps the model's spacing.
        let tol = self.pair_tolerance;
        let mut start = 0;
        while start < nf {
            let mut end = start + 1;
            while end < nf && nominal_omega[end] / nominal_omega[end - 1] - 1.0 < tol {
                end += 1;
            }
            let measured: Vec<f64> = (start..end.min(nt)).map(|k| per_mode[k].ln()).collect();
            let common = if measured.is_empty() {
                per_mode[start]
            } else {
                (measured.iter().sum::<f64>() / measured.len() as f64).exp()
            };
            for f in &mut per_mode[start..end] {
                *f = common;
            }
            start = end;
        }
        let omega: Vec<f64> = (0..nf)
            .map(|k| model_omega[k] * freq_scale * per_mode[k])
            .collect();
        let rep = UpdateReport {
            stiffness_factor: freq_scale * freq_scale,
            nominal_model_hz: nominal_omega
                .iter()
                .map(|w| w / (2.0 * std::f64::consts::PI))
                .collect(),
            per_mode_factor: per_mode,
        };
        (omega, rep)
    }
}
