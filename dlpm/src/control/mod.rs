//! The controller: from the nine readings to the 40 amplifier currents, once per sample.
//!
//! - [`trajectory`]: the fourth-order point-to-point move and its derivatives;
//! - [`feedback`]: the decentralised PID loops of the six rigid-body DOFs and their
//!   feedforward, giving the wrench demand Ŵ of eqs. (5) and (10);
//! - [`commutation`]: the minimum-norm currents that realise [Ŵ; F̂_f] through Γ̂_ext,
//!   eqs. (5)–(6) and the overactuated (10)–(13);
//! - [`learning`]: the learned feedforward of a repeated move (iterative learning control);
//! - [`controller`]: the controller's sample, estimation to currents, and its configuration.
pub mod commutation;
pub mod controller;
pub mod feedback;
pub mod learning;
pub mod trajectory;
