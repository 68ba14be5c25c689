//! Physics and control of the double layer planar motor (DLPM), with no FMI in it.
//!
//! Equation numbers `(n)` refer to Proimadis et al., "Active Deformation Control for a
//! Magnetically Levitated Planar Motor Mover", IEEE Trans. Ind. Appl. 58(1), 2022
//! (`../shared/paper/`), and section numbers `§n` to `DESIGN.md`.
//!
//! Frames: stator/coil frame C (z up, top of the coil array at z = 0); plate frame T at the
//! plate's centre of mass. Pose q_r = [x y z χ ψ ζ] (4): metres and (small) radians.
pub mod actuation;
pub mod cli_closed_loop;
pub mod cli_controller;
pub mod cli_em;
pub mod cli_ilc;
pub mod closed_loop;
pub mod commutation;
pub mod config;
pub mod controller;
pub mod coupling;
pub mod estimation;
pub mod feedback;
pub mod field;
pub mod force;
pub mod geometry;
pub mod learning;
pub mod plant;
pub mod plate;
pub mod propagation;
pub mod rigid_body;
pub mod rng;
pub mod sensors;
pub mod trajectory;

/// FMI unit names of the pose q_r = [x y z χ ψ ζ], eq. (4).
pub const POSE_UNITS: [&str; 6] = ["m", "m", "m", "rad", "rad", "rad"];
/// Readable names of the pose components, eq. (4).
pub const POSE_NAMES: [&str; 6] = [
    "x",
    "y",
    "z",
    "rotation chi about x",
    "rotation psi about y",
    "rotation zeta about z",
];
/// FMI unit names of the wrench W = [Fx Fy Fz τx τy τz], eq. (1).
pub const WRENCH_UNITS: [&str; 6] = ["N", "N", "N", "N.m", "N.m", "N.m"];
/// Readable names of the wrench components, eq. (1).
pub const WRENCH_NAMES: [&str; 6] = [
    "Fx",
    "Fy",
    "Fz",
    "torque about x",
    "torque about y",
    "torque about z",
];
