//! The active coils' matrices at a pose, minimum-norm levitation currents, and the rank check
//! rank M^r = 6 (with any one coil removed) over a grid of the stroke.

use super::*;
use crate::geometry::{Geometry, Pose};
use nalgebra::DMatrix;

/// The coupling of the active coil set at one pose.
#[derive(Clone, Debug)]
pub struct ActiveMatrices {
    /// Active coil ids, column order (= amplifier 1..n_c).
    pub active: Vec<usize>,
    /// M^M(q), 3·n_M × n_c (N/A), eq. (7).
    pub mm: DMatrix<f64>,
    /// M^r(q) = T(q)·M^M(q), 6 × n_c (N/A, N·m/A), eq. (2).
    pub mr: DMatrix<f64>,
}

/// Minimum-norm currents (6): i = M^rᵀ (M^r M^rᵀ)⁻¹ W, by a Cholesky factorisation of the 6 × 6
/// M^r M^rᵀ (no explicit inverse). Err when M^r lacks full row rank.
pub fn minimum_norm_currents(mr: &DMatrix<f64>, wrench: &[f64; 6]) -> Result<Vec<f64>, String> {
    if mr.nrows() != 6 {
        return Err(format!("M^r: expected 6 rows, got {}", mr.nrows()));
    }
    let g = mr * mr.transpose();
    let chol =
        nalgebra::Cholesky::new(g).ok_or("M^r M^rᵀ is not positive definite: rank(M^r) < 6")?;
    let y = chol.solve(&nalgebra::DVector::from_row_slice(wrench));
    Ok((mr.transpose() * y).iter().copied().collect())
}

/// Singular values of a matrix, descending.
pub fn singular_values(m: &DMatrix<f64>) -> Vec<f64> {
    let mut s: Vec<f64> = m
        .clone()
        .svd(false, false)
        .singular_values
        .iter()
        .copied()
        .collect();
    s.sort_by(|a, b| b.total_cmp(a));
    s
}

/// Standard gravity (m/s²) for the levitation check.
pub const GRAVITY_M_S2: f64 = 9.80665;

/// Characteristic length (m) dividing the torque rows of M^r before comparing singular values
/// across rows of different units (a torque of ℓ·F counts like a force F).
pub const TORQUE_SCALE_M: f64 = 0.1;

/// Rank and levitation figures of M^r at one pose (eqs. (2), (5), (6)).
#[derive(Clone, Debug, PartialEq)]
pub struct RankEntry {
    pub pose: Pose,
    /// σ_min of M^r with all 40 coils (mixed units N/A, N·m/A).
    pub sigma_min_all: f64,
    /// min over the removed coil of σ_min of the 6 × 39 M^r without it.
    pub sigma_min_drop_one: f64,
    /// Amplifier (1..n_c) whose removal gives the smallest scaled σ_min.
    pub worst_dropped_amplifier: usize,
    /// With the torque rows divided by `TORQUE_SCALE_M` (all rows in N/A): σ_max of the full
    /// M^r and min over the removed coil of σ_min; their ratio is the relative margin to
    /// rank loss.
    pub sigma_max_scaled: f64,
    pub sigma_min_drop_one_scaled: f64,
    /// Peak |i| (A) of the minimum-norm currents (6) that carry the plate's weight.
    pub levitation_peak_a: f64,
}

/// A grid of n_xy × n_xy poses over the stroke; the gap and the rotations cycle through the
/// nominal pose and two opposite extremes of the stroke so that those are covered too.
pub fn stroke_grid(geometry: &Geometry, n_xy: usize) -> Vec<Pose> {
    let s = &geometry.stroke;
    let com_z = geometry.plate.mass_properties().com_build_m.z;
    let n = n_xy.max(2);
    let mut poses = Vec::with_capacity(n * n);
    for i in 0..n {
        for j in 0..n {
            let x = -s.xy_half_range_m + 2.0 * s.xy_half_range_m * i as f64 / (n - 1) as f64;
            let y = -s.xy_half_range_m + 2.0 * s.xy_half_range_m * j as f64 / (n - 1) as f64;
            let (gap, t, rz) = match (i * n + j) % 3 {
                0 => (s.nominal_gap_m, 0.0, 0.0),
                1 => (s.min_gap_m, s.max_tilt_rad, s.max_rz_rad),
                _ => (s.max_gap_m, -s.max_tilt_rad, -s.max_rz_rad),
            };
            poses.push(Pose::from_array([x, y, com_z + gap, t, -t, rz]));
        }
    }
    poses
}

/// Rank check of M^r at one pose: every single coil removed in turn, and the levitation currents.
pub fn rank_entry(model: &DirectModel, pose: &Pose, threads: usize) -> Result<RankEntry, String> {
    let am = model.active_matrices(pose, threads)?;
    let mr = &am.mr;
    let n = mr.ncols();
    let sigma_all = singular_values(mr);
    let mut scaled = mr.clone();
    for r in 3..6 {
        for c in 0..n {
            scaled[(r, c)] /= TORQUE_SCALE_M;
        }
    }
    let sigma_scaled = singular_values(&scaled);
    let (mut raw_min, mut worst) = (f64::INFINITY, (f64::INFINITY, 0));
    for k in 0..n {
        let s_raw = singular_values(&mr.clone().remove_column(k));
        raw_min = raw_min.min(s_raw.last().copied().unwrap_or(0.0));
        let s = singular_values(&scaled.clone().remove_column(k));
        let smin = s.last().copied().unwrap_or(0.0);
        if smin < worst.0 {
            worst = (smin, k + 1);
        }
    }
    let weight_n = model.geometry().plate.mass_properties().mass_kg * GRAVITY_M_S2;
    let i = minimum_norm_currents(mr, &[0.0, 0.0, weight_n, 0.0, 0.0, 0.0])?;
    Ok(RankEntry {
        pose: *pose,
        sigma_min_all: sigma_all.last().copied().unwrap_or(0.0),
        sigma_min_drop_one: raw_min,
        worst_dropped_amplifier: worst.1,
        sigma_max_scaled: sigma_scaled[0],
        sigma_min_drop_one_scaled: worst.0,
        levitation_peak_a: i.iter().fold(0.0, |a: f64, v| a.max(v.abs())),
    })
}
