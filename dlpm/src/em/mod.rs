//! Electromagnetics: from coil currents to the wrench and modal forces on the magnet plate.
//!
//! - [`field`]: the analytic flux density of one uniformly magnetised cuboid magnet;
//! - [`force`]: the direct ("reference") force model, the Lorentz integral over each coil's
//!   conductor against every magnet, M^M(q) of eq. (7) and M^r(q) of eq. (2);
//! - [`coupling`]: the coupling tables that sample the direct model per coil type on a grid and
//!   interpolate it at run time (build, lookup, cache);
//! - [`amplifiers`]: the current amplifiers and their multiplexers, from set-points to the
//!   currents the coils carry;
//! - [`actuation`]: Γ(q) of the active coils, one column [W; F_f] per amplifier, eqs. (2), (9)
//!   and (10), from the tables.
pub mod actuation;
pub mod amplifiers;
pub mod coupling;
pub mod field;
pub mod force;
