//! The coil array (§3.2): 160 rectangular coils in two layers and four quadrants, 40
//! single-phase amplifiers behind 4:1 multiplexers, and the switching rule that picks, per
//! amplifier, the coil copy nearest the plate (the n_c = 40 active coils of eqs. (2), (7)).
//!
//! Numbering: coil id = 40·(quadrant − 1) + amplifier, 1..160. Amplifier k ∈ 1..20 is a top
//! layer coil (conductors along x), 21..40 a bottom layer coil (conductors along y). Within a
//! quadrant and layer, k − offset = 4·(index across the conductors) + (index along them) + 1.
//! Quadrants 1..4 cover (+,+), (−,+), (−,−), (+,−) and are translated copies of each other, so
//! copies of one amplifier's coil sit 350 mm apart in x and/or y.
//!
//! Positive current circulates counter-clockwise seen from +z.

use super::{check_finite, check_positive, Pose};
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Layer {
    Top,
    Bottom,
}

impl Layer {
    pub fn name(&self) -> &'static str {
        match self {
            Layer::Top => "top",
            Layer::Bottom => "bottom",
        }
    }
}

/// Direction of a coil's long (force-producing) conductors.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Axis {
    X,
    Y,
}

impl Axis {
    pub fn name(&self) -> &'static str {
        match self {
            Axis::X => "x",
            Axis::Y => "y",
        }
    }
}

/// One coil: four straight bundles of rectangular cross section joined by quarter-annulus
/// corners (inner radius `corner_inner_radius_m`, outer radius that plus the bundle width), so
/// that the current density N·i/(width·height) is divergence-free. Stator frame C.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Coil {
    /// 1..160, = 40·(quadrant − 1) + amplifier.
    pub id: usize,
    pub layer: Layer,
    /// 1..4.
    pub quadrant: usize,
    /// 1..40.
    pub amplifier: usize,
    /// Centre of the coil's volume (m).
    pub center_m: [f64; 3],
    /// Outer size along x and y (m).
    pub outer_x_m: f64,
    pub outer_y_m: f64,
    /// Bundle width in the plane (m) and height (m).
    pub bundle_width_m: f64,
    pub height_m: f64,
    /// N (–).
    pub turns: f64,
    pub conductor_axis: Axis,
    /// Inner radius of the corners (m); 0 gives quarter discs.
    pub corner_inner_radius_m: f64,
}

/// The parameters that generate the reference array (docs/design.md §3.2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoilArrayDesign {
    /// Coils per quadrant and layer across the conductors, and along them.
    pub n_across: usize,
    pub n_along: usize,
    /// Pitch across the conductors (m): 70 mm = 2.8 τ_p, five phases 72° apart.
    pub pitch_across_m: f64,
    /// Pitch along the conductors (m).
    pub pitch_along_m: f64,
    /// Outer size across the conductors (m): bundle centre lines one pole pitch apart.
    pub outer_across_m: f64,
    /// Outer size along the conductors (m).
    pub outer_along_m: f64,
    pub bundle_width_m: f64,
    pub bundle_height_m: f64,
    pub turns: f64,
    pub corner_inner_radius_m: f64,
    /// Top of the top layer and of the bottom layer (m, stator frame).
    pub top_layer_top_z_m: f64,
    pub bottom_layer_top_z_m: f64,
}

impl CoilArrayDesign {
    pub fn reference() -> Self {
        CoilArrayDesign {
            n_across: 5,
            n_along: 4,
            pitch_across_m: 0.070,
            pitch_along_m: 0.0875,
            outer_across_m: 0.035,
            outer_along_m: 0.080,
            bundle_width_m: 0.010,
            bundle_height_m: 0.008,
            turns: 200.0,
            corner_inner_radius_m: 0.0,
            top_layer_top_z_m: 0.0,
            bottom_layer_top_z_m: -0.0085,
        }
    }

    /// Side of one quadrant along x for the given layer (m).
    fn quadrant_extent(&self) -> (f64, f64) {
        (
            self.n_across as f64 * self.pitch_across_m,
            self.n_along as f64 * self.pitch_along_m,
        )
    }

    pub fn build(&self, amplifier_limit_a: f64) -> CoilArray {
        let per_layer = self.n_across * self.n_along;
        let n_amp = 2 * per_layer;
        let (ext_across, ext_along) = self.quadrant_extent();
        let mut coils = Vec::with_capacity(4 * n_amp);
        for quadrant in 1..=4usize {
            for (layer_idx, layer) in [Layer::Top, Layer::Bottom].into_iter().enumerate() {
                // Quadrant sides: along x the top layer spans n_along·pitch_along, etc.
                let (ext_x, ext_y) = match layer {
                    Layer::Top => (ext_along, ext_across),
                    Layer::Bottom => (ext_across, ext_along),
                };
                let (ox, oy) = match quadrant {
                    1 => (0.0, 0.0),
                    2 => (-ext_x, 0.0),
                    3 => (-ext_x, -ext_y),
                    _ => (0.0, -ext_y),
                };
                let z_top = match layer {
                    Layer::Top => self.top_layer_top_z_m,
                    Layer::Bottom => self.bottom_layer_top_z_m,
                };
                for a in 0..self.n_across {
                    for l in 0..self.n_along {
                        let along = (l as f64 + 0.5) * self.pitch_along_m;
                        let across = (a as f64 + 0.5) * self.pitch_across_m;
                        let (cx, cy, sx, sy, axis) = match layer {
                            Layer::Top => (
                                along,
                                across,
                                self.outer_along_m,
                                self.outer_across_m,
                                Axis::X,
                            ),
                            Layer::Bottom => (
                                across,
                                along,
                                self.outer_across_m,
                                self.outer_along_m,
                                Axis::Y,
                            ),
                        };
                        let amplifier = layer_idx * per_layer + a * self.n_along + l + 1;
                        coils.push(Coil {
                            id: (quadrant - 1) * n_amp + amplifier,
                            layer,
                            quadrant,
                            amplifier,
                            center_m: [ox + cx, oy + cy, z_top - 0.5 * self.bundle_height_m],
                            outer_x_m: sx,
                            outer_y_m: sy,
                            bundle_width_m: self.bundle_width_m,
                            height_m: self.bundle_height_m,
                            turns: self.turns,
                            conductor_axis: axis,
                            corner_inner_radius_m: self.corner_inner_radius_m,
                        });
                    }
                }
            }
        }
        coils.sort_by_key(|c| c.id);
        CoilArray {
            design: self.clone(),
            n_amplifiers: n_amp,
            amplifier_limit_a,
            coils,
        }
    }
}

/// The coil array as data (stator frame C).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoilArray {
    pub design: CoilArrayDesign,
    /// Number of amplifiers n_c (40): the number of active coils.
    pub n_amplifiers: usize,
    /// Peak current an amplifier can deliver (A). 10 A is a typical linear power amplifier for
    /// 200-turn coils of this size (≈ 2.5 Ω); levitation needs ≈ 2 A, see the docs.
    pub amplifier_limit_a: f64,
    /// Sorted by id; `coils[id − 1].id == id`.
    pub coils: Vec<Coil>,
}

impl CoilArray {
    pub fn reference() -> Self {
        CoilArrayDesign::reference().build(10.0)
    }

    /// The coil with this id (1-based), if any.
    pub fn coil(&self, id: usize) -> Option<&Coil> {
        self.coils.iter().find(|c| c.id == id)
    }

    /// The multiplexer: the coil amplifier `amplifier` (1..n_c) drives when set to `quadrant`.
    pub fn coil_for(&self, amplifier: usize, quadrant: usize) -> Option<&Coil> {
        self.coils
            .iter()
            .find(|c| c.amplifier == amplifier && c.quadrant == quadrant)
    }

    /// Switching rule: for every amplifier 1..n_c (in that order) the coil copy whose centre is
    /// nearest, in x–y, the plate's centre of mass (ties: lowest quadrant). Returns coil ids.
    pub fn active_coils(&self, pose: &Pose) -> Vec<usize> {
        let mut best: Vec<Option<(f64, usize)>> = vec![None; self.n_amplifiers];
        for c in &self.coils {
            let d2 = (c.center_m[0] - pose.x_m).powi(2) + (c.center_m[1] - pose.y_m).powi(2);
            let slot = &mut best[c.amplifier - 1];
            match slot {
                Some((bd, _)) if *bd <= d2 => {}
                _ => *slot = Some((d2, c.id)),
            }
        }
        best.into_iter().flatten().map(|(_, id)| id).collect()
    }

    /// The `sel[1..40]` vector of docs/design.md §5 (quadrant per amplifier) for a pose.
    pub fn selection(&self, pose: &Pose) -> Vec<usize> {
        self.active_coils(pose)
            .iter()
            .filter_map(|id| self.coil(*id).map(|c| c.quadrant))
            .collect()
    }

    pub fn validate(&self) -> Result<(), String> {
        check_positive("coils.amplifier_limit_a", self.amplifier_limit_a)?;
        if self.n_amplifiers == 0 {
            return Err("coils.n_amplifiers: expected > 0, got 0".into());
        }
        for (k, c) in self.coils.iter().enumerate() {
            let f = |s: &str| format!("coils.coils[{k}].{s}");
            if c.id != k + 1 {
                return Err(format!(
                    "{}: expected {} (ids sorted, 1-based), got {}",
                    f("id"),
                    k + 1,
                    c.id
                ));
            }
            if c.amplifier == 0 || c.amplifier > self.n_amplifiers {
                return Err(format!(
                    "{}: expected 1..={}, got {}",
                    f("amplifier"),
                    self.n_amplifiers,
                    c.amplifier
                ));
            }
            if !(1..=4).contains(&c.quadrant) {
                return Err(format!(
                    "{}: expected 1..=4, got {}",
                    f("quadrant"),
                    c.quadrant
                ));
            }
            for a in 0..3 {
                check_finite(&f(&format!("center_m[{a}]")), c.center_m[a])?;
            }
            check_positive(&f("outer_x_m"), c.outer_x_m)?;
            check_positive(&f("outer_y_m"), c.outer_y_m)?;
            check_positive(&f("bundle_width_m"), c.bundle_width_m)?;
            check_positive(&f("height_m"), c.height_m)?;
            check_positive(&f("turns"), c.turns)?;
            if !c.corner_inner_radius_m.is_finite() || c.corner_inner_radius_m < 0.0 {
                return Err(format!(
                    "{}: expected >= 0, got {}",
                    f("corner_inner_radius_m"),
                    c.corner_inner_radius_m
                ));
            }
            let corner = c.bundle_width_m + c.corner_inner_radius_m;
            let min_outer = c.outer_x_m.min(c.outer_y_m);
            if 2.0 * corner > min_outer + 1e-12 {
                return Err(format!(
                    "{}: expected 2·(bundle_width_m + corner_inner_radius_m) <= min(outer_x_m, outer_y_m) = {min_outer}, got {}",
                    f("bundle_width_m"),
                    2.0 * corner
                ));
            }
        }
        for amp in 1..=self.n_amplifiers {
            if !self.coils.iter().any(|c| c.amplifier == amp) {
                return Err(format!(
                    "coils.coils: expected at least one coil for amplifier {amp}, got none"
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_array_has_160_coils_and_a_700_mm_stator() {
        let a = CoilArray::reference();
        a.validate().unwrap();
        assert_eq!(a.coils.len(), 160);
        let (mut lo, mut hi) = (f64::MAX, f64::MIN);
        for c in &a.coils {
            lo = lo
                .min(c.center_m[0] - 0.5 * c.outer_x_m)
                .min(c.center_m[1] - 0.5 * c.outer_y_m);
            hi = hi
                .max(c.center_m[0] + 0.5 * c.outer_x_m)
                .max(c.center_m[1] + 0.5 * c.outer_y_m);
        }
        // outermost coil edges are inside the ±350 mm stator by half the gap between coils
        assert!(
            lo > -0.350 && lo < -0.340 && hi < 0.350 && hi > 0.340,
            "{lo} {hi}"
        );
        let top = a.coils.iter().filter(|c| c.layer == Layer::Top).count();
        assert_eq!(top, 80);
        for c in &a.coils {
            let z_top = c.center_m[2] + 0.5 * c.height_m;
            match c.layer {
                Layer::Top => {
                    assert!(z_top.abs() < 1e-15 && c.conductor_axis == Axis::X && c.amplifier <= 20)
                }
                Layer::Bottom => assert!(
                    (z_top + 0.0085).abs() < 1e-15
                        && c.conductor_axis == Axis::Y
                        && c.amplifier > 20
                ),
            }
        }
    }

    #[test]
    fn coils_of_one_layer_do_not_overlap() {
        let a = CoilArray::reference();
        for (i, c) in a.coils.iter().enumerate() {
            for d in &a.coils[i + 1..] {
                if c.layer != d.layer {
                    continue;
                }
                let gx = (c.center_m[0] - d.center_m[0]).abs() - 0.5 * (c.outer_x_m + d.outer_x_m);
                let gy = (c.center_m[1] - d.center_m[1]).abs() - 0.5 * (c.outer_y_m + d.outer_y_m);
                assert!(gx > 0.0 || gy > 0.0, "coils {} and {} overlap", c.id, d.id);
            }
        }
    }

    #[test]
    fn switching_picks_one_copy_per_amplifier_within_half_a_quadrant() {
        let a = CoilArray::reference();
        for &(x, y) in &[(0.0, 0.0), (0.12, -0.07), (-0.17, 0.17), (0.03, 0.169)] {
            let pose = Pose::from_array([x, y, 0.008, 0.0, 0.0, 0.0]);
            let act = a.active_coils(&pose);
            assert_eq!(act.len(), 40);
            for (k, id) in act.iter().enumerate() {
                let c = a.coil(*id).unwrap();
                assert_eq!(c.amplifier, k + 1);
                assert!((c.center_m[0] - x).abs() <= 0.175 + 1e-12);
                assert!((c.center_m[1] - y).abs() <= 0.175 + 1e-12);
            }
            let sel = a.selection(&pose);
            for (k, q) in sel.iter().enumerate() {
                assert_eq!(a.coil_for(k + 1, *q).unwrap().id, act[k]);
            }
        }
    }

    #[test]
    fn bad_coil_values_are_rejected_naming_the_field() {
        let mut a = CoilArray::reference();
        a.coils[7].turns = -3.0;
        let e = a.validate().unwrap_err();
        assert!(
            e.contains("coils.coils[7].turns") && e.contains("-3"),
            "{e}"
        );
        let mut a = CoilArray::reference();
        a.coils[2].center_m[1] = f64::NAN;
        assert!(a
            .validate()
            .unwrap_err()
            .contains("coils.coils[2].center_m[1]"));
    }
}
