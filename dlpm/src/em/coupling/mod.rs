//! Coupling tables (docs/design.md §3.3): per coil type (top layer, bottom layer), the
//! wrench per ampere of eq. (2) (one column of M^r = T·M^M) and the modal force per ampere of
//! eq. (9) (one column of Φ_f^Iᵀ M^M), as functions of the coil centre's position
//! Δ = (Δx, Δy, Δz) relative to the plate's centre of mass (plate frame T, zero rotation).
//!
//! Build. The force on one magnet depends only on its type (size, 45° orientation, axis of
//! polarisation: main ±z, Halbach ±û, ±v̂) and on the relative position d = c − p_j; it is
//! linear in the polarisation, so a −z magnet sees minus the +z force. The table grid spacing
//! divides the magnet lattice (τ_p/10 = 2.5 mm for τ_p = 25 mm) and every magnet of a type sits
//! on the same sub-lattice, so at every table node c the offsets c − p_j of all 281 magnets are
//! nodes of a per-type pair lattice. The pair lattice is evaluated with the direct model
//! (`DirectModel::force_on_magnet`, the rule of `forces_on_magnets`), then each table node is
//! the exact sum Σ_j s_j f_t(c − p_j): no interaction range is truncated and no pair value is
//! interpolated, so the nodes equal the direct model to rounding. Torques use the lever arms
//! p_j (eq. (2)), modal forces the rows of Φ_f^I at the magnet centres (eq. (9)).
//!
//! Interpolation: cubic Hermite per axis with node derivatives from central differences
//! (one-sided second-order differences at the ends), tensor product in x, y, z: C¹ across cells,
//! error O(h³).
//!
//! Cache: postcard payload framed by magic, key, length and a checksum (`shared::frame`), written to a
//! temporary file and renamed, so that a concurrent writer or a truncated file is never read as
//! valid; a bad file is rebuilt.

mod build;
mod cache;
mod lookup;

pub use build::*;
pub use cache::*;
pub use lookup::*;

#[cfg(test)]
mod tests;

#[cfg(test)]
mod timing;
