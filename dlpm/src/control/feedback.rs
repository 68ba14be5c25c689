//! Decentralised feedback and feedforward of the rigid-body DOFs (docs/design.md §4; paper
//! Section II-C, the feedback/feedforward blocks of Figs. 3 and 5, which produce the wrench
//! demand Ŵ of (5) and (10)).
//!
//! Per DOF the plant is the rigid body P(s) = 1/(m s²) (or 1/(I s²)) and the controller a PID
//! with a low-pass filter, in series form
//!
//! ```text
//!            s + ω_i   1 + s/ω_z            ω_lp²
//! C(s) = K · ─────── · ───────── · ─────────────────────────
//!               s      1 + s/ω_p   s² + 2 ζ_lp ω_lp s + ω_lp²
//! ```
//!
//! with, relative to the crossover f_c (default 9.5 Hz, the paper's bandwidth): integrator
//! f_i = f_c/10, derivative (lead) zero f_z = f_c/3, its tame pole f_p = 3 f_c, and a
//! second-order low-pass at f_lp = 10 f_c with ζ_lp = 0.7 for roll-off towards the flexible
//! modes (226.5 Hz and up). K makes |C(jω_c) P(jω_c)| = 1 exactly. The phase margin is then
//! arg C(jω_c) = atan 10 − 90° + atan 3 − atan(1/3) − atan2(1.4·0.1, 1 − 0.01) ≈ 39.4°,
//! independent of m and f_c. The lead alone (zero and pole a factor 3 either side of f_c) has
//! its maximum phase, 53.1°, at f_c; the integrator costs 5.7° and the low-pass 8.0°.
//!
//! Discretisation: Tustin with prewarping at ω_c (so the discrete response equals the
//! continuous one exactly at the crossover), section by section; implementation as two
//! second-order sections in direct form II transposed.
//!
//! Feedforward: m·r̈ (I·r̈ for rotations) plus gravity compensation m·g in z.

use nalgebra::Complex;
use std::f64::consts::PI;

/// Controller sample time T_s (s), docs/design.md §4.
pub const TS_S: f64 = 1e-4;

/// Standard gravity g (m/s²) used by the gravity compensation.
pub const GRAVITY_M_PER_S2: f64 = 9.80665;

/// How far ahead (in samples) the feedforward should evaluate the reference acceleration:
/// one sample of computational delay plus half a sample of zero-order hold. Add the current
/// loop's time constant 1/(2π f_amp) (32 µs for 5 kHz, docs/design.md §3.7) when it is modelled.
pub const FEEDFORWARD_LEAD_SAMPLES: f64 = 1.5;

/// Names of the six rigid-body DOFs in pose order q_r = [x y z χ ψ ζ] (4): rx, ry, rz are
/// the small rotations χ, ψ, ζ about x, y, z.
pub const DOF_NAMES: [&str; 6] = ["x", "y", "z", "rx", "ry", "rz"];

/// Placement of the controller's corner frequencies relative to the crossover f_c, and the
/// damping of the low-pass.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LoopShape {
    /// f_i / f_c, integrator corner.
    pub integrator_ratio: f64,
    /// f_z / f_c, zero of the derivative (lead) action.
    pub lead_zero_ratio: f64,
    /// f_p / f_c, pole that tames the derivative action.
    pub lead_pole_ratio: f64,
    /// f_lp / f_c, second-order low-pass.
    pub lowpass_ratio: f64,
    /// ζ_lp, damping ratio of the low-pass.
    pub lowpass_damping: f64,
}

impl Default for LoopShape {
    fn default() -> Self {
        LoopShape {
            integrator_ratio: 0.1,
            lead_zero_ratio: 1.0 / 3.0,
            lead_pole_ratio: 3.0,
            lowpass_ratio: 10.0,
            lowpass_damping: 0.7,
        }
    }
}

/// What the controller design needs: sample time, crossover and the rigid-body plant.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ControllerSpec {
    /// Sample time T_s (s).
    pub ts_s: f64,
    /// Target crossover f_c (Hz), the `bandwidth` parameter.
    pub bandwidth_hz: f64,
    /// Plate mass m (kg).
    pub mass_kg: f64,
    /// Principal moments of inertia about the centre of mass [I_xx, I_yy, I_zz] (kg·m²).
    pub inertia_kg_m2: [f64; 3],
    pub shape: LoopShape,
}

impl Default for ControllerSpec {
    /// The reference plate at T_s = 100 µs and 9.5 Hz.
    fn default() -> Self {
        ControllerSpec::for_plate(&crate::geometry::Geometry::reference().plate, TS_S, 9.5)
    }
}

impl ControllerSpec {
    /// Loops for `plate`: its mass and principal inertias, computed by the geometry from its
    /// volumes and densities (`geometry::MagnetPlate::mass_properties`).
    pub fn for_plate(
        plate: &crate::geometry::MagnetPlate,
        ts_s: f64,
        bandwidth_hz: f64,
    ) -> ControllerSpec {
        let mp = plate.mass_properties();
        let i = mp.inertia_kg_m2;
        ControllerSpec {
            ts_s,
            bandwidth_hz,
            mass_kg: mp.mass_kg,
            inertia_kg_m2: [i[(0, 0)], i[(1, 1)], i[(2, 2)]],
            shape: LoopShape::default(),
        }
    }

    /// Plant gain of each DOF in pose order: m, m, m, I_xx, I_yy, I_zz.
    pub fn plant_gains(&self) -> [f64; 6] {
        let [ixx, iyy, izz] = self.inertia_kg_m2;
        let m = self.mass_kg;
        [m, m, m, ixx, iyy, izz]
    }

    /// Designs all six loops.
    pub fn design(&self) -> Result<[DofDesign; 6], String> {
        let g = self.plant_gains();
        let mut out = Vec::with_capacity(6);
        for k in 0..6 {
            out.push(DofDesign::new(
                DOF_NAMES[k],
                g[k],
                self.bandwidth_hz,
                &self.shape,
                self.ts_s,
            )?);
        }
        out.try_into()
            .map_err(|_| "internal: expected six DOF designs".to_string())
    }
}

/// A continuous biquad (b2 s² + b1 s + b0)/(a2 s² + a1 s + a0), coefficients in descending
/// powers: `num = [b2, b1, b0]`, `den = [a2, a1, a0]`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct CBiquad {
    num: [f64; 3],
    den: [f64; 3],
}

fn poly_at(p: &[f64], s: Complex<f64>) -> Complex<f64> {
    p.iter().fold(Complex::new(0.0, 0.0), |acc, &c| acc * s + c)
}

fn poly_mul(a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            out[i + j] += x * y;
        }
    }
    out
}

impl CBiquad {
    fn at(&self, s: Complex<f64>) -> Complex<f64> {
        poly_at(&self.num, s) / poly_at(&self.den, s)
    }

    /// Tustin with prewarping: s = c (z − 1)/(z + 1), c = ω_w / tan(ω_w T_s / 2). Returns
    /// [b0, b1, b2, 1, a1, a2] in powers of z⁻¹ (scipy's `sos` row).
    fn tustin(&self, c: f64) -> [f64; 6] {
        let map = |p: &[f64; 3]| {
            let (q2, q1, q0) = (p[0] * c * c, p[1] * c, p[2]);
            [q2 + q1 + q0, 2.0 * (q0 - q2), q2 - q1 + q0]
        };
        let b = map(&self.num);
        let a = map(&self.den);
        [
            b[0] / a[0],
            b[1] / a[0],
            b[2] / a[0],
            1.0,
            a[1] / a[0],
            a[2] / a[0],
        ]
    }
}

/// The designed controller of one DOF, continuous and discrete.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DofDesign {
    pub name: String,
    /// Plant gain m (kg) or I (kg·m²) of P(s) = 1/(m s²).
    pub inertia: f64,
    /// Sample time T_s (s).
    pub ts_s: f64,
    /// Crossover f_c (Hz).
    pub f_c_hz: f64,
    /// Integrator corner f_i (Hz).
    pub f_i_hz: f64,
    /// Zero of the derivative action f_z (Hz).
    pub f_z_hz: f64,
    /// Tame pole of the derivative action f_p (Hz).
    pub f_p_hz: f64,
    /// Low-pass corner f_lp (Hz) and damping ζ_lp.
    pub f_lp_hz: f64,
    pub zeta_lp: f64,
    /// Series gain K (N/m or N·m/rad).
    pub gain: f64,
    /// Parallel form of the PID part: kp + ki/s + kd·s/(1 + s/ω_p), in N/m, N/(m·s), N·s/m
    /// (N·m/rad, … for rotations); the low-pass multiplies all three.
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
    /// Phase margin of C(s)P(s) (degrees), continuous.
    pub phase_margin_deg: f64,
    /// Phase margin of the discrete controller with the zero-order-hold plant (degrees),
    /// and its crossover (Hz); without the one-sample computational delay.
    pub phase_margin_discrete_deg: f64,
    pub f_c_discrete_hz: f64,
    /// Continuous controller, descending powers of s, den[0] = 1.
    pub num: Vec<f64>,
    pub den: Vec<f64>,
    /// Discrete second-order sections [b0, b1, b2, a0, a1, a2] (powers of z⁻¹, a0 = 1).
    pub sos: Vec<[f64; 6]>,
}

impl DofDesign {
    /// Designs the loop of one DOF with plant gain `inertia` (kg or kg·m²) for crossover
    /// `f_c_hz` at sample time `ts_s`.
    pub fn new(
        name: &str,
        inertia: f64,
        f_c_hz: f64,
        shape: &LoopShape,
        ts_s: f64,
    ) -> Result<DofDesign, String> {
        let positive = |field: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(format!("controller {field}: expected finite > 0, got {v}"))
            }
        };
        positive(&format!("inertia of DOF {name}"), inertia)?;
        positive("bandwidth_hz", f_c_hz)?;
        positive("ts_s", ts_s)?;
        positive("shape.integrator_ratio", shape.integrator_ratio)?;
        positive("shape.lead_zero_ratio", shape.lead_zero_ratio)?;
        positive("shape.lead_pole_ratio", shape.lead_pole_ratio)?;
        positive("shape.lowpass_ratio", shape.lowpass_ratio)?;
        positive("shape.lowpass_damping", shape.lowpass_damping)?;
        if shape.lead_pole_ratio <= shape.lead_zero_ratio {
            return Err(format!(
                "controller shape.lead_pole_ratio: expected > lead_zero_ratio = {}, got {}",
                shape.lead_zero_ratio, shape.lead_pole_ratio
            ));
        }
        let nyquist = 0.5 / ts_s;
        let f_max = f_c_hz * shape.lowpass_ratio.max(shape.lead_pole_ratio);
        if f_max >= 0.5 * nyquist {
            return Err(format!(
                "controller bandwidth_hz: highest corner {f_max} Hz must be below half the \
                 Nyquist frequency {} Hz, got bandwidth {f_c_hz} Hz",
                0.5 * nyquist
            ));
        }
        let w = |f: f64| 2.0 * PI * f;
        let (f_i, f_z, f_p, f_lp) = (
            f_c_hz * shape.integrator_ratio,
            f_c_hz * shape.lead_zero_ratio,
            f_c_hz * shape.lead_pole_ratio,
            f_c_hz * shape.lowpass_ratio,
        );
        let (wc, wi, wz, wp, wlp) = (w(f_c_hz), w(f_i), w(f_z), w(f_p), w(f_lp));
        let zeta = shape.lowpass_damping;
        // Unit-gain sections; K follows from |C(jω_c)|·1/(m ω_c²) = 1.
        let pid = CBiquad {
            num: [1.0 / wz, 1.0 + wi / wz, wi],
            den: [1.0 / wp, 1.0, 0.0],
        };
        let lp = CBiquad {
            num: [0.0, 0.0, wlp * wlp],
            den: [1.0, 2.0 * zeta * wlp, wlp * wlp],
        };
        let jwc = Complex::new(0.0, wc);
        let c_unit = pid.at(jwc) * lp.at(jwc);
        let gain = inertia * wc * wc / c_unit.norm();
        let pid = CBiquad {
            num: pid.num.map(|b| b * gain),
            den: pid.den,
        };
        // Parallel form: K[(1/ω_z)s² + (1 + ω_i/ω_z)s + ω_i] / [s(1 + s/ω_p)]
        //   = kp + ki/s + kd s/(1 + s/ω_p).
        let ki = gain * wi;
        let kp = gain * (1.0 + wi / wz) - ki / wp;
        let kd = gain / wz - kp / wp;

        let mut num = poly_mul(&pid.num, &lp.num);
        let mut den = poly_mul(&pid.den, &lp.den);
        // Drop the leading zeros of the numerator (the low-pass numerator is a constant) and
        // make the denominator monic.
        while num.len() > 1 && num[0] == 0.0 {
            num.remove(0);
        }
        let d0 = den[0];
        num.iter_mut().for_each(|c| *c /= d0);
        den.iter_mut().for_each(|c| *c /= d0);

        let c_prewarp = wc / (wc * ts_s / 2.0).tan();
        let sos = vec![pid.tustin(c_prewarp), lp.tustin(c_prewarp)];

        let phase_margin_deg = (pid.at(jwc) * lp.at(jwc)).arg().to_degrees();
        let mut d = DofDesign {
            name: name.to_string(),
            inertia,
            ts_s,
            f_c_hz,
            f_i_hz: f_i,
            f_z_hz: f_z,
            f_p_hz: f_p,
            f_lp_hz: f_lp,
            zeta_lp: zeta,
            gain,
            kp,
            ki,
            kd,
            phase_margin_deg,
            phase_margin_discrete_deg: f64::NAN,
            f_c_discrete_hz: f64::NAN,
            num,
            den,
            sos,
        };
        let (fcd, pmd) = d.discrete_crossover_and_margin()?;
        d.f_c_discrete_hz = fcd;
        d.phase_margin_discrete_deg = pmd;
        Ok(d)
    }

    /// C(jω) of the continuous controller at `f_hz`.
    pub fn continuous_response(&self, f_hz: f64) -> Complex<f64> {
        let s = Complex::new(0.0, 2.0 * PI * f_hz);
        poly_at(&self.num, s) / poly_at(&self.den, s)
    }

    /// C(e^{jωT_s}) of the discrete second-order sections at `f_hz`.
    pub fn discrete_response(&self, f_hz: f64) -> Complex<f64> {
        let zinv = Complex::from_polar(1.0, -2.0 * PI * f_hz * self.ts_s);
        self.sos.iter().fold(Complex::new(1.0, 0.0), |acc, r| {
            let n = Complex::new(r[0], 0.0) + zinv * (r[1] + zinv * r[2]);
            let d = Complex::new(r[3], 0.0) + zinv * (r[4] + zinv * r[5]);
            acc * n / d
        })
    }

    /// The rigid body 1/(m s²) behind a zero-order hold, exactly: T_s²(z + 1)/(2m(z − 1)²).
    pub fn zoh_plant_response(&self, f_hz: f64) -> Complex<f64> {
        let z = Complex::from_polar(1.0, 2.0 * PI * f_hz * self.ts_s);
        let one = Complex::new(1.0, 0.0);
        (z + one) * (self.ts_s * self.ts_s) / ((z - one) * (z - one) * (2.0 * self.inertia))
    }

    /// Crossover (Hz) and phase margin (deg) of the discrete loop with the ZOH plant, found
    /// by bisection of |L| = 1 between f_c/3 and 3 f_c (|L| falls monotonically there).
    fn discrete_crossover_and_margin(&self) -> Result<(f64, f64), String> {
        let mag = |f: f64| (self.discrete_response(f) * self.zoh_plant_response(f)).norm();
        let (mut lo, mut hi) = (self.f_c_hz / 3.0, self.f_c_hz * 3.0);
        if !(mag(lo) > 1.0 && mag(hi) < 1.0) {
            return Err(format!(
                "controller of DOF {}: discrete loop gain does not cross 1 between {lo} and \
                 {hi} Hz",
                self.name
            ));
        }
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if mag(mid) > 1.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let f = 0.5 * (lo + hi);
        let l = self.discrete_response(f) * self.zoh_plant_response(f);
        Ok((f, 180.0 + l.arg().to_degrees()))
    }
}

/// One discrete second-order section, direct form II transposed.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Biquad {
    /// [b0, b1, b2, a1, a2] (a0 = 1).
    c: [f64; 5],
    /// The two delay states.
    z: [f64; 2],
}

impl Biquad {
    /// From a row [b0, b1, b2, a0, a1, a2]; a0 must be non-zero.
    pub fn from_sos_row(r: &[f64; 6]) -> Result<Biquad, String> {
        if !(r[3].is_finite() && r[3] != 0.0) {
            return Err(format!(
                "sos row a0: expected finite non-zero, got {}",
                r[3]
            ));
        }
        Ok(Biquad {
            c: [
                r[0] / r[3],
                r[1] / r[3],
                r[2] / r[3],
                r[4] / r[3],
                r[5] / r[3],
            ],
            z: [0.0; 2],
        })
    }

    #[inline]
    pub fn step(&mut self, x: f64) -> f64 {
        let [b0, b1, b2, a1, a2] = self.c;
        let y = b0 * x + self.z[0];
        self.z[0] = b1 * x - a1 * y + self.z[1];
        self.z[1] = b2 * x - a2 * y;
        y
    }

    pub fn reset(&mut self) {
        self.z = [0.0; 2];
    }
}

/// Two cascaded sections: the discrete controller of one DOF.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DofController {
    sections: [Biquad; 2],
}

impl DofController {
    pub fn new(design: &DofDesign) -> Result<DofController, String> {
        if design.sos.len() != 2 {
            return Err(format!(
                "controller of DOF {}: expected 2 second-order sections, got {}",
                design.name,
                design.sos.len()
            ));
        }
        Ok(DofController {
            sections: [
                Biquad::from_sos_row(&design.sos[0])?,
                Biquad::from_sos_row(&design.sos[1])?,
            ],
        })
    }

    /// Control effort (N or N·m) for the position error e = r − q̂ (m or rad).
    #[inline]
    pub fn step(&mut self, error: f64) -> f64 {
        let u = self.sections[0].step(error);
        self.sections[1].step(u)
    }

    /// Clears the integrator and filter states (re-initialisation).
    pub fn reset(&mut self) {
        self.sections.iter_mut().for_each(Biquad::reset);
    }
}

/// Feedback and feedforward of all six DOFs: the wrench demand Ŵ.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Feedback {
    dofs: [DofController; 6],
    /// m, m, m, I_xx, I_yy, I_zz.
    plant_gains: [f64; 6],
}

impl Feedback {
    pub fn new(spec: &ControllerSpec) -> Result<Feedback, String> {
        let designs = spec.design()?;
        Ok(Feedback {
            dofs: [
                DofController::new(&designs[0])?,
                DofController::new(&designs[1])?,
                DofController::new(&designs[2])?,
                DofController::new(&designs[3])?,
                DofController::new(&designs[4])?,
                DofController::new(&designs[5])?,
            ],
            plant_gains: spec.plant_gains(),
        })
    }

    /// Feedback wrench (N, N·m) for the error r − q̂.
    #[inline]
    pub fn step(&mut self, error: &[f64; 6]) -> [f64; 6] {
        let mut w = [0.0; 6];
        for k in 0..6 {
            w[k] = self.dofs[k].step(error[k]);
        }
        w
    }

    /// Feedforward wrench (N, N·m): m·r̈ (I·r̈) plus m·g in z.
    #[inline]
    pub fn feedforward(&self, acc_ref: &[f64; 6]) -> [f64; 6] {
        let mut w = [0.0; 6];
        for k in 0..6 {
            w[k] = self.plant_gains[k] * acc_ref[k];
        }
        w[2] += self.plant_gains[2] * GRAVITY_M_PER_S2;
        w
    }

    /// Wrench demand Ŵ = feedback + feedforward.
    #[inline]
    pub fn wrench_demand(
        &mut self,
        reference: &[f64; 6],
        qhat: &[f64; 6],
        acc_ref: &[f64; 6],
    ) -> [f64; 6] {
        let mut e = [0.0; 6];
        for k in 0..6 {
            e[k] = reference[k] - qhat[k];
        }
        let fb = self.step(&e);
        let ff = self.feedforward(acc_ref);
        let mut w = [0.0; 6];
        for k in 0..6 {
            w[k] = fb[k] + ff[k];
        }
        w
    }

    /// Clears every integrator and filter state.
    pub fn reset(&mut self) {
        self.dofs.iter_mut().for_each(DofController::reset);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn x_design() -> DofDesign {
        let spec = ControllerSpec::default();
        spec.design().unwrap()[0].clone()
    }

    #[test]
    fn loop_gain_is_exactly_one_at_the_crossover_continuous_and_discrete() {
        let spec = ControllerSpec::default();
        for d in spec.design().unwrap() {
            let wc = 2.0 * PI * d.f_c_hz;
            let p = 1.0 / (d.inertia * wc * wc);
            assert!((d.continuous_response(d.f_c_hz).norm() * p - 1.0).abs() < 1e-12);
            // Prewarping makes the discrete controller equal to the continuous one at ω_c.
            let diff = d.discrete_response(d.f_c_hz) - d.continuous_response(d.f_c_hz);
            assert!(diff.norm() < 1e-9 * d.continuous_response(d.f_c_hz).norm());
            // With the ZOH plant the crossover moves by well under 1 %.
            assert!(
                (d.f_c_discrete_hz / d.f_c_hz - 1.0).abs() < 0.01,
                "{}",
                d.f_c_discrete_hz
            );
        }
    }

    #[test]
    fn phase_margin_is_the_documented_39_degrees() {
        let d = x_design();
        let expect = 10f64.atan().to_degrees() - 90.0 + 3f64.atan().to_degrees()
            - (1.0f64 / 3.0).atan().to_degrees()
            - (1.4f64 * 0.1).atan2(1.0 - 0.01).to_degrees();
        assert!(
            (d.phase_margin_deg - expect).abs() < 1e-9,
            "{}",
            d.phase_margin_deg
        );
        assert!((d.phase_margin_deg - 39.37).abs() < 0.01);
        // Tustin and the ZOH cost about ω_c T_s/2 rad: 0.17°.
        assert!((d.phase_margin_deg - d.phase_margin_discrete_deg).abs() < 0.5);
    }

    #[test]
    fn discrete_response_equals_continuous_at_low_frequency() {
        let d = x_design();
        for f in [0.05, 0.3, 1.0, 3.0, 9.5, 20.0] {
            let c = d.continuous_response(f);
            let z = d.discrete_response(f);
            // Prewarped Tustin maps jω to j·c·tan(ωT_s/2): a relative error of about
            // ((ω_c T_s)² − (ωT_s)²)/12 per pole or zero, a few 1e-6 here.
            let w = 2.0 * PI * f * d.ts_s;
            let wc = 2.0 * PI * d.f_c_hz * d.ts_s;
            let tol = w * w + wc * wc;
            assert!((z - c).norm() / c.norm() < tol, "f = {f}: {c} vs {z}");
        }
    }

    #[test]
    fn parallel_gains_reproduce_the_series_pid() {
        let d = x_design();
        let wp = 2.0 * PI * d.f_p_hz;
        let wlp = 2.0 * PI * d.f_lp_hz;
        for f in [0.1, 1.0, 9.5, 100.0] {
            let s = Complex::new(0.0, 2.0 * PI * f);
            let par = Complex::new(d.kp, 0.0) + d.ki / s + s * d.kd / (s / wp + 1.0);
            let lp = wlp * wlp / (s * s + s * 2.0 * d.zeta_lp * wlp + wlp * wlp);
            let c = d.continuous_response(f);
            assert!((par * lp - c).norm() < 1e-10 * c.norm());
        }
        assert!(d.kp > 0.0 && d.ki > 0.0 && d.kd > 0.0);
    }

    #[test]
    fn gain_scales_with_mass_and_crossover_squared() {
        let shape = LoopShape::default();
        let a = DofDesign::new("x", 2.0, 9.5, &shape, TS_S).unwrap();
        let b = DofDesign::new("x", 4.0, 19.0, &shape, TS_S).unwrap();
        assert!((b.gain / a.gain - 8.0).abs() < 1e-9);
        assert!((b.phase_margin_deg - a.phase_margin_deg).abs() < 1e-9);
    }

    /// Closed loop on 1/(m s²) with the exact ZOH plant, one sample computational delay,
    /// unit step reference: settles to zero error, no runaway.
    #[test]
    fn closed_loop_step_on_rigid_body_is_stable_and_settles() {
        let spec = ControllerSpec::default();
        let d = &spec.design().unwrap()[2];
        let mut c = DofController::new(d).unwrap();
        let (ts, m) = (d.ts_s, d.inertia);
        let (mut x, mut v, mut u_applied) = (0.0f64, 0.0f64, 0.0f64);
        let mut peak = 0.0f64;
        let n = (3.0 / ts) as usize;
        let mut err_end = 0.0;
        for k in 0..n {
            let u = c.step(1.0 - x);
            // Rigid body over one sample with the previous sample's force (delay + ZOH).
            x += v * ts + u_applied * ts * ts / (2.0 * m);
            v += u_applied * ts / m;
            u_applied = u;
            peak = peak.max(x);
            if k == n - 1 {
                err_end = 1.0 - x;
            }
        }
        // PM ≈ 39°: overshoot of order 40 %, integrator removes the error in a few f_i periods.
        assert!(peak < 1.6, "peak {peak}");
        assert!(err_end.abs() < 1e-3, "error after 3 s: {err_end}");
        assert!(v.abs() < 1e-2);
    }

    /// Max |r − x| (m) following the motion experiment's move in x on the ZOH rigid body with
    /// one sample of computational delay, with or without the m·r̈ feedforward.
    fn tracking_error_of_motion_experiment(with_feedforward: bool, lead_samples: f64) -> f64 {
        use crate::control::trajectory::{Bounds, Profile, MOTION_EXPERIMENT_DX_M};
        let spec = ControllerSpec::default();
        let mut fb = Feedback::new(&spec).unwrap();
        let ts = spec.ts_s;
        let m = spec.mass_kg;
        let p = Profile::plan(MOTION_EXPERIMENT_DX_M, &Bounds::MOTION_EXPERIMENT, ts).unwrap();
        let (mut x, mut v, mut f_applied) = (0.0f64, 0.0f64, 0.0f64);
        let mut worst: f64 = 0.0;
        for k in 0..p.duration_samples() + 5000 {
            let r = p.at_sample(k);
            worst = worst.max((r.pos - x).abs());
            let acc = if with_feedforward {
                p.at((k as f64 + lead_samples) * ts).acc
            } else {
                0.0
            };
            let w = fb.wrench_demand(
                &[r.pos, 0.0, 0.0, 0.0, 0.0, 0.0],
                &[x, 0.0, 0.0, 0.0, 0.0, 0.0],
                &[acc, 0.0, 0.0, 0.0, 0.0, 0.0],
            );
            x += v * ts + f_applied * ts * ts / (2.0 * m);
            v += f_applied * ts / m;
            f_applied = w[0];
        }
        worst
    }

    #[test]
    fn acceleration_feedforward_makes_tracking_error_small() {
        let with = tracking_error_of_motion_experiment(true, 0.0);
        let without = tracking_error_of_motion_experiment(false, 0.0);
        // Without feedforward the loop must push m·â = 8.8 N through its stiffness
        // (~m ω_c² = 3.1e4 N/m): a few hundred µm. With it only the one-sample delay and the
        // hold remain, m·ĵ·1.5T_s = 0.05 N: about a µm.
        eprintln!("tracking error with {with:e} m, without {without:e} m");
        assert!(without > 1e-4, "without feedforward {without}");
        assert!(with < 5e-6, "with feedforward {with}");
        assert!(with < without / 50.0);
    }

    /// Evaluating r̈ `FEEDFORWARD_LEAD_SAMPLES` ahead compensates the computational delay
    /// (1 sample) and the hold (½ sample): the tracking error drops to the sub-nm level.
    #[test]
    fn feedforward_lead_compensates_delay_and_hold() {
        let lead = tracking_error_of_motion_experiment(true, FEEDFORWARD_LEAD_SAMPLES);
        let plain = tracking_error_of_motion_experiment(true, 0.0);
        eprintln!("tracking error with lead {lead:e} m, without lead {plain:e} m");
        assert!(lead < 1e-9, "{lead}");
        assert!(lead < plain / 100.0);
    }

    #[test]
    fn reset_clears_the_integrator() {
        let spec = ControllerSpec::default();
        let mut fb = Feedback::new(&spec).unwrap();
        let mut fresh = fb.clone();
        for _ in 0..1000 {
            fb.step(&[1e-3; 6]);
        }
        fb.reset();
        assert_eq!(fb.step(&[2e-6; 6]), fresh.step(&[2e-6; 6]));
    }

    #[test]
    fn feedforward_is_mass_times_acceleration_plus_gravity() {
        let spec = ControllerSpec::default();
        let fb = Feedback::new(&spec).unwrap();
        let w = fb.feedforward(&[1.0, 0.0, 0.0, 0.0, 0.0, 2.0]);
        assert_eq!(w[0], spec.mass_kg);
        assert_eq!(w[1], 0.0);
        assert!((w[2] - spec.mass_kg * GRAVITY_M_PER_S2).abs() < 1e-12);
        assert_eq!(w[5], 2.0 * spec.inertia_kg_m2[2]);
    }

    #[test]
    fn bad_design_inputs_are_errors_naming_the_field() {
        let shape = LoopShape::default();
        let e = DofDesign::new("rz", -1.0, 9.5, &shape, TS_S).unwrap_err();
        assert!(e.contains("rz") && e.contains("-1"), "{e}");
        let e = DofDesign::new("x", 1.0, 0.0, &shape, TS_S).unwrap_err();
        assert!(e.contains("bandwidth_hz"), "{e}");
        let e = DofDesign::new("x", 1.0, 300.0, &shape, TS_S).unwrap_err();
        assert!(e.contains("Nyquist"), "{e}");
    }
}
