//! The direct ("reference") electromagnetic force model (docs/design.md §3.3): force per ampere on
//! every magnet from every coil, assembled into M^M(q) (3·n_M × n_c) of eq. (7) and
//! M^r(q) = T(q)·M^M(q) (6 × n_c) of eq. (2), for the active coil set at pose q.
//!
//! Physics. The force on coil c is F_c = ∫ J × B_magnets dV over its conductor volume (J =
//! N·i/(w·h) along the conductor); by Newton's third law (the field of the coil acting on the
//! rigid magnets) the force on the magnets is −F_c, split magnet by magnet: f_jc = −∫ J × B_j dV
//! with B_j the analytic field of magnet j alone (`crate::em::field`). Torques on individual
//! magnets are neglected, as in the paper; each magnet's force acts at its centre, so the wrench
//! about the centre of mass is W = Σ_j [f_j; r_j × f_j] with r_j = R(q)·p_j the lever arm of
//! magnet j (p_j its centre in the plate frame) — that linear map is T(q) of eq. (2).
//!
//! Quadrature. Each coil is split into segments (straight bundles cut to ≤ `segment_max_m`
//! along the conductor, and four quarter-annulus corners). A segment is integrated with a
//! composite Gauss–Legendre rule of `order` points per panel and direction; the panel size is
//! chosen per (segment, magnet) pair from the distance d between them: the smallest panels
//! (`panel_min_m`) for the magnets right above the segment, panels doubled each time d allows
//! (panel ≤ 2·η·d, η = `admissibility`), and a single panel with 2 points per direction for
//! magnets farther than `far_factor` segment sizes. For an integrand analytic within distance d
//! of a panel of half-size L ≤ η·d, the Gauss–Legendre error falls like ρ^(−2n) with
//! ρ = η⁻¹ + √(η⁻² + 1) (Bernstein ellipse), i.e. geometric convergence in the order n; every
//! magnet is always included (no truncation). The convergence table is printed by the test
//! `quadrature_order_convergence_table` and copied in docs/electromagnetics.md.
//!
//! Threading: `DirectModel` is immutable after construction (Send + Sync); every evaluation takes
//! `&self` and its own output buffers, so it can be called from many threads at once.

mod direct;
mod quadrature;
mod rank;

pub use direct::*;
pub use quadrature::*;
pub use rank::*;

#[cfg(test)]
mod tests;
