//! Metrology: what the interferometers read of the plate, and the pose estimated from it.
//!
//! - [`sensors`]: the nine laser interferometers (and the auxiliary grid of z beams) of the
//!   output equation (3), exact ray–mirror intersections with the plate's deformation and noise;
//! - [`estimation`]: the inverse, the rigid pose q̂_r (and optionally the first flexible modes
//!   q̂_f) from the nine readings by geometric least squares;
//! - [`offset_sensor`]: the eddy-current reading of the stator's offset from the metrology
//!   frame, which the commutation pose needs;
//! - [`suspension`]: the metrology frame's sway on its air mounts, which moves that offset.
pub mod estimation;
pub mod offset_sensor;
pub mod sensors;
pub mod suspension;
