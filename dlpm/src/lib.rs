//! Physics and control of the double layer planar motor (DLPM), with no FMI in it.
//!
//! Equation numbers `(n)` refer to Proimadis et al., "Active Deformation Control for a
//! Magnetically Levitated Planar Motor Mover", IEEE Trans. Ind. Appl. 58(1), 2022
//! (`../shared/paper/`), and section numbers `§n` to `DESIGN.md`.
//!
//! Frames: stator/coil frame C (z up, top of the coil array at z = 0); plate frame T at the
//! plate's centre of mass. Pose q_r = [x y z χ ψ ζ] (4): metres and (small) radians.
pub mod cli_controller;
pub mod cli_em;
pub mod commutation;
pub mod coupling;
pub mod feedback;
pub mod field;
pub mod force;
pub mod geometry;
pub mod plate;
pub mod propagation;
pub mod rigid_body;
pub mod rng;
pub mod sensors;
pub mod trajectory;
