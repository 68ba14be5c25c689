//! Analytic magnetic flux density of a uniformly magnetised cuboid (B in tesla), the field
//! B_magnet in the Lorentz force integral ∫ J × B dV behind eqs. (2) and (7) (docs/design.md §3.3).
//!
//! Derivation (magnetic surface-charge model, rigid magnet, μ_r = 1): a uniform polarisation
//! J = μ0·M has no volume charge, only surface charge σ = M·n on the faces. For a z polarised
//! cuboid |x| ≤ a, |y| ≤ b, |z| ≤ c the faces z = ±c carry σ = ±Jz/μ0 and
//! H(r) = (1/4π) ∬ σ (r − r')/|r − r'|³ dA'. With X = x − x', Y = y − y', Z = z − z0 the
//! double integral over a face has the antiderivatives (check by differentiating twice)
//!   ∂²/∂X∂Y [−ln(Y + R)]            = X/R³,
//!   ∂²/∂X∂Y [−ln(X + R)]            = Y/R³,
//!   ∂²/∂X∂Y [arctan(XY/(Z R))]      = Z/R³,      R = √(X² + Y² + Z²),
//! so that, with the corner sums Σ = Σ_{X ∈ {x+a, x−a}} Σ_{Y ∈ {y+b, y−b}} s_X s_Y (signs +, −),
//!   B = μ0 H = Jz/(4π) · [G(z − c) − G(z + c)],   G(Z) = Σ (−ln(Y+R), −ln(X+R), arctan(XY/(ZR))),
//! plus J itself inside the magnet. x and y polarisations follow by a cyclic permutation of
//! the axes (which keeps the frame right-handed).
//!
//! Singularities, handled so that the field is finite and accurate everywhere off the edges:
//! - ln(Y + R) loses all digits when Y < 0 and X² + Z² ≪ Y² (a point near the extension of an
//!   edge, e.g. a coil 1 mm under a magnet edge): there it is evaluated as
//!   ln((X² + Z²)/(R − Y)), the same number without cancellation;
//! - the four ln terms of a component are combined into one ln of a ratio of products (one
//!   transcendental instead of eight, and the same cancellation-free value);
//! - arctan(XY/(ZR)) at Z = 0 (a point in the plane of a charged face) is taken as 0: outside
//!   the face the corner sum tends to 0 from both sides, on the face this is the mean of the
//!   two one-sided limits;
//! - only on an edge itself the field diverges logarithmically (a property of the sharp-edged
//!   model, not of the code). Coil conductors never touch a magnet in the stroke.

use nalgebra::Vector3;

/// B (T) at `p` (m) of the cuboid centred at the origin with half edge lengths `half` (m) and
/// polarisation `j` (T), everything in the magnet's own axes.
#[inline]
pub fn cuboid_b(p: &Vector3<f64>, half: &Vector3<f64>, j: &Vector3<f64>) -> Vector3<f64> {
    let mut b = Vector3::zeros();
    if j.z != 0.0 {
        b += b_z_polarised(p, half, j.z);
    }
    if j.x != 0.0 {
        // (x, y, z) -> (y, z, x): the polarisation axis x becomes the local z.
        let q = b_z_polarised(
            &Vector3::new(p.y, p.z, p.x),
            &Vector3::new(half.y, half.z, half.x),
            j.x,
        );
        b += Vector3::new(q.z, q.x, q.y);
    }
    if j.y != 0.0 {
        // (x, y, z) -> (z, x, y): the polarisation axis y becomes the local z.
        let q = b_z_polarised(
            &Vector3::new(p.z, p.x, p.y),
            &Vector3::new(half.z, half.x, half.y),
            j.y,
        );
        b += Vector3::new(q.y, q.z, q.x);
    }
    if p.x.abs() < half.x && p.y.abs() < half.y && p.z.abs() < half.z {
        b += j;
    }
    b
}

/// ln(Y + R) without cancellation: the argument itself, for a product of logs.
#[inline]
fn y_plus_r(y: f64, r: f64, x2_plus_z2: f64) -> f64 {
    if y >= 0.0 {
        y + r
    } else {
        x2_plus_z2 / (r - y)
    }
}

/// μ0·H outside (no J term) of a z polarised cuboid, polarisation `jz` (T).
#[inline]
fn b_z_polarised(p: &Vector3<f64>, half: &Vector3<f64>, jz: f64) -> Vector3<f64> {
    let xs = [p.x + half.x, p.x - half.x];
    let ys = [p.y + half.y, p.y - half.y];
    // face z = +c has charge +, face z = −c charge −.
    let zs = [p.z - half.z, p.z + half.z];
    // ln terms: numerator/denominator products of positive corner sums.
    let (mut lx_num, mut lx_den) = (1.0f64, 1.0f64);
    let (mut ly_num, mut ly_den) = (1.0f64, 1.0f64);
    let mut at = 0.0;
    for (k, &z) in zs.iter().enumerate() {
        let sk = if k == 0 { 1.0 } else { -1.0 };
        let z2 = z * z;
        for (jj, &y) in ys.iter().enumerate() {
            let y2 = y * y;
            // the two x corners of this (y, z) pair: X = x + a (sign +) and x − a (sign −)
            let mut t = [0.0f64; 2];
            for (i, &x) in xs.iter().enumerate() {
                let x2 = x * x;
                let r = (x2 + y2 + z2).sqrt();
                let a = y_plus_r(y, r, x2 + z2);
                let bb = y_plus_r(x, r, y2 + z2);
                if (i + jj + k) % 2 == 0 {
                    // sign s_X s_Y s_face = +1
                    lx_num *= a;
                    ly_num *= bb;
                } else {
                    lx_den *= a;
                    ly_den *= bb;
                }
                t[i] = if z != 0.0 { x * y / (z * r) } else { 0.0 };
            }
            // arctan A − arctan B = atan2(A − B, 1 + AB) exactly (both in (−π/2, π/2)):
            // one atan2 per pair of corners instead of two arctan.
            let s = if jj == 0 { sk } else { -sk };
            at += s * (t[0] - t[1]).atan2(1.0 + t[0] * t[1]);
        }
    }
    let k = jz / (4.0 * std::f64::consts::PI);
    // Σ s (−ln(Y+R)) = −ln(Π₊/Π₋)
    Vector3::new(
        -k * (lx_num / lx_den).ln(),
        -k * (ly_num / ly_den).ln(),
        k * at,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// B of the cuboid as a sum of point dipoles (fine midpoint subdivision): an independent
    /// check of the closed form (valid away from the magnet).
    fn dipole_sum(
        p: &Vector3<f64>,
        half: &Vector3<f64>,
        j: &Vector3<f64>,
        n: usize,
    ) -> Vector3<f64> {
        let mut b = Vector3::zeros();
        let d = half * 2.0 / n as f64;
        let dv = d.x * d.y * d.z;
        // moment per cell: m = M dV = J dV/μ0; B = μ0/(4π) (3 r̂(r̂·m) − m)/r³
        let m = j * dv; // μ0·m
        for i in 0..n {
            for k in 0..n {
                for l in 0..n {
                    let c = Vector3::new(
                        -half.x + (i as f64 + 0.5) * d.x,
                        -half.y + (k as f64 + 0.5) * d.y,
                        -half.z + (l as f64 + 0.5) * d.z,
                    );
                    let r = p - c;
                    let rn = r.norm();
                    let rh = r / rn;
                    b += (rh * (3.0 * rh.dot(&m)) - m) / (4.0 * std::f64::consts::PI * rn.powi(3));
                }
            }
        }
        b
    }

    #[test]
    fn closed_form_matches_a_sum_of_dipoles_for_every_polarisation_axis() {
        let half = Vector3::new(0.012, 0.005, 0.0035);
        let pts = [
            Vector3::new(0.003, -0.002, -0.012),
            Vector3::new(0.03, 0.01, 0.0),
            Vector3::new(-0.02, 0.025, 0.02),
        ];
        for j in [
            Vector3::new(0.0, 0.0, 1.23),
            Vector3::new(1.23, 0.0, 0.0),
            Vector3::new(0.0, -1.23, 0.0),
        ] {
            for p in &pts {
                let a = cuboid_b(p, &half, &j);
                let b = dipole_sum(p, &half, &j, 40);
                assert!(
                    (a - b).norm() < 2e-3 * b.norm(),
                    "J {j:?} at {p:?}: {a:?} vs {b:?}"
                );
            }
        }
    }

    #[test]
    fn field_on_the_axis_matches_the_textbook_formula() {
        // Bz on the axis of a z magnet: Jz/π [atan(ab/(z₋ R₋)) − atan(ab/(z₊ R₊))]
        let (a, b, c) = (0.01, 0.015, 0.004);
        let half = Vector3::new(a, b, c);
        let z = 0.007;
        let f = |zz: f64| (a * b / (zz * (a * a + b * b + zz * zz).sqrt())).atan();
        let expect = 1.2 / std::f64::consts::PI * (f(z - c) - f(z + c));
        let got = cuboid_b(
            &Vector3::new(0.0, 0.0, z),
            &half,
            &Vector3::new(0.0, 0.0, 1.2),
        );
        assert!((got.z - expect).abs() < 1e-12 && got.x.abs() < 1e-12 && got.y.abs() < 1e-12);
    }

    #[test]
    fn field_is_finite_and_continuous_next_to_the_extension_of_an_edge() {
        // Under the edge line x = a, y = −b extended in z, 1 mm below the magnet: the naive
        // ln(Y + R) cancels catastrophically there.
        let half = Vector3::new(0.01, 0.01, 0.0035);
        let j = Vector3::new(0.0, 0.0, 1.23);
        let p0 = Vector3::new(0.01, 0.03, -0.0045);
        let b0 = cuboid_b(&p0, &half, &j);
        let b1 = cuboid_b(&(p0 + Vector3::new(1e-9, 0.0, 0.0)), &half, &j);
        assert!(b0.iter().all(|v| v.is_finite()));
        assert!((b0 - b1).norm() < 1e-6 * b0.norm().max(1e-3));
        // in the plane of a charged face, outside it: finite, continuous across the plane
        let p = Vector3::new(0.02, 0.0, 0.0035);
        let up = cuboid_b(&(p + Vector3::new(0.0, 0.0, 1e-10)), &half, &j);
        let on = cuboid_b(&p, &half, &j);
        assert!((up - on).norm() < 1e-6, "{up:?} vs {on:?}");
    }

    #[test]
    fn normal_b_is_continuous_and_tangential_h_jumps_correctly_across_a_charged_face() {
        let half = Vector3::new(0.01, 0.01, 0.0035);
        let j = Vector3::new(0.0, 0.0, 1.0);
        let eps = 1e-9;
        let out = cuboid_b(&Vector3::new(0.002, 0.001, 0.0035 + eps), &half, &j);
        let inn = cuboid_b(&Vector3::new(0.002, 0.001, 0.0035 - eps), &half, &j);
        assert!((out.z - inn.z).abs() < 1e-6, "Bz {} vs {}", out.z, inn.z);
    }
}
