//! Mechanics of the levitated magnet plate: its rigid-body motion and its flexible modes, and
//! their exact propagation over a step (paper eq. (3) and (4)).
//!
//! - [`plate`]: the free–free laminated plate, its Ritz modal model, the updating to the
//!   measured frequencies of Table I, and the mode shapes at forces' and sensors' points;
//! - [`rigid_body`]: mass properties, the rotation R(q) and the rigid-body equations of motion;
//! - [`propagation`]: the exact zero-order-hold step of the rigid body and of each mode.
pub mod plate;
pub mod propagation;
pub mod rigid_body;
