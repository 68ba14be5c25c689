//! Free–free flexible magnet plate: the modal model of paper eq. (3), Table I and Fig. 4, and the
//! mode-shape matrices Φ_f^I (forces at the magnet centres, eq. (9)) and Φ_f^O (displacements
//! at the interferometer hit points, eq. (3)). docs/design.md §3.4.
//!
//! Model: classical laminated (Kirchhoff) plate theory with membrane–bending coupling, because
//! the section (magnets below, aluminium carrier, glass mirror on top) is not symmetric about
//! its mid-plane. Fields u0, v0 (in-plane, at the reference plane z = 0 of frame T, i.e. the
//! height of the centre of mass) and w (out of plane); a material point at depth z moves by
//! (u0 − z·∂w/∂x, v0 − z·∂w/∂y, w). Rayleigh–Ritz with products of orthonormal Legendre
//! polynomials P̃_m(ξ)·P̃_n(η), m, n ≤ p, for each field; no constraints (free edges), so the
//! six rigid motions are exactly in the basis. Energies are integrated by Gauss–Legendre
//! quadrature, exact for these polynomial integrands.
//!
//! What breaks the square's symmetry (docs/design.md §3.4 "Beware of symmetry"): the two side
//! mirrors on the +x and +y faces are Euler–Bernoulli bars rigidly bonded along the edges
//! (axial/bending stiffness about their own offset section, St-Venant torsion, full
//! translational mass of their cross-section), and the optional corner point mass of §3.7.
//!
//! Eigenproblem: K φ = ω² M φ (generalised, symmetric) solved with faer: Cholesky M = L·Lᵀ,
//! the six analytic rigid modes deflated exactly by a QR of Lᵀ·R, then the symmetric eigen
//! decomposition of the reduced L⁻¹KL⁻ᵀ. Flexible modes are mass-normalised (Φᵀ M Φ = I).
//!
//! Model updating to Table I (`Updating`): (1) one global stiffness factor (an effective
//! modulus of the bonded stack; mode shapes unchanged) fitted in the least-squares sense to the
//! logarithms of the four measured frequencies, (2) the remaining per-mode residual of modes
//! 1–4 removed by replacing ω_k with the measured value, modes 5..n_f scaled by mode 4's factor
//! so the spacing above the controlled band is the model's. Computed on the nominal plate (no
//! corner mass, modulus factor 1) and applied unchanged to a perturbed plate, so §3.7's errors
//! survive the update.
//!
//! Units: SI (m, Pa, kg/m³, rad/s). Frames: G (spec, planform centre, z = 0 at the magnets'
//! bottom face) and T (origin at the centre of mass, parallel to G); all public evaluation
//! points are in T.

mod model;
mod ritz;
mod shapes;
mod spec;
mod updating;

pub use model::*;
pub use ritz::*;
pub use shapes::*;
pub use spec::*;
pub use updating::*;

#[cfg(test)]
mod tests;
