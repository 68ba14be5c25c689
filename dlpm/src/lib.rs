//! Physics and control of the double layer planar motor (DLPM), with no FMI in it: the plant
//! (electromagnetics, modal mechanics, interferometers) and the controller (estimation,
//! trajectory, feedback, feedforward, overactuated commutation) that the FMUs wrap.
//!
//! Equation numbers `(n)`, tables and figures refer to I. Proimadis, C. H. H. M. Custers,
//! R. Tóth, J. W. Jansen, H. Butler, E. A. Lomonova and P. M. J. Van den Hof, "Active Deformation
//! Control for a Magnetically Levitated Planar Motor Mover", IEEE Transactions on Industry
//! Applications, vol. 58, no. 1, 2022; section numbers `§n` to the project's design reference,
//! `docs/design.md`.
//!
//! Layout, one concern per folder:
//! - [`geometry`]: the magnet plate, the coil array and its switching, the stroke, the pose;
//! - [`em`]: magnet field, direct force model, coupling tables, Γ(q) of the active coils;
//! - [`mechanics`]: the flexible plate's modal model and its updating, the rigid body, the
//!   exact propagation over a step;
//! - [`metrology`]: the interferometers and the pose estimation from them;
//! - [`control`]: trajectory, feedback, commutation, learned feedforward, the controller's sample;
//! - [`plant`] and [`closed_loop`]: where the pieces meet, the plant of the plant FMU and the
//!   two in one process; [`config`] and [`rng`]: configuration files and seeded noise;
//!   [`shared`]: read-only data shared by the instances in one process.
//!
//! Frames: stator/coil frame C (z up, top of the coil array at z = 0); plate frame T at the
//! plate's centre of mass. Pose q_r = [x y z χ ψ ζ] (4): metres and (small) radians.
pub mod closed_loop;
pub mod config;
pub mod control;
pub mod em;
pub mod geometry;
pub mod mechanics;
pub mod metrology;
pub mod plant;
pub mod rng;
pub mod shared;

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
