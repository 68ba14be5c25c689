//! Metrology: what the interferometers read of the plate, and the pose estimated from it.
//!
//! - [`sensors`]: the nine laser interferometers (and the auxiliary grid of z beams) of the
//!   output equation (3), exact ray–mirror intersections with the plate's deformation and noise;
//! - [`estimation`]: the inverse, the rigid pose q̂_r (and optionally the first flexible modes
//!   q̂_f) from the nine readings by geometric least squares.
pub mod estimation;
pub mod sensors;
