//! Exact zero-order-hold propagation of the plate's state over any step h (paper eq. (3),
//! docs/design.md §3.4: inputs are held between communication points).
//!
//! Rigid body: q̈_r = a (constant over the step, from `RigidBody::accelerations`), so
//! q_r(h) = q_r + h·q̇_r + h²/2·a, q̇_r(h) = q̇_r + h·a, exactly.
//!
//! Flexible mode k (mass-normalised, eq. (3)): q̈ + 2ζω q̇ + ω² q = F_f (constant), whose exact
//! step is x(h) = Φ(h)·x + Γ(h)·F_f with Φ = e^{Ah}, A = [[0, 1], [−ω², −2ζω]] and
//! Γ = ∫₀ʰ e^{As} ds·[0, 1]ᵀ. Closed form with σ = ζω:
//! Φ = e^{−σh}·[C·I + S·(A + σI)], C = cos(ω_d h), S = sin(ω_d h)/ω_d (ζ < 1),
//! C = cosh(γh), S = sinh(γh)/γ (ζ > 1), C = 1, S = h (ζ = 1), and Γ = [(1 − Φ₁₁)/ω², Φ₁₂].
//! Where cancellation would cost accuracy (ω h and σ h small, ω_d or γ → 0, strongly
//! overdamped 1 − Φ₁₁) the same quantities come from a Taylor series of the augmented
//! exponential or from expm1-based forms, so every regime is accurate to rounding.

use crate::mechanics::rigid_body::RigidBody;
use serde::{Deserialize, Serialize};

/// Exact ZOH step of one mode: x⁺ = Φ x + Γ f, x = [q, q̇].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModeStep {
    /// Φ(h) = e^{Ah}.
    pub phi: [[f64; 2]; 2],
    /// Γ(h) per unit modal force.
    pub gamma: [f64; 2],
}

impl ModeStep {
    /// Applies the step to (q, q̇) with modal force f held.
    #[inline]
    pub fn apply(&self, q: &mut f64, qd: &mut f64, f: f64) {
        let (a, b) = (*q, *qd);
        *q = self.phi[0][0] * a + self.phi[0][1] * b + self.gamma[0] * f;
        *qd = self.phi[1][0] * a + self.phi[1][1] * b + self.gamma[1] * f;
    }
}

/// Taylor series of the augmented exponential: Φ = Σ (Ah)^k/k!, Γ = Σ A^k h^{k+1}/(k+1)!·b.
/// Used only for (ω + 2σ)·h ≤ 0.5, where 30 terms are far below rounding.
fn taylor(omega: f64, sigma: f64, h: f64) -> ModeStep {
    let a = [[0.0, 1.0], [-omega * omega, -2.0 * sigma]];
    let mut term = [[1.0, 0.0], [0.0, 1.0]]; // (Ah)^k / k!
    let mut phi = term;
    // Γ: Σ_k (Ah)^k/(k+1)! · h · b
    let mut gamma = [0.0, h];
    for k in 1..30 {
        let mut next = [[0.0; 2]; 2];
        for r in 0..2 {
            for c in 0..2 {
                next[r][c] = (term[r][0] * a[0][c] + term[r][1] * a[1][c]) * h / k as f64;
            }
        }
        term = next;
        let g = h / (k as f64 + 1.0);
        for r in 0..2 {
            for c in 0..2 {
                phi[r][c] += term[r][c];
            }
            gamma[r] += term[r][1] * g;
        }
        let size = term[0][0].abs() + term[0][1].abs() * omega.max(1.0) + term[1][1].abs();
        if size < 1e-18 {
            break;
        }
    }
    ModeStep { phi, gamma }
}

/// Exact ZOH step of a mode of natural frequency ω (rad/s, ≥ 0) and damping ratio ζ (≥ 0) over
/// h (s, ≥ 0). ω = 0 is a free mass (double integrator).
pub fn mode_step(omega: f64, zeta: f64, h: f64) -> Result<ModeStep, String> {
    if !(omega >= 0.0 && omega.is_finite()) {
        return Err(format!("mode_step: expected omega >= 0 rad/s, got {omega}"));
    }
    if !(zeta >= 0.0 && zeta.is_finite()) {
        return Err(format!("mode_step: expected zeta >= 0, got {zeta}"));
    }
    if !(h >= 0.0 && h.is_finite()) {
        return Err(format!("mode_step: expected step h >= 0 s, got {h}"));
    }
    if omega == 0.0 {
        return Ok(ModeStep {
            phi: [[1.0, h], [0.0, 1.0]],
            gamma: [0.5 * h * h, h],
        });
    }
    let sigma = zeta * omega;
    if (omega + 2.0 * sigma) * h <= 0.5 {
        return Ok(taylor(omega, sigma, h));
    }
    let w2 = omega * omega;
    // e^{−σh}·C and e^{−σh}·S, and 1 − Φ₁₁ where it needs care.
    let (ec, es, one_minus_phi11);
    if zeta < 1.0 {
        let wd = omega * ((1.0 - zeta) * (1.0 + zeta)).sqrt();
        let x = wd * h;
        let e = (-sigma * h).exp();
        let s = if x < 1e-6 {
            h * (1.0 - x * x / 6.0)
        } else {
            x.sin() / wd
        };
        ec = e * x.cos();
        es = e * s;
        one_minus_phi11 = 1.0 - (ec + sigma * es);
    } else {
        let g = omega * ((zeta - 1.0) * (zeta + 1.0)).sqrt();
        let lam1 = w2 / (sigma + g); // σ − γ without cancellation
        let lam2 = sigma + g;
        let e1 = (-lam1 * h).exp();
        let e2 = (-lam2 * h).exp();
        ec = 0.5 * (e1 + e2);
        // e^{−σh} sinh(γh)/γ = e^{−λ1 h}·(1 − e^{−2γh})/(2γ)
        es = if g * h < 1e-12 {
            e1 * h
        } else {
            e1 * (-(-2.0 * g * h).exp_m1()) / (2.0 * g)
        };
        one_minus_phi11 = if zeta > 1.5 {
            let r = sigma / g;
            0.5 * ((1.0 + r) * (-(-lam1 * h).exp_m1()) + (1.0 - r) * (-(-lam2 * h).exp_m1()))
        } else {
            1.0 - (ec + sigma * es)
        };
    }
    Ok(ModeStep {
        phi: [[ec + sigma * es, es], [-w2 * es, ec - sigma * es]],
        gamma: [one_minus_phi11 / w2, es],
    })
}

/// Rigid-body and modal state of the plate: q_r = [x y z χ ψ ζ] (m, rad, eq. (4)), q_f (modal
/// coordinates of the mass-normalised modes), and their rates.
#[derive(Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PlateState {
    pub q_r: [f64; 6],
    pub qd_r: [f64; 6],
    pub q_f: Vec<f64>,
    pub qd_f: Vec<f64>,
}

// By hand for `clone_from`, which reuses the modal vectors: the plant copies its state into a
// scratch state every step (so that an error leaves the state untouched) without allocating.
impl Clone for PlateState {
    fn clone(&self) -> Self {
        PlateState {
            q_r: self.q_r,
            qd_r: self.qd_r,
            q_f: self.q_f.clone(),
            qd_f: self.qd_f.clone(),
        }
    }

    fn clone_from(&mut self, source: &Self) {
        self.q_r = source.q_r;
        self.qd_r = source.qd_r;
        self.q_f.clone_from(&source.q_f);
        self.qd_f.clone_from(&source.qd_f);
    }
}

impl PlateState {
    /// At rest at pose q_r, undeformed, with n_f modes.
    pub fn at_rest(q_r: [f64; 6], n_flexible: usize) -> Self {
        PlateState {
            q_r,
            qd_r: [0.0; 6],
            q_f: vec![0.0; n_flexible],
            qd_f: vec![0.0; n_flexible],
        }
    }
}

/// Exact rigid-body step with accelerations a held (m/s², rad/s²).
pub fn rigid_step(q: &mut [f64; 6], qd: &mut [f64; 6], acc: &[f64; 6], h: f64) {
    for k in 0..6 {
        q[k] += h * qd[k] + 0.5 * h * h * acc[k];
        qd[k] += h * acc[k];
    }
}

/// ZOH propagator of the whole plate (rigid body + n_f modes); caches Φ, Γ for the last h so a
/// fixed-step master pays the transcendental functions once.
#[derive(Clone, Debug)]
pub struct Propagator {
    rigid: RigidBody,
    omega: Vec<f64>,
    zeta: Vec<f64>,
    h: f64,
    steps: Vec<ModeStep>,
}

impl Propagator {
    /// From the rigid body and the modal frequencies (rad/s) and damping ratios of (3).
    pub fn new(rigid: RigidBody, omega_rad_s: &[f64], zeta: &[f64]) -> Result<Self, String> {
        if omega_rad_s.len() != zeta.len() {
            return Err(format!(
                "propagator: expected one damping ratio per mode ({}), got {}",
                omega_rad_s.len(),
                zeta.len()
            ));
        }
        let mut p = Propagator {
            rigid,
            omega: omega_rad_s.to_vec(),
            zeta: zeta.to_vec(),
            h: f64::NAN,
            steps: Vec::with_capacity(zeta.len()),
        };
        p.prepare(0.0)?;
        Ok(p)
    }

    fn prepare(&mut self, h: f64) -> Result<(), String> {
        if h == self.h {
            return Ok(());
        }
        self.steps.clear();
        for (w, z) in self.omega.iter().zip(&self.zeta) {
            self.steps.push(mode_step(*w, *z, h)?);
        }
        self.h = h;
        Ok(())
    }

    /// Advances the state by h with the wrench W = [F; τ] (N, N·m, about the centre of mass)
    /// and the modal forces F_f (9) held; gravity included.
    pub fn step(
        &mut self,
        state: &mut PlateState,
        wrench: &[f64; 6],
        modal_force: &[f64],
        h: f64,
    ) -> Result<(), String> {
        let n = self.omega.len();
        if state.q_f.len() != n || state.qd_f.len() != n || modal_force.len() != n {
            return Err(format!(
                "propagator: expected {n} modal coordinates, rates and forces, got {}, {}, {}",
                state.q_f.len(),
                state.qd_f.len(),
                modal_force.len()
            ));
        }
        if wrench.iter().chain(modal_force).any(|v| !v.is_finite()) {
            return Err(format!(
                "propagator: expected finite inputs, got W = {wrench:?}, F_f = {modal_force:?}"
            ));
        }
        self.prepare(h)?;
        let acc = self.rigid.accelerations(wrench)?;
        rigid_step(&mut state.q_r, &mut state.qd_r, &acc, h);
        for (((step, q), qd), f) in self
            .steps
            .iter()
            .zip(&mut state.q_f)
            .zip(&mut state.qd_f)
            .zip(modal_force)
        {
            step.apply(q, qd, *f);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mechanics::plate::PlateSpec;
    use crate::mechanics::rigid_body::GRAVITY_M_PER_S2;

    const W1: f64 = 2.0 * std::f64::consts::PI * 226.5;

    fn run(omega: f64, zeta: f64, h: f64, n: usize, q0: f64, v0: f64, f: f64) -> (f64, f64) {
        let s = mode_step(omega, zeta, h / n as f64).unwrap();
        let (mut q, mut v) = (q0, v0);
        for _ in 0..n {
            s.apply(&mut q, &mut v, f);
        }
        (q, v)
    }

    #[test]
    fn one_step_of_h_equals_two_of_half_h_in_every_damping_regime() {
        let mut worst: f64 = 0.0;
        for &omega in &[W1, 2.0 * std::f64::consts::PI * 2100.0, 1.0] {
            for &zeta in &[
                0.0,
                0.015,
                0.7,
                0.999_999_9,
                1.0,
                1.000_000_1,
                1.3,
                3.0,
                100.0,
            ] {
                for &h in &[1e-7, 1e-4, 3.7e-4, 2.9e-3, 0.05, 2.0] {
                    let (q0, v0, f) = (1e-6, 3e-3, 0.7);
                    let one = run(omega, zeta, h, 1, q0, v0, f);
                    let two = run(omega, zeta, h, 2, q0, v0, f);
                    // Relative to the natural scales of the state (q and q̇/ω).
                    let qs = one.0.abs().max(q0.abs()).max(f / (omega * omega));
                    let vs = one.1.abs().max(v0.abs()).max(qs * omega);
                    let e = ((one.0 - two.0).abs() / qs).max((one.1 - two.1).abs() / vs);
                    assert!(
                        e < 1e-12,
                        "omega {omega} zeta {zeta} h {h}: {one:?} vs {two:?} ({e:e})"
                    );
                    worst = worst.max(e);
                }
            }
        }
        println!("worst relative difference, one step vs two half steps: {worst:.2e}");
    }

    #[test]
    fn step_agrees_with_a_fine_runge_kutta_integration() {
        for &zeta in &[0.015, 1.0, 4.0] {
            let (omega, h, f) = (W1, 3e-3, 2.0);
            let exact = run(omega, zeta, h, 1, 1e-6, -2e-3, f);
            let (mut q, mut v) = (1e-6, -2e-3);
            let n = 20_000;
            let dt = h / n as f64;
            let rhs = |q: f64, v: f64| (v, f - 2.0 * zeta * omega * v - omega * omega * q);
            for _ in 0..n {
                let k1 = rhs(q, v);
                let k2 = rhs(q + 0.5 * dt * k1.0, v + 0.5 * dt * k1.1);
                let k3 = rhs(q + 0.5 * dt * k2.0, v + 0.5 * dt * k2.1);
                let k4 = rhs(q + dt * k3.0, v + dt * k3.1);
                q += dt / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
                v += dt / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
            }
            assert!(
                (q - exact.0).abs() < 1e-10 * exact.0.abs().max(1e-6),
                "zeta {zeta}: q {q} vs {}",
                exact.0
            );
            assert!(
                (v - exact.1).abs() < 1e-10 * exact.1.abs().max(1e-3),
                "zeta {zeta}: v {v} vs {}",
                exact.1
            );
        }
    }

    #[test]
    fn taylor_and_closed_form_agree_at_their_boundary() {
        for &zeta in &[0.015, 1.0, 2.0] {
            let omega = W1;
            let h = 0.5 / (omega * (1.0 + 2.0 * zeta));
            let t = taylor(omega, zeta * omega, h * (1.0 + 1e-9));
            let c = mode_step(omega, zeta, h * (1.0 + 1e-9)).unwrap();
            for r in 0..2 {
                for k in 0..2 {
                    let scale = if r == 1 && k == 0 { omega * omega } else { 1.0 };
                    assert!(
                        (t.phi[r][k] - c.phi[r][k]).abs() < 1e-14 * scale.max(1.0),
                        "zeta {zeta} phi[{r}][{k}]"
                    );
                }
            }
            assert!((t.gamma[0] - c.gamma[0]).abs() < 1e-13 * c.gamma[0]);
            assert!((t.gamma[1] - c.gamma[1]).abs() < 1e-13 * c.gamma[1]);
        }
    }

    #[test]
    fn static_modal_force_gives_the_static_deflection_f_over_omega_squared() {
        let (omega, zeta, f) = (W1, 0.015, 3.0);
        // Held at the static deflection it stays there for any step...
        for &h in &[1e-6, 1e-4, 0.37] {
            let (q, v) = run(omega, zeta, h, 1, f / (omega * omega), 0.0, f);
            assert!(
                (q - f / (omega * omega)).abs() < 1e-14 * q.abs()
                    && v.abs() < 1e-13 * q.abs() * omega
            );
        }
        // ...and from rest it settles there (e^{−ζωt} is 1e-120 after 5 s).
        let (q, v) = run(omega, zeta, 5.0, 1, 0.0, 0.0, f);
        assert!(
            (q * omega * omega / f - 1.0).abs() < 1e-14 && v.abs() < 1e-14,
            "q {q} v {v}"
        );
        let (q, _) = run(omega, zeta, 5.0, 50_000, 0.0, 0.0, f);
        assert!((q * omega * omega / f - 1.0).abs() < 1e-12, "q {q}");
    }

    #[test]
    fn free_plate_falls_with_g_and_the_wrench_gives_m_and_i_accelerations() {
        let rb = RigidBody::from_spec(&PlateSpec::default()).unwrap();
        let mut p = Propagator::new(rb.clone(), &[W1], &[0.01]).unwrap();
        let mut s = PlateState::at_rest([0.0, 0.0, 0.02, 0.0, 0.0, 0.0], 1);
        for _ in 0..7 {
            p.step(&mut s, &[0.0; 6], &[0.0], 0.01).unwrap();
        }
        let t = 0.07;
        assert!((s.q_r[2] - (0.02 - 0.5 * GRAVITY_M_PER_S2 * t * t)).abs() < 1e-15);
        assert!((s.qd_r[2] + GRAVITY_M_PER_S2 * t).abs() < 1e-14);
        let mut s = PlateState::at_rest([0.0; 6], 1);
        let w = [1.0, 0.0, rb.mass_kg * GRAVITY_M_PER_S2, 0.0, 0.0, 0.01];
        p.step(&mut s, &w, &[0.0], 0.1).unwrap();
        let i = rb.inertia().try_inverse().unwrap();
        assert!((s.qd_r[0] - 0.1 / rb.mass_kg).abs() < 1e-15);
        assert!((s.qd_r[5] - 0.1 * 0.01 * i[(2, 2)]).abs() < 1e-15);
        assert!(p.step(&mut s, &w, &[0.0], -1.0).is_err());
        assert!(p.step(&mut s, &w, &[f64::NAN], 1e-4).is_err());
    }
}
