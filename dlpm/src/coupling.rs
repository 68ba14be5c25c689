//! Coupling tables (issue 5, DESIGN.md §3.3): per coil type (top layer, bottom layer), the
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
//! Cache: postcard payload framed by magic, key, length and an FNV-1a checksum, written to a
//! temporary file and renamed, so that a concurrent writer or a truncated file is never read as
//! valid; a bad file is rebuilt.

use crate::force::{DirectModel, Quadrature};
use crate::geometry::{Geometry, Layer, Pose};
use crate::plate::{PlateModel, PlateSpec};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Number of wrench outputs [Fx Fy Fz τx τy τz] (N/A, N·m/A).
pub const N_WRENCH: usize = 6;
/// Cache file format version: bump when the table layout or the build changes.
const FORMAT_VERSION: u64 = 2;
const MAGIC: &[u8; 8] = b"DLPMCPL2";
/// Pair-lattice (stage 1) file format version and magic.
const PAIR_FORMAT_VERSION: u64 = 1;
const PAIR_MAGIC: &[u8; 8] = b"DLPMPAR1";

/// Grid of the tables. The xy spacing must divide the magnet lattice (`build` checks it).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TableSpec {
    /// Node spacing in Δx and Δy, m (default τ_p/12 = 2.083 mm: 24 nodes per 50 mm period).
    pub spacing_xy_m: f64,
    /// Node spacing in Δz, m.
    pub spacing_z_m: f64,
    /// Half range of Δx and Δy, m; `None`: the active-coil window (half a quadrant) widened
    /// by the yaw limit, so that every active coil at every pose of the stroke is inside.
    pub xy_half_range_m: Option<f64>,
    /// Gap range (m) of the table; `None`: the stroke's [min, max] gap widened by the height
    /// change that the tilt limits make at the window's edge.
    pub gap_range_m: Option<[f64; 2]>,
}

impl Default for TableSpec {
    fn default() -> Self {
        TableSpec {
            spacing_xy_m: 0.025 / 12.0,
            spacing_z_m: 0.0004,
            xy_half_range_m: None,
            gap_range_m: None,
        }
    }
}

/// Regular 3-D grid: node (i, j, k) at (x0 + i·hx, y0 + j·hy, z0 + k·hz), m.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Grid3 {
    pub origin_m: [f64; 3],
    pub spacing_m: [f64; 3],
    pub n: [usize; 3],
}

impl Grid3 {
    pub fn upper_m(&self, axis: usize) -> f64 {
        self.origin_m[axis] + self.spacing_m[axis] * (self.n[axis] - 1) as f64
    }
    pub fn n_nodes(&self) -> usize {
        self.n[0] * self.n[1] * self.n[2]
    }
}

/// Outputs of one node, padded to 16 f32: one 64-byte cache line, aligned, so that a lookup
/// touches 64 lines and the accumulation is a fixed-size loop the compiler turns into SSE2.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[repr(C, align(64))]
pub struct NodeBlock(pub [f32; BLOCK]);

/// Outputs per node block (16 f32 = 64 bytes).
pub const BLOCK: usize = 16;

/// One coil type's table: outputs [Fx Fy Fz τx τy τz F_f1 … F_fnf] per ampere at every node,
/// node-major (x fastest, then y, then z); a node is `blocks_per_node` = ⌈n_out/16⌉ blocks of
/// 16 f32, the padding zero. f32: 7 significant digits, far below the 0.2 % budget.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CouplingTable {
    pub layer: Layer,
    pub grid: Grid3,
    pub n_out: usize,
    pub blocks_per_node: usize,
    pub values: Vec<NodeBlock>,
    /// max |output| over the nodes (N/A, N·m/A), the "peak" of each output.
    pub peak: Vec<f64>,
}

/// Hermite weights on the 4-node window starting at `start` for coordinate u (in cells).
#[inline]
fn axis_weights(u: f64, n: usize) -> (usize, [f64; 4]) {
    // truncation, not floor(): floor is a libm call without SSE4.1 (x86_64 baseline), and for
    // u < 0 (within the tolerance) both give cell 0 after the clamp
    let i = (u as isize).clamp(0, n as isize - 2) as usize;
    let t = u - i as f64;
    let (t2, t3) = (t * t, t * t * t);
    let h00 = 2.0 * t3 - 3.0 * t2 + 1.0;
    let h10 = t3 - 2.0 * t2 + t;
    let h01 = -2.0 * t3 + 3.0 * t2;
    let h11 = t3 - t2;
    if i >= 1 && i + 2 < n {
        // interior cell: central differences at both ends, the window starts at i − 1; the
        // same sums in the same order as the general path below (bit-identical weights)
        return (
            i - 1,
            [h10 * -0.5, h00 + h11 * -0.5, h01 + h10 * 0.5, h11 * 0.5],
        );
    }
    let start = i.saturating_sub(1).min(n - 4);
    let mut w = [0.0; 4];
    w[i - start] += h00;
    w[i + 1 - start] += h01;
    // h·f'(k) as a stencil on the window
    let deriv = |k: usize, coef: f64, w: &mut [f64; 4]| {
        if k == 0 {
            w[0] += coef * -1.5;
            w[1] += coef * 2.0;
            w[2] += coef * -0.5;
        } else if k == n - 1 {
            w[k - start] += coef * 1.5;
            w[k - 1 - start] += coef * -2.0;
            w[k - 2 - start] += coef * 0.5;
        } else {
            w[k + 1 - start] += coef * 0.5;
            w[k - 1 - start] += coef * -0.5;
        }
    };
    deriv(i, h10, &mut w);
    deriv(i + 1, h11, &mut w);
    (start, w)
}

/// Window of one lookup: first node per axis and the 4 Hermite weights per axis.
struct Window {
    starts: [usize; 3],
    ws: [[f64; 4]; 3],
}

impl CouplingTable {
    /// Outputs per ampere at Δ (m, plate frame), written into `out` (length n_out). Err when Δ
    /// is outside the grid (beyond a 1e-9 m tolerance), naming the axis.
    pub fn eval(&self, delta_m: &[f64; 3], out: &mut [f64]) -> Result<(), String> {
        if out.len() != self.n_out {
            return Err(format!(
                "coupling eval out: expected length {}, got {}",
                self.n_out,
                out.len()
            ));
        }
        let w = self.window(delta_m)?;
        self.accumulate(&w, out);
        Ok(())
    }

    fn window(&self, delta_m: &[f64; 3]) -> Result<Window, String> {
        let g = &self.grid;
        let mut w = Window {
            starts: [0; 3],
            ws: [[0.0; 4]; 3],
        };
        for a in 0..3 {
            let x = delta_m[a];
            if !(x >= g.origin_m[a] - 1e-9 && x <= g.upper_m(a) + 1e-9) {
                return Err(format!(
                    "coupling table ({}) Δ{}: expected in [{}, {}] m, got {x}",
                    self.layer.name(),
                    ["x", "y", "z"][a],
                    g.origin_m[a],
                    g.upper_m(a)
                ));
            }
            let u = (x - g.origin_m[a]) / g.spacing_m[a];
            (w.starts[a], w.ws[a]) = axis_weights(u, g.n[a]);
        }
        Ok(w)
    }

    /// Σ over the 4×4×4 window of w_x·w_y·w_z·node, in f32 (64 terms: ~1e-6 relative). The 4
    /// x-nodes of a row are contiguous (4 cache lines); one slice per row, no per-node checks.
    fn accumulate(&self, w: &Window, out: &mut [f64]) {
        let (g, bpn) = (&self.grid, self.blocks_per_node);
        let wx: [f32; 4] = w.ws[0].map(|v| v as f32);
        if bpn == 1 {
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx512f") {
                // SAFETY: the CPU has AVX-512F (checked just above).
                let acc = unsafe { self.accumulate_one_block_avx512(w) };
                for (o, a) in out.iter_mut().zip(&acc) {
                    *o = *a as f64;
                }
                return;
            }
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx") {
                // SAFETY: the CPU has AVX (checked just above).
                let acc = unsafe { self.accumulate_one_block_avx(w) };
                for (o, a) in out.iter_mut().zip(&acc) {
                    *o = *a as f64;
                }
                return;
            }
            let acc = self.accumulate_one_block(w);
            for (o, a) in out.iter_mut().zip(&acc) {
                *o = *a as f64;
            }
            return;
        }
        for b in 0..bpn {
            let mut acc = [0f32; BLOCK];
            for (kz, wz) in w.ws[2].iter().enumerate() {
                for (ky, wy) in w.ws[1].iter().enumerate() {
                    let wzy = (wz * wy) as f32;
                    let row =
                        ((w.starts[2] + kz) * g.n[1] + w.starts[1] + ky) * g.n[0] + w.starts[0];
                    let nodes = &self.values[row * bpn..(row + 4) * bpn];
                    for (kx, wxk) in wx.iter().enumerate() {
                        let v = &nodes[kx * bpn + b].0;
                        let wk = wzy * wxk;
                        for l in 0..BLOCK {
                            acc[l] += wk * v[l];
                        }
                    }
                }
            }
            let lo = b * BLOCK;
            let hi = (lo + BLOCK).min(self.n_out);
            for (o, a) in out[lo..hi].iter_mut().zip(&acc) {
                *o = *a as f64;
            }
        }
    }

    /// The reference case (n_out ≤ 16, one block per node): per row Σ_x w_x·v first (the x
    /// weights stay in registers), then one multiply by w_z·w_y; no index arithmetic per node.
    #[inline(always)]
    fn accumulate_one_block(&self, w: &Window) -> [f32; BLOCK] {
        let g = &self.grid;
        let wx: [f32; 4] = w.ws[0].map(|v| v as f32);
        let mut acc = [0f32; BLOCK];
        for (kz, wz) in w.ws[2].iter().enumerate() {
            let plane = (w.starts[2] + kz) * g.n[1] + w.starts[1];
            for (ky, wy) in w.ws[1].iter().enumerate() {
                let wzy = (wz * wy) as f32;
                let row = (plane + ky) * g.n[0] + w.starts[0];
                let Some([n0, n1, n2, n3]) = self.values.get(row..row + 4) else {
                    continue; // unreachable: the window is inside the grid
                };
                // indexed on purpose: this form becomes mulps/addps, the iterator form
                // (clippy's suggestion) stayed scalar mulss/addss (checked in the
                // disassembly, 2.5× slower)
                #[allow(clippy::needless_range_loop)]
                for l in 0..BLOCK {
                    let r = wx[0] * n0.0[l] + wx[1] * n1.0[l] + wx[2] * n2.0[l] + wx[3] * n3.0[l];
                    acc[l] += wzy * r;
                }
            }
        }
        acc
    }

    /// [`Self::accumulate_one_block`] compiled for AVX: 8 lanes per instruction instead of
    /// SSE2's 4. The same multiplies and adds per lane in the same order, and Rust never fuses
    /// a multiply and an add, so the result is bit-identical to the SSE2 path (tested): the
    /// numbers do not depend on the machine.
    ///
    /// # Safety
    /// The CPU must support AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn accumulate_one_block_avx(&self, w: &Window) -> [f32; BLOCK] {
        self.accumulate_one_block(w)
    }

    /// [`Self::accumulate_one_block`] compiled for AVX-512F: a node's 16 f32 are one 512-bit
    /// register, so each term is one multiply and one add for the whole node. Bit-identical to
    /// the SSE2 and AVX paths for the same reason (same operations per lane, same order, no
    /// fused multiply-add; tested).
    ///
    /// # Safety
    /// The CPU must support AVX-512F.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    unsafe fn accumulate_one_block_avx512(&self, w: &Window) -> [f32; BLOCK] {
        self.accumulate_one_block(w)
    }

    /// Asks the cache for the lines of a window (a hint: no effect on the result).
    #[inline]
    fn prefetch(&self, w: &Window) {
        #[cfg(target_arch = "x86_64")]
        {
            let (g, bpn) = (&self.grid, self.blocks_per_node);
            for kz in 0..4 {
                for ky in 0..4 {
                    let row =
                        ((w.starts[2] + kz) * g.n[1] + w.starts[1] + ky) * g.n[0] + w.starts[0];
                    for line in &self.values[row * bpn..(row + 4) * bpn] {
                        // SAFETY: a prefetch never faults and reads nothing; the pointer is a
                        // valid element of `values` (SSE is part of the x86_64 baseline).
                        unsafe {
                            std::arch::x86_64::_mm_prefetch(
                                line as *const NodeBlock as *const i8,
                                std::arch::x86_64::_MM_HINT_T0,
                            )
                        };
                    }
                }
            }
        }
    }

    /// Output `o` of node `i` (node-major index), as stored.
    pub fn node_value(&self, i: usize, o: usize) -> f32 {
        self.values[i * self.blocks_per_node + o / BLOCK].0[o % BLOCK]
    }
}

/// Both coil types' tables and the key of everything they depend on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CouplingTables {
    pub key: u64,
    pub n_flexible: usize,
    pub top: CouplingTable,
    pub bottom: CouplingTable,
}

/// FNV-1a, 64 bit: the cache key and the payload checksum (not cryptographic; it detects
/// truncation and corruption, and distinguishes configurations).
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= *b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Hash of everything the pair lattices (stage 1) depend on: the geometry (magnet types,
/// lattice, coils, stroke: it fixes the grid), the quadrature, the table spec, the format.
/// Not the plate model and not the magnet errors: those enter in stage 2 only.
pub fn pair_key_of(
    geometry: &Geometry,
    quadrature: &Quadrature,
    spec: &TableSpec,
) -> Result<u64, String> {
    let g = serde_json::to_string(geometry).map_err(|e| format!("geometry: {e}"))?;
    let t = serde_json::to_string(spec).map_err(|e| format!("table spec: {e}"))?;
    let text = format!("pairs v{PAIR_FORMAT_VERSION}|{g}|{quadrature:?}|{t}");
    Ok(fnv1a64(text.as_bytes()))
}

/// Hash of everything the final tables depend on: the pair key, the plate spec (mode shapes
/// Φ_f^I), the magnet errors (`None` or nominal errors: "nominal") and the format version.
/// Needs no `DirectModel` or `PlateModel` (≈ 0.1 ms: a JSON of the geometry), so an FMU can
/// name its shipped file without building anything.
pub fn table_key_of(
    geometry: &Geometry,
    quadrature: &Quadrature,
    plate: &PlateSpec,
    spec: &TableSpec,
    errors: Option<&MagnetErrors>,
) -> Result<u64, String> {
    let pk = pair_key_of(geometry, quadrature, spec)?;
    let p = serde_json::to_string(plate).map_err(|e| format!("plate spec: {e}"))?;
    let e = match errors {
        Some(e) if !e.is_nominal() => {
            serde_json::to_string(e).map_err(|e| format!("magnet errors: {e}"))?
        }
        _ => "nominal".to_string(),
    };
    let text = format!("v{FORMAT_VERSION}|{pk:016x}|{p}|{e}");
    Ok(fnv1a64(text.as_bytes()))
}

/// Key of the nominal tables of this configuration (`table_key_of` with no magnet errors).
pub fn table_key(model: &DirectModel, plate: &PlateModel, spec: &TableSpec) -> Result<u64, String> {
    table_key_of(
        model.geometry(),
        model.quadrature(),
        &plate.spec,
        spec,
        None,
    )
}

/// Key of the default tables: reference geometry, default quadrature, default plate spec,
/// default table spec, nominal magnets (what `dlpm coupling --build-tables` writes).
pub fn default_tables_key() -> Result<u64, String> {
    table_key_of(
        &Geometry::reference(),
        &Quadrature::default(),
        &PlateSpec::default(),
        &TableSpec::default(),
        None,
    )
}

/// File name (in a cache or resources directory) of the default tables,
/// `coupling-<default_tables_key>.bin`.
pub fn default_tables_file_name() -> Result<String, String> {
    Ok(format!("coupling-{:016x}.bin", default_tables_key()?))
}

/// Errors of the true magnets (DESIGN.md §3.7), one entry per magnet in the order of
/// `geometry.plate.magnets`; an empty vector means nominal for every magnet.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MagnetErrors {
    /// s_j = B_r,j / B_r,nominal: the force of magnet j scales with it exactly (the force is
    /// linear in the polarisation). 1 = nominal.
    pub remanence_scale: Vec<f64>,
    /// δ_j: displacement of magnet j's centre (m, plate axes). Stage 2 uses the first-order
    /// f(d − δ_j) ≈ f(d) − ∇f(d)·δ_j, lever arm p_j + δ_j and Φ_f^I rows at p_j + δ_j.
    pub shift_m: Vec<[f64; 3]>,
}

impl MagnetErrors {
    /// Seeded Gaussian scatter: s_j = 1 + σ_r·N(0,1), δ_j,a = σ_a·N(0,1) (§3.7: σ_r = 0.01,
    /// σ = 50 µm in-plane).
    pub fn random(
        n_magnets: usize,
        remanence_sigma: f64,
        shift_sigma_m: [f64; 3],
        seed: u64,
    ) -> Self {
        let mut rng = crate::rng::Rng::new(seed);
        let remanence_scale = (0..n_magnets)
            .map(|_| 1.0 + remanence_sigma * rng.normal())
            .collect();
        let shift_m = (0..n_magnets)
            .map(|_| std::array::from_fn(|a| shift_sigma_m[a] * rng.normal()))
            .collect();
        MagnetErrors {
            remanence_scale,
            shift_m,
        }
    }

    /// True when the errors change nothing (so the nominal key and tables apply).
    pub fn is_nominal(&self) -> bool {
        self.remanence_scale.iter().all(|s| *s == 1.0)
            && self.shift_m.iter().all(|d| d.iter().all(|x| *x == 0.0))
    }

    fn scale(&self, j: usize) -> f64 {
        self.remanence_scale.get(j).copied().unwrap_or(1.0)
    }

    fn shift(&self, j: usize) -> [f64; 3] {
        self.shift_m.get(j).copied().unwrap_or([0.0; 3])
    }

    /// Lengths 0 or n_magnets; scales finite > 0; shifts finite and at most half a grid
    /// spacing per axis (beyond that the first-order shift is not what was measured).
    pub fn validate(&self, n_magnets: usize, spacing_m: &[f64; 3]) -> Result<(), String> {
        for (name, len) in [
            ("remanence_scale", self.remanence_scale.len()),
            ("shift_m", self.shift_m.len()),
        ] {
            if len != 0 && len != n_magnets {
                return Err(format!(
                    "magnet errors {name}: expected 0 or {n_magnets} entries, got {len}"
                ));
            }
        }
        for (j, s) in self.remanence_scale.iter().enumerate() {
            if !(s.is_finite() && *s > 0.0) {
                return Err(format!(
                    "magnet errors remanence_scale[{j}]: expected finite > 0, got {s}"
                ));
            }
        }
        for (j, d) in self.shift_m.iter().enumerate() {
            for a in 0..3 {
                if !(d[a].is_finite() && d[a].abs() <= 0.5 * spacing_m[a]) {
                    return Err(format!(
                        "magnet errors shift_m[{j}][{a}]: expected finite with |δ| ≤ half the \
                         grid spacing {} m, got {}",
                        0.5 * spacing_m[a],
                        d[a]
                    ));
                }
            }
        }
        Ok(())
    }
}

/// A group of magnets with the same shape, orientation, height and polarisation axis.
struct MagnetType {
    rep: usize,
    /// (magnet index, lattice offset (m_x, m_y) from the representative in cells, scale s_j).
    members: Vec<(usize, [i64; 2], f64)>,
}

fn group_magnets(geometry: &Geometry, h: f64) -> Result<Vec<MagnetType>, String> {
    let mags = &geometry.plate.magnets;
    let mut types: Vec<MagnetType> = Vec::new();
    for (j, m) in mags.iter().enumerate() {
        let pj = Vector3::from(m.polarization_t);
        let mut placed = false;
        for t in types.iter_mut() {
            let r = &mags[t.rep];
            let pr = Vector3::from(r.polarization_t);
            let same_shape = r.size_m == m.size_m
                && r.rotation_z_deg == m.rotation_z_deg
                && r.center_m[2] == m.center_m[2];
            let parallel = pj.cross(&pr).norm() <= 1e-9 * pr.norm_squared();
            if !(same_shape && parallel) {
                continue;
            }
            let mut off = [0i64; 2];
            for a in 0..2 {
                let c = (m.center_m[a] - r.center_m[a]) / h;
                if (c - c.round()).abs() > 1e-6 {
                    return Err(format!(
                        "coupling spacing_xy_m: magnet {j} is {} m from magnet {} along {}, \
                         not a multiple of the spacing {h} m (the pair lattice needs one)",
                        m.center_m[a] - r.center_m[a],
                        t.rep,
                        ["x", "y"][a]
                    ));
                }
                off[a] = c.round() as i64;
            }
            t.members.push((j, off, pj.dot(&pr) / pr.norm_squared()));
            placed = true;
            break;
        }
        if !placed {
            types.push(MagnetType {
                rep: j,
                members: vec![(j, [0, 0], 1.0)],
            });
        }
    }
    Ok(types)
}

/// Runs `work(i)` for i in 0..n on `threads` threads; the calling thread logs progress.
fn parallel_for<T: Send>(
    n: usize,
    threads: usize,
    log: &dyn Fn(&str),
    what: &str,
    work: &(dyn Fn(usize) -> Result<T, String> + Sync),
) -> Result<Vec<T>, String> {
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let results: Vec<Result<Vec<(usize, T)>, String>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads.max(1))
            .map(|_| {
                s.spawn(|| {
                    let mut mine = Vec::new();
                    loop {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        if i >= n {
                            break;
                        }
                        mine.push((i, work(i)?));
                        done.fetch_add(1, Ordering::Relaxed);
                    }
                    Ok(mine)
                })
            })
            .collect();
        let mut last = 0;
        while handles.iter().any(|h| !h.is_finished()) {
            std::thread::sleep(std::time::Duration::from_millis(50));
            let d = done.load(Ordering::Relaxed);
            if d * 10 / n.max(1) > last * 10 / n.max(1) {
                log(&format!("{what}: {d}/{n}"));
                last = d;
            }
        }
        handles
            .into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|_| Err("worker thread panicked".into()))
            })
            .collect()
    });
    let mut out: Vec<Option<T>> = (0..n).map(|_| None).collect();
    for r in results {
        for (i, v) in r? {
            out[i] = Some(v);
        }
    }
    out.into_iter()
        .enumerate()
        .map(|(i, v)| v.ok_or_else(|| format!("{what}: item {i} not computed")))
        .collect()
}

/// Grid of one layer from the spec and the geometry.
pub fn layer_grid(model: &DirectModel, spec: &TableSpec, layer: Layer) -> Result<Grid3, String> {
    let g = model.geometry();
    let check = |name: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(format!(
                "coupling {name}: expected a finite value > 0, got {v}"
            ))
        }
    };
    check("spacing_xy_m", spec.spacing_xy_m)?;
    check("spacing_z_m", spec.spacing_z_m)?;
    let d = &g.coils.design;
    let window =
        0.5 * (d.n_across as f64 * d.pitch_across_m).max(d.n_along as f64 * d.pitch_along_m);
    let half = match spec.xy_half_range_m {
        Some(v) => {
            check("xy_half_range_m", v)?;
            v
        }
        None => window * (1.0 + g.stroke.max_rz_rad) + 1e-6,
    };
    let [gap_lo, gap_hi] = match spec.gap_range_m {
        Some(r) => {
            if !(r[0].is_finite() && r[1].is_finite() && r[0] > 0.0 && r[1] > r[0]) {
                return Err(format!(
                    "coupling gap_range_m: expected 0 < lo < hi, got [{}, {}]",
                    r[0], r[1]
                ));
            }
            r
        }
        None => {
            let tilt = 2.0 * g.stroke.max_tilt_rad * window;
            [
                (g.stroke.min_gap_m - tilt).max(1e-4),
                g.stroke.max_gap_m + tilt,
            ]
        }
    };
    let h = spec.spacing_xy_m;
    let n_half = (half / h).ceil() as usize;
    let nz = (((gap_hi - gap_lo) / spec.spacing_z_m).ceil() as usize + 1).max(4);
    let coil_z = model.layer_coil(layer)?.center_m[2];
    let com_z = g.plate.mass_properties().com_build_m.z;
    // Δz = coil_z − (gap + com height): the lowest node is the largest gap
    let z0 = coil_z - com_z - (gap_lo + (nz - 1) as f64 * spec.spacing_z_m);
    let n_xy = 2 * n_half + 1;
    if n_xy < 4 {
        return Err(format!(
            "coupling xy_half_range_m: expected ≥ 1.5 spacings, got {half}"
        ));
    }
    Ok(Grid3 {
        origin_m: [-(n_half as f64) * h, -(n_half as f64) * h, z0],
        spacing_m: [h, h, spec.spacing_z_m],
        n: [n_xy, n_xy, nz],
    })
}

/// Magnet centres (frame T of the geometry) and Φ_f^I rows (frame T of the plate model; the
/// geometry's build frame B and the plate spec's frame G are the same frame) per magnet.
fn magnet_data(model: &DirectModel, plate: &PlateModel) -> (Vec<Vector3<f64>>, Vec<Vec<[f64; 3]>>) {
    let g = model.geometry();
    let com = g.plate.mass_properties().com_build_m;
    let centers = g.plate.magnet_centers_plate_m();
    let pts: Vec<[f64; 3]> = centers
        .iter()
        .map(|p| plate.g_to_t([p.x + com.x, p.y + com.y, p.z + com.z]))
        .collect();
    let phi = plate.phi_input(&pts);
    let nf = plate.n_flexible();
    let rows = (0..centers.len())
        .map(|j| {
            (0..nf)
                .map(|k| [phi[(3 * j, k)], phi[(3 * j + 1, k)], phi[(3 * j + 2, k)]])
                .collect()
        })
        .collect();
    (centers, rows)
}

/// Stage 1 of one magnet type: f_t at every lattice offset (N/A on the representative magnet,
/// coil of the layer at the node position origin + k·h, plate at the origin).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairType {
    /// Representative magnet (index into `geometry.plate.magnets`).
    pub rep: usize,
    /// (magnet index j, lattice offset m_j from the representative in cells, polarisation
    /// sign s_j relative to it).
    pub members: Vec<(usize, [i64; 2], f64)>,
    /// First lattice index per axis (x, y); node i of member j reads k = i − m_j.
    pub k_lo: [i64; 2],
    pub nk: [usize; 2],
    /// f_t, index (iz·nk_y + ky)·nk_x + kx, N/A.
    pub force: Vec<[f64; 3]>,
}

/// Stage 1 of one layer: the pair lattices of every magnet type on the table's grid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairLattice {
    pub layer: Layer,
    pub grid: Grid3,
    pub types: Vec<PairType>,
}

/// Stage 1 (the expensive part: direct-model pair evaluations), cached on its own key
/// (`pair_key_of`), reused by every plate model and every set of magnet errors.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairLattices {
    pub key: u64,
    pub spec: TableSpec,
    pub top: PairLattice,
    pub bottom: PairLattice,
}

/// Pair lattices of one layer from the direct model (`DirectModel::force_on_magnet`).
pub fn build_pairs_layer(
    model: &DirectModel,
    spec: &TableSpec,
    layer: Layer,
    threads: usize,
    log: &dyn Fn(&str),
) -> Result<PairLattice, String> {
    let grid = layer_grid(model, spec, layer)?;
    let h = spec.spacing_xy_m;
    let types = group_magnets(model.geometry(), h)?;
    let at_origin = model.place(&Pose::from_array([0.0; 6]));
    let coil0 = model.layer_coil(layer)?;
    let centers = model.geometry().plate.magnet_centers_plate_m();
    let nz = grid.n[2];
    // Pair lattice of type t: index k ∈ [k_lo, k_lo + nk) per axis covers i − m_j for every
    // node i and member j.
    let extents: Vec<([i64; 2], [usize; 2])> = types
        .iter()
        .map(|t| {
            let mut k_lo = [0i64; 2];
            let mut nk = [0usize; 2];
            for a in 0..2 {
                let mmax = t.members.iter().map(|m| m.1[a]).max().unwrap_or(0);
                let mmin = t.members.iter().map(|m| m.1[a]).min().unwrap_or(0);
                k_lo[a] = -mmax;
                nk[a] = (grid.n[a] as i64 - 1 - mmin - k_lo[a] + 1) as usize;
            }
            (k_lo, nk)
        })
        .collect();
    let n_pair: usize = extents.iter().map(|e| e.1[0] * e.1[1] * nz).sum();
    log(&format!(
        "coupling {}: {} magnet types, {} pair evaluations, {} table nodes",
        layer.name(),
        types.len(),
        n_pair,
        grid.n_nodes()
    ));
    // rows of the pair lattices: (type, z, ky)
    let mut rows: Vec<(usize, usize, usize)> = Vec::new();
    for (t, e) in extents.iter().enumerate() {
        for iz in 0..nz {
            rows.extend((0..e.1[1]).map(|ky| (t, iz, ky)));
        }
    }
    let pair_rows = parallel_for(
        rows.len(),
        threads,
        log,
        &format!("coupling {} pair rows", layer.name()),
        &|r| {
            let (t, iz, ky) = rows[r];
            let rep = types[t].rep;
            let p = centers[rep];
            let (k_lo, nk) = extents[t];
            let dy = grid.origin_m[1] + (k_lo[1] + ky as i64) as f64 * h - p.y;
            let z = grid.origin_m[2] + iz as f64 * grid.spacing_m[2];
            let mut coil = coil0.clone();
            (0..nk[0])
                .map(|kx| {
                    let dx = grid.origin_m[0] + (k_lo[0] + kx as i64) as f64 * h - p.x;
                    // the coil at offset d from the representative magnet's centre
                    coil.center_m = [p.x + dx, p.y + dy, z];
                    model
                        .force_on_magnet(&at_origin, rep, &coil)
                        .map(|f| [f.x, f.y, f.z])
                })
                .collect::<Result<Vec<_>, String>>()
        },
    )?;
    let mut rows_iter = pair_rows.into_iter();
    let types = types
        .into_iter()
        .zip(&extents)
        .map(|(t, (k_lo, nk))| {
            let force: Vec<[f64; 3]> = rows_iter.by_ref().take(nz * nk[1]).flatten().collect();
            PairType {
                rep: t.rep,
                members: t.members,
                k_lo: *k_lo,
                nk: *nk,
                force,
            }
        })
        .collect();
    Ok(PairLattice { layer, grid, types })
}

/// h·f′ at index i of a sampled function (n ≥ 3 samples): central difference inside,
/// second-order one-sided at the ends (the same stencils as the interpolation's derivatives).
#[inline]
fn h_derivative(get: impl Fn(usize) -> [f64; 3], i: usize, n: usize) -> [f64; 3] {
    let (c, k) = if i == 0 {
        ([-1.5, 2.0, -0.5], 0)
    } else if i == n - 1 {
        ([0.5, -2.0, 1.5], n - 3)
    } else {
        ([-0.5, 0.0, 0.5], i - 1)
    };
    let (a, b, d) = (get(k), get(k + 1), get(k + 2));
    std::array::from_fn(|x| c[0] * a[x] + c[1] * b[x] + c[2] * d[x])
}

/// Stage 2 of one layer: every node is Σ_j s_j·f_t(c − p_j − δ_j) with lever arms p_j + δ_j
/// (eq. (2)) and Φ_f^I rows at p_j + δ_j (eq. (9)); f(d − δ) ≈ f(d) − ∇f(d)·δ, ∇f by
/// differences on the pair lattice. Without errors the arithmetic is the plain exact sum.
pub fn assemble_layer(
    model: &DirectModel,
    plate: &PlateModel,
    pairs: &PairLattice,
    errors: Option<&MagnetErrors>,
    threads: usize,
    log: &dyn Fn(&str),
) -> Result<CouplingTable, String> {
    let grid = pairs.grid.clone();
    let [nx, ny, nz] = grid.n;
    let g = model.geometry();
    let n_mag = g.plate.magnets.len();
    let nominal = MagnetErrors::default();
    let errors = errors.unwrap_or(&nominal);
    errors.validate(n_mag, &grid.spacing_m)?;
    let com = g.plate.mass_properties().com_build_m;
    let centers = g.plate.magnet_centers_plate_m();
    // the magnet centres as placed (nominal + δ_j), relative to the nominal centre of mass:
    // the COM shift of 50 µm magnet scatter (≈ 0.1 µm) is neglected
    let placed: Vec<Vector3<f64>> = (0..n_mag)
        .map(|j| centers[j] + Vector3::from(errors.shift(j)))
        .collect();
    let pts: Vec<[f64; 3]> = placed
        .iter()
        .map(|p| plate.g_to_t([p.x + com.x, p.y + com.y, p.z + com.z]))
        .collect();
    let phi = plate.phi_input(&pts);
    let nf = plate.n_flexible();
    let n_out = N_WRENCH + nf;
    let bpn = n_out.div_ceil(BLOCK).max(1);
    // Per member: output = A_j·f with A_j (n_out × 3) = [I; [p]×; Φ_j rows], stored as
    // column c (force component) → blocks of 16 outputs.
    struct Member {
        t: usize,
        m: [i64; 2],
        scale: f64,
        shift_cells: Option<[f64; 3]>,
        a: Vec<[[f64; BLOCK]; 3]>,
    }
    let mut members = Vec::with_capacity(n_mag);
    for (t, ty) in pairs.types.iter().enumerate() {
        for &(j, m, s) in &ty.members {
            if j >= n_mag {
                return Err(format!(
                    "coupling pairs: magnet index {j} ≥ {n_mag} magnets of the geometry"
                ));
            }
            let p = placed[j];
            let mut col = vec![[0.0f64; 3]; n_out];
            col[0] = [1.0, 0.0, 0.0];
            col[1] = [0.0, 1.0, 0.0];
            col[2] = [0.0, 0.0, 1.0];
            col[3] = [0.0, -p.z, p.y];
            col[4] = [p.z, 0.0, -p.x];
            col[5] = [-p.y, p.x, 0.0];
            for k in 0..nf {
                col[N_WRENCH + k] = [phi[(3 * j, k)], phi[(3 * j + 1, k)], phi[(3 * j + 2, k)]];
            }
            let mut a = vec![[[0.0; BLOCK]; 3]; bpn];
            for (o, c) in col.iter().enumerate() {
                for x in 0..3 {
                    a[o / BLOCK][x][o % BLOCK] = c[x];
                }
            }
            let d = errors.shift(j);
            let shift_cells =
                (d != [0.0; 3]).then(|| std::array::from_fn(|x| d[x] / grid.spacing_m[x]));
            members.push(Member {
                t,
                m,
                scale: s * errors.scale(j),
                shift_cells,
                a,
            });
        }
    }
    let node_rows = parallel_for(
        ny * nz,
        threads,
        log,
        &format!("coupling {} assembly", pairs.layer.name()),
        &|r| {
            let (iy, iz) = (r % ny, r / ny);
            let mut acc = vec![[0.0f64; BLOCK]; nx * bpn];
            for mb in &members {
                let ty = &pairs.types[mb.t];
                let [nkx, nky] = ty.nk;
                let uy = iy as i64 - mb.m[1] - ty.k_lo[1];
                let ux0 = -mb.m[0] - ty.k_lo[0];
                if uy < 0 || uy as usize >= nky || ux0 < 0 || ux0 as usize + nx > nkx {
                    return Err(format!(
                        "coupling pairs: lattice of type {} does not cover member offset {:?}",
                        mb.t, mb.m
                    ));
                }
                let (uy, ux0) = (uy as usize, ux0 as usize);
                let at = |kx: usize, ky: usize, kz: usize| ty.force[(kz * nky + ky) * nkx + kx];
                let row = &ty.force[(iz * nky + uy) * nkx + ux0..][..nx];
                for (ix, p) in row.iter().enumerate() {
                    let f = match mb.shift_cells {
                        None => *p,
                        Some(sc) => {
                            let ux = ux0 + ix;
                            let dx = h_derivative(|k| at(k, uy, iz), ux, nkx);
                            let dy = h_derivative(|k| at(ux, k, iz), uy, nky);
                            let dz = h_derivative(|k| at(ux, uy, k), iz, nz);
                            std::array::from_fn(|c| {
                                p[c] - (dx[c] * sc[0] + dy[c] * sc[1] + dz[c] * sc[2])
                            })
                        }
                    };
                    let f = [mb.scale * f[0], mb.scale * f[1], mb.scale * f[2]];
                    for (b, ab) in mb.a.iter().enumerate() {
                        let node = &mut acc[ix * bpn + b];
                        for l in 0..BLOCK {
                            node[l] += ab[0][l] * f[0] + ab[1][l] * f[1] + ab[2][l] * f[2];
                        }
                    }
                }
            }
            let mut out = vec![0f32; nx * n_out];
            for ix in 0..nx {
                for o in 0..n_out {
                    out[ix * n_out + o] = acc[ix * bpn + o / BLOCK][o % BLOCK] as f32;
                }
            }
            Ok(out)
        },
    )?;
    let values: Vec<f32> = node_rows.into_iter().flatten().collect();
    Ok(CouplingTable::from_node_major(
        pairs.layer,
        grid,
        n_out,
        &values,
    ))
}

/// Both stages of one layer, nominal magnets (the tests' entry point).
pub fn build_layer(
    model: &DirectModel,
    plate: &PlateModel,
    spec: &TableSpec,
    layer: Layer,
    threads: usize,
    log: &dyn Fn(&str),
) -> Result<CouplingTable, String> {
    let pairs = build_pairs_layer(model, spec, layer, threads, log)?;
    assemble_layer(model, plate, &pairs, None, threads, log)
}

/// Cache framing: magic, key, payload length, payload, FNV-1a checksum of the payload.
fn frame(magic: &[u8; 8], key: u64, payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(payload.len() + 32);
    out.extend_from_slice(magic);
    out.extend_from_slice(&key.to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(payload);
    out.extend_from_slice(&fnv1a64(payload).to_le_bytes());
    out
}

/// The payload of a framed file; Err (with the reason) on a wrong magic, key, length or
/// checksum.
fn unframe<'a>(bytes: &'a [u8], magic: &[u8; 8], expected_key: u64) -> Result<&'a [u8], String> {
    let u64_at = |o: usize| -> Result<u64, String> {
        bytes
            .get(o..o + 8)
            .and_then(|s| s.try_into().ok())
            .map(u64::from_le_bytes)
            .ok_or_else(|| format!("coupling cache: truncated at byte {o} of {}", bytes.len()))
    };
    if bytes.get(..8) != Some(magic.as_slice()) {
        return Err("coupling cache: bad magic".into());
    }
    let key = u64_at(8)?;
    if key != expected_key {
        return Err(format!(
            "coupling cache key: expected {expected_key:016x}, got {key:016x}"
        ));
    }
    let len = u64_at(16)? as usize;
    if bytes.len() != 24 + len + 8 {
        return Err(format!(
            "coupling cache length: expected {} bytes, got {}",
            24usize.saturating_add(len).saturating_add(8),
            bytes.len()
        ));
    }
    let payload = &bytes[24..24 + len];
    if u64_at(24 + len)? != fnv1a64(payload) {
        return Err("coupling cache: checksum mismatch".into());
    }
    Ok(payload)
}

/// Writes atomically: a unique temporary file in `dir`, synced, then renamed over `path`
/// (a reader sees the old file, the new one, or none, never a partial file).
fn save_atomic(dir: &Path, path: &Path, key: u64, bytes: &[u8]) -> Result<(), String> {
    use std::io::Write;
    std::fs::create_dir_all(dir).map_err(|e| format!("coupling cache dir {dir:?}: {e}"))?;
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos())
        .unwrap_or(0);
    let tmp = dir.join(format!(
        ".coupling-{key:016x}.{}.{}.{}.tmp",
        std::process::id(),
        nanos,
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(format!("coupling cache write {path:?}: {e}"));
    }
    Ok(())
}

impl PairLattices {
    /// Stage 1 for both layers (`threads` threads, progress through `log`).
    pub fn build(
        model: &DirectModel,
        spec: &TableSpec,
        threads: usize,
        log: &dyn Fn(&str),
    ) -> Result<Self, String> {
        let key = pair_key_of(model.geometry(), model.quadrature(), spec)?;
        let t0 = std::time::Instant::now();
        let top = build_pairs_layer(model, spec, Layer::Top, threads, log)?;
        let bottom = build_pairs_layer(model, spec, Layer::Bottom, threads, log)?;
        log(&format!(
            "coupling stage 1 (pair lattices) built in {:.1} s",
            t0.elapsed().as_secs_f64()
        ));
        Ok(PairLattices {
            key,
            spec: spec.clone(),
            top,
            bottom,
        })
    }

    /// Cache path of a pair key in `dir`.
    pub fn cache_path(dir: &Path, key: u64) -> PathBuf {
        dir.join(format!("coupling-pairs-{key:016x}.bin"))
    }

    pub fn to_bytes(&self) -> Result<Vec<u8>, String> {
        let payload = postcard::to_stdvec(self).map_err(|e| format!("coupling pairs: {e}"))?;
        Ok(frame(PAIR_MAGIC, self.key, &payload))
    }

    pub fn from_bytes(bytes: &[u8], expected_key: u64) -> Result<Self, String> {
        let payload = unframe(bytes, PAIR_MAGIC, expected_key)?;
        let t: PairLattices =
            postcard::from_bytes(payload).map_err(|e| format!("coupling pairs payload: {e}"))?;
        if t.key != expected_key {
            return Err("coupling pairs: payload key differs from the header".into());
        }
        for l in [&t.top, &t.bottom] {
            for ty in &l.types {
                if ty.force.len() != ty.nk[0] * ty.nk[1] * l.grid.n[2]
                    || l.grid.n.iter().any(|n| *n < 4)
                {
                    return Err("coupling pairs: inconsistent lattice dimensions".into());
                }
            }
        }
        Ok(t)
    }

    /// Loads stage 1 from `dir` or builds and saves it (the reason is logged).
    pub fn load_or_build(
        dir: &Path,
        model: &DirectModel,
        spec: &TableSpec,
        threads: usize,
        log: &dyn Fn(&str),
    ) -> Result<Self, String> {
        let key = pair_key_of(model.geometry(), model.quadrature(), spec)?;
        let path = Self::cache_path(dir, key);
        match std::fs::read(&path) {
            Ok(bytes) => match Self::from_bytes(&bytes, key) {
                Ok(t) => {
                    log(&format!("coupling pair lattices loaded from {path:?}"));
                    return Ok(t);
                }
                Err(e) => log(&format!("{e}: rebuilding {path:?}")),
            },
            Err(e) => log(&format!("coupling pair cache {path:?}: {e}: building")),
        }
        std::fs::create_dir_all(dir).map_err(|e| format!("coupling cache dir {dir:?}: {e}"))?;
        let t = Self::build(model, spec, threads, log)?;
        save_atomic(dir, &path, key, &t.to_bytes()?)?;
        log(&format!("coupling pair lattices saved to {path:?}"));
        Ok(t)
    }

    pub fn layer(&self, layer: Layer) -> &PairLattice {
        match layer {
            Layer::Top => &self.top,
            Layer::Bottom => &self.bottom,
        }
    }
}

impl CouplingTable {
    /// Packs node-major values (n_out per node) into padded blocks and finds the peaks.
    pub fn from_node_major(layer: Layer, grid: Grid3, n_out: usize, values: &[f32]) -> Self {
        let bpn = n_out.div_ceil(BLOCK).max(1);
        let mut blocks = vec![NodeBlock([0.0; BLOCK]); grid.n_nodes() * bpn];
        let mut peak = vec![0.0f64; n_out];
        for (i, node) in values.chunks_exact(n_out).enumerate() {
            for (o, v) in node.iter().enumerate() {
                blocks[i * bpn + o / BLOCK].0[o % BLOCK] = *v;
                peak[o] = peak[o].max((*v as f64).abs());
            }
        }
        CouplingTable {
            layer,
            grid,
            n_out,
            blocks_per_node: bpn,
            values: blocks,
            peak,
        }
    }
}

impl CouplingTables {
    /// Builds both tables (stage 1 and 2, nominal magnets, nothing cached) on `threads`
    /// threads, logging progress through `log`.
    pub fn build(
        model: &DirectModel,
        plate: &PlateModel,
        spec: &TableSpec,
        threads: usize,
        log: &dyn Fn(&str),
    ) -> Result<Self, String> {
        Self::build_with(model, plate, spec, None, threads, log)
    }

    /// Both stages with magnet errors (`None`: nominal), nothing cached.
    pub fn build_with(
        model: &DirectModel,
        plate: &PlateModel,
        spec: &TableSpec,
        errors: Option<&MagnetErrors>,
        threads: usize,
        log: &dyn Fn(&str),
    ) -> Result<Self, String> {
        let pairs = PairLattices::build(model, spec, threads, log)?;
        Self::assemble(&pairs, model, plate, errors, threads, log)
    }

    /// Stage 2: the tables of a plate model (mode shapes Φ_f^I) and magnet errors from the
    /// pair lattices (seconds). `model` must be the one the pairs were built with (checked by
    /// key).
    pub fn assemble(
        pairs: &PairLattices,
        model: &DirectModel,
        plate: &PlateModel,
        errors: Option<&MagnetErrors>,
        threads: usize,
        log: &dyn Fn(&str),
    ) -> Result<Self, String> {
        let pk = pair_key_of(model.geometry(), model.quadrature(), &pairs.spec)?;
        if pk != pairs.key {
            return Err(format!(
                "coupling assemble: pair lattices key {:016x}, expected {pk:016x} for this \
                 geometry and quadrature",
                pairs.key
            ));
        }
        let key = table_key_of(
            model.geometry(),
            model.quadrature(),
            &plate.spec,
            &pairs.spec,
            errors,
        )?;
        let t0 = std::time::Instant::now();
        let top = assemble_layer(model, plate, &pairs.top, errors, threads, log)?;
        let bottom = assemble_layer(model, plate, &pairs.bottom, errors, threads, log)?;
        log(&format!(
            "coupling stage 2 (assembly) in {:.1} s",
            t0.elapsed().as_secs_f64()
        ));
        Ok(CouplingTables {
            key,
            n_flexible: plate.n_flexible(),
            top,
            bottom,
        })
    }

    pub fn table(&self, layer: Layer) -> &CouplingTable {
        match layer {
            Layer::Top => &self.top,
            Layer::Bottom => &self.bottom,
        }
    }

    /// Outputs per ampere of a `layer` coil at Δ (m, plate frame): [W (6); F_f (n_f)].
    pub fn eval(&self, layer: Layer, delta_m: &[f64; 3], out: &mut [f64]) -> Result<(), String> {
        self.table(layer).eval(delta_m, out)
    }

    /// Batch lookup for the plant and the controller: query q = (layer, Δ) writes its n_out
    /// outputs into `out[q·n_out .. (q+1)·n_out]`, i.e. column after column of the
    /// column-major n_out × n_coils matrix [M^r; Φ_f^Iᵀ M^M] (eqs. (2), (9)) per ampere.
    /// `out.len()` must be n_out·queries.len(). Err naming the first query found outside its
    /// grid; `out` is then partly written (unspecified which columns).
    pub fn eval_many(&self, queries: &[(Layer, [f64; 3])], out: &mut [f64]) -> Result<(), String> {
        self.eval_many_impl(queries, out, true)
    }

    /// [`Self::eval_many`] without the prefetch, for positions at or next to those of the
    /// previous call (a time-stepping simulation: the plate moves a few µm per 10 kHz step,
    /// a 2.08 mm cell in hundreds of steps), whose lines are still in the cache: there the 64
    /// prefetches per lookup cost more than they save (docs/performance.md: 40 lookups 14.1
    /// against 21.6 µs, and 0.25 s of CPU in 30 000 closed-loop samples). Same numbers.
    pub fn eval_many_warm(
        &self,
        queries: &[(Layer, [f64; 3])],
        out: &mut [f64],
    ) -> Result<(), String> {
        self.eval_many_impl(queries, out, false)
    }

    fn eval_many_impl(
        &self,
        queries: &[(Layer, [f64; 3])],
        out: &mut [f64],
        prefetch: bool,
    ) -> Result<(), String> {
        let n_out = self.top.n_out;
        if out.len() != n_out * queries.len() {
            return Err(format!(
                "coupling eval_many out: expected length {} ({} outputs × {} queries), got {}",
                n_out * queries.len(),
                n_out,
                queries.len(),
                out.len()
            ));
        }
        // Software pipeline: the 64 cache lines of the next CHUNK lookups are prefetched while
        // the current ones are summed, so that the memory latency of scattered positions
        // overlaps with arithmetic instead of stalling each lookup in turn.
        const CHUNK: usize = 4;
        let window = |q: usize| -> Result<Window, String> {
            let (layer, d) = &queries[q];
            let tab = self.table(*layer);
            let w = tab
                .window(d)
                .map_err(|e| format!("coupling eval_many query {q}: {e}"))?;
            if prefetch {
                tab.prefetch(&w);
            }
            Ok(w)
        };
        let empty = || Window {
            starts: [0; 3],
            ws: [[0.0; 4]; 3],
        };
        let mut cur: [Window; CHUNK] = std::array::from_fn(|_| empty());
        let mut next: [Window; CHUNK] = std::array::from_fn(|_| empty());
        let n = queries.len();
        for (i, w) in cur.iter_mut().enumerate().take(n) {
            *w = window(i)?;
        }
        for c0 in (0..n).step_by(CHUNK) {
            for (i, w) in next.iter_mut().enumerate() {
                if c0 + CHUNK + i < n {
                    *w = window(c0 + CHUNK + i)?;
                }
            }
            for (i, w) in cur.iter().enumerate().take(n - c0) {
                let q = c0 + i;
                self.table(queries[q].0)
                    .accumulate(w, &mut out[q * n_out..(q + 1) * n_out]);
            }
            std::mem::swap(&mut cur, &mut next);
        }
        Ok(())
    }

    /// Cache file framing: magic, key, payload length, payload, checksum of the payload.
    pub fn to_bytes(&self) -> Result<Vec<u8>, String> {
        let payload = postcard::to_stdvec(self).map_err(|e| format!("coupling cache: {e}"))?;
        Ok(frame(MAGIC, self.key, &payload))
    }

    /// Parses a cache file; Err (with the reason) on a wrong magic, key, length or checksum.
    pub fn from_bytes(bytes: &[u8], expected_key: u64) -> Result<Self, String> {
        let payload = unframe(bytes, MAGIC, expected_key)?;
        let t: CouplingTables =
            postcard::from_bytes(payload).map_err(|e| format!("coupling cache payload: {e}"))?;
        if t.key != expected_key {
            return Err("coupling cache: payload key differs from the header".into());
        }
        for tab in [&t.top, &t.bottom] {
            if tab.blocks_per_node != tab.n_out.div_ceil(BLOCK).max(1)
                || tab.values.len() != tab.grid.n_nodes() * tab.blocks_per_node
                || tab.n_out != N_WRENCH + t.n_flexible
                || tab.grid.n.iter().any(|n| *n < 4)
            {
                return Err("coupling cache: inconsistent table dimensions".into());
            }
        }
        Ok(t)
    }

    /// Cache path of a key in `dir`.
    pub fn cache_path(dir: &Path, key: u64) -> PathBuf {
        dir.join(format!("coupling-{key:016x}.bin"))
    }

    /// Writes atomically (temporary file, sync, rename) to `cache_path(dir, key)`.
    pub fn save(&self, dir: &Path) -> Result<PathBuf, String> {
        let path = Self::cache_path(dir, self.key);
        save_atomic(dir, &path, self.key, &self.to_bytes()?)?;
        Ok(path)
    }

    /// Loads the cached nominal tables of this configuration from `dir`, or builds them
    /// (stage 1 from its own cache in `dir` when there) and saves them.
    pub fn load_or_build(
        dir: &Path,
        model: &DirectModel,
        plate: &PlateModel,
        spec: &TableSpec,
        threads: usize,
        log: &dyn Fn(&str),
    ) -> Result<Self, String> {
        Self::load_or_build_with(dir, model, plate, spec, None, threads, log)
    }

    /// The tables of `key` from `dir` when its file is there and valid; what was wrong (missing,
    /// truncated, other key, bad checksum) is logged and gives None.
    pub fn load_valid(dir: &Path, key: u64, log: &dyn Fn(&str)) -> Option<Self> {
        let path = Self::cache_path(dir, key);
        match std::fs::read(&path) {
            Ok(bytes) => match Self::from_bytes(&bytes, key) {
                Ok(t) => {
                    log(&format!("coupling tables loaded from {path:?}"));
                    return Some(t);
                }
                Err(e) => log(&format!("{e}: rebuilding {path:?}")),
            },
            Err(e) => log(&format!("coupling cache {path:?}: {e}: building")),
        }
        None
    }

    /// Loads the cached tables of this configuration and magnet errors from `dir`, or
    /// assembles them from the pair lattices (loaded from `dir`, or built and saved there:
    /// the expensive stage) and saves them. A missing or bad file is logged and rebuilt.
    pub fn load_or_build_with(
        dir: &Path,
        model: &DirectModel,
        plate: &PlateModel,
        spec: &TableSpec,
        errors: Option<&MagnetErrors>,
        threads: usize,
        log: &dyn Fn(&str),
    ) -> Result<Self, String> {
        let key = table_key_of(
            model.geometry(),
            model.quadrature(),
            &plate.spec,
            spec,
            errors,
        )?;
        if let Some(t) = Self::load_valid(dir, key, log) {
            return Ok(t);
        }
        // fail before minutes of building if the tables could not be saved
        std::fs::create_dir_all(dir).map_err(|e| format!("coupling cache dir {dir:?}: {e}"))?;
        let pairs = PairLattices::load_or_build(dir, model, spec, threads, log)?;
        let t = Self::assemble(&pairs, model, plate, errors, threads, log)?;
        t.save(dir)?;
        log(&format!(
            "coupling tables saved to {:?}",
            Self::cache_path(dir, key)
        ));
        Ok(t)
    }
}

/// Reference outputs from the direct model at Δ: [W; Φ_f^Iᵀ F_M] (the check of the tables).
pub fn direct_outputs(
    model: &DirectModel,
    plate: &PlateModel,
    layer: Layer,
    delta_m: &[f64; 3],
) -> Result<Vec<f64>, String> {
    let (_, phi_rows) = magnet_data(model, plate);
    let mut f = vec![Vector3::zeros(); model.n_magnets()];
    let w = model.relative_forces(layer, &Vector3::from(*delta_m), &mut f)?;
    let mut out = w.to_vec();
    let nf = plate.n_flexible();
    out.extend((0..nf).map(|k| {
        f.iter()
            .zip(&phi_rows)
            .map(|(fj, ph)| ph[k][0] * fj.x + ph[k][1] * fj.y + ph[k][2] * fj.z)
            .sum::<f64>()
    }));
    Ok(out)
}

/// Reference outputs of a plate with magnet errors, directly: magnet j displaced by δ_j sees
/// the coil at Δ − δ_j (one magnet and one coil: translation invariant), its force scaled by
/// s_j, lever arm p_j + δ_j, Φ_f^I row at p_j + δ_j. No gradient, no table: the check of
/// stage 2's first-order shift.
pub fn direct_outputs_with_errors(
    model: &DirectModel,
    plate: &PlateModel,
    layer: Layer,
    delta_m: &[f64; 3],
    errors: &MagnetErrors,
) -> Result<Vec<f64>, String> {
    let g = model.geometry();
    let n = g.plate.magnets.len();
    errors.validate(n, &[f64::INFINITY; 3])?;
    let com = g.plate.mass_properties().com_build_m;
    let at_origin = model.place(&Pose::from_array([0.0; 6]));
    let mut coil = model.layer_coil(layer)?;
    let placed: Vec<Vector3<f64>> = g
        .plate
        .magnet_centers_plate_m()
        .iter()
        .enumerate()
        .map(|(j, p)| p + Vector3::from(errors.shift(j)))
        .collect();
    let pts: Vec<[f64; 3]> = placed
        .iter()
        .map(|p| plate.g_to_t([p.x + com.x, p.y + com.y, p.z + com.z]))
        .collect();
    let phi = plate.phi_input(&pts);
    let nf = plate.n_flexible();
    let mut out = vec![0.0; N_WRENCH + nf];
    for (j, p) in placed.iter().enumerate() {
        let d = errors.shift(j);
        coil.center_m = std::array::from_fn(|a| delta_m[a] - d[a]);
        let f = errors.scale(j) * model.force_on_magnet(&at_origin, j, &coil)?;
        let tq = p.cross(&f);
        for c in 0..3 {
            out[c] += f[c];
            out[3 + c] += tq[c];
        }
        for k in 0..nf {
            out[N_WRENCH + k] +=
                phi[(3 * j, k)] * f.x + phi[(3 * j + 1, k)] * f.y + phi[(3 * j + 2, k)] * f.z;
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::force::Quadrature;
    use crate::plate::PlateSpec;
    use crate::rng::Rng;

    /// Worst |table − direct| / peak per output over `n` random Δ in the grid (a margin of half a
    /// cell inside in x, y); returns (worst ratio per output, Δ of the overall worst).
    fn compare(
        model: &DirectModel,
        plate: &PlateModel,
        tables: &CouplingTables,
        layer: Layer,
        n: usize,
        seed: u64,
    ) -> Vec<f64> {
        let tab = tables.table(layer);
        let g = &tab.grid;
        let mut rng = Rng::new(seed);
        let mut worst = vec![0.0f64; tab.n_out];
        let mut out = vec![0.0; tab.n_out];
        for _ in 0..n {
            let d: [f64; 3] = std::array::from_fn(|a| {
                g.origin_m[a] + rng.uniform() * (g.upper_m(a) - g.origin_m[a])
            });
            tab.eval(&d, &mut out).unwrap();
            let r = direct_outputs(model, plate, layer, &d).unwrap();
            for o in 0..tab.n_out {
                worst[o] = worst[o].max((out[o] - r[o]).abs() / tab.peak[o]);
            }
        }
        worst
    }

    fn fmt(v: &[f64]) -> String {
        v.iter()
            .map(|x| format!("{x:.2e}"))
            .collect::<Vec<_>>()
            .join(" ")
    }

    fn setup() -> (DirectModel, PlateModel) {
        let g = Geometry::reference();
        (
            DirectModel::new(&g, Quadrature::default()).unwrap(),
            PlateModel::new(&PlateSpec::default()).unwrap(),
        )
    }

    /// Top layer (the harder one: 1 mm below the magnets), sub-range |Δx|, |Δy| ≤ 12.5 mm (the
    /// sums still span the whole plate) and the stroke's gap range 0.5–3 mm, at the default
    /// spacing, so that the dev-profile test stays under a minute; the full range and both layers
    /// are `full_range_tables_…` (ignored).
    #[test]
    fn tables_match_the_direct_model_within_0_2_percent_of_each_peak_at_200_random_positions() {
        let (model, plate) = setup();
        let spec = TableSpec {
            xy_half_range_m: Some(0.0125),
            gap_range_m: Some([0.0005, 0.003]),
            ..TableSpec::default()
        };
        let t0 = std::time::Instant::now();
        let top = build_layer(&model, &plate, &spec, Layer::Top, 2, &|s| eprintln!("{s}")).unwrap();
        eprintln!("build {:.1} s", t0.elapsed().as_secs_f64());
        let tables = CouplingTables {
            key: 0,
            n_flexible: plate.n_flexible(),
            bottom: top.clone(),
            top,
        };
        let worst = compare(&model, &plate, &tables, Layer::Top, 200, 1);
        let max = worst.iter().cloned().fold(0.0, f64::max);
        println!(
            "top worst error / peak per output: {}; max {max:.2e}",
            fmt(&worst)
        );
        assert!(max < 2e-3, "{max}");
    }

    /// The AVX build of the one-block accumulation gives exactly the SSE2 one (same lane
    /// operations in the same order, no fused multiply-add): a table lookup does not depend
    /// on the CPU it runs on. Random node values, 2000 random windows.
    #[test]
    fn avx_and_avx512_accumulation_is_bit_identical_to_the_baseline() {
        #[cfg(target_arch = "x86_64")]
        {
            if !std::arch::is_x86_feature_detected!("avx") {
                println!("no AVX on this CPU: nothing to compare");
                return;
            }
            let mut rng = crate::rng::Rng::new(11);
            let n = [9usize, 8, 6];
            let values = (0..n[0] * n[1] * n[2])
                .map(|_| NodeBlock(std::array::from_fn(|_| rng.normal() as f32)))
                .collect();
            let tab = CouplingTable {
                layer: Layer::Top,
                grid: Grid3 {
                    origin_m: [-0.01, -0.01, 0.0],
                    spacing_m: [0.0025, 0.0025, 0.0004],
                    n,
                },
                n_out: 15,
                blocks_per_node: 1,
                values,
                peak: vec![1.0; 15],
            };
            for _ in 0..2000 {
                let d = [
                    -0.01 + 0.02 * rng.uniform(),
                    -0.01 + 0.0175 * rng.uniform(),
                    0.002 * rng.uniform(),
                ];
                let w = tab.window(&d).unwrap();
                let base = tab.accumulate_one_block(&w);
                // SAFETY: AVX detected above.
                let avx = unsafe { tab.accumulate_one_block_avx(&w) };
                assert_eq!(base.map(f32::to_bits), avx.map(f32::to_bits), "at {d:?}");
                if std::arch::is_x86_feature_detected!("avx512f") {
                    // SAFETY: AVX-512F detected just above.
                    let avx512 = unsafe { tab.accumulate_one_block_avx512(&w) };
                    assert_eq!(
                        base.map(f32::to_bits),
                        avx512.map(f32::to_bits),
                        "AVX-512 at {d:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn nodes_equal_the_direct_model_exactly() {
        let (model, plate) = setup();
        // coarse and small: these tests check exactness at nodes and the cache, not accuracy
        let spec = TableSpec {
            spacing_xy_m: 0.025 / 6.0,
            xy_half_range_m: Some(0.0085),
            gap_range_m: Some([0.001, 0.0022]),
            ..TableSpec::default()
        };
        let tables = CouplingTables::build(&model, &plate, &spec, 2, &|_| {}).unwrap();
        let tab = &tables.top;
        let g = &tab.grid;
        let mut out = vec![0.0; tab.n_out];
        let t0 = std::time::Instant::now();
        let n = 100_000;
        let mut acc = 0.0;
        for i in 0..n {
            let u = i as f64 / n as f64;
            let d = [
                g.origin_m[0] + u * (g.upper_m(0) - g.origin_m[0]),
                g.origin_m[1] + (1.0 - u) * (g.upper_m(1) - g.origin_m[1]),
                g.origin_m[2] + 0.5 * u * (g.upper_m(2) - g.origin_m[2]),
            ];
            tab.eval(&d, &mut out).unwrap();
            acc += out[2];
        }
        println!(
            "eval {:.0} ns per coil ({acc:.3e})",
            t0.elapsed().as_nanos() as f64 / n as f64
        );
        for (i, j, k) in [(0, 0, 0), (1, 2, 3), (2, 1, 1)] {
            let d = [
                g.origin_m[0] + i as f64 * g.spacing_m[0],
                g.origin_m[1] + j as f64 * g.spacing_m[1],
                g.origin_m[2] + k as f64 * g.spacing_m[2],
            ];
            tab.eval(&d, &mut out).unwrap();
            let r = direct_outputs(&model, &plate, Layer::Top, &d).unwrap();
            for o in 0..tab.n_out {
                assert!(
                    (out[o] - r[o]).abs() <= 1e-6 * tab.peak[o] + 1e-12,
                    "{o}: {} {}",
                    out[o],
                    r[o]
                );
            }
        }
    }

    #[test]
    fn eval_many_columns_equal_single_lookups_and_bad_queries_are_errors() {
        let (model, plate) = setup();
        let spec = TableSpec {
            spacing_xy_m: 0.025 / 6.0,
            xy_half_range_m: Some(0.0085),
            gap_range_m: Some([0.001, 0.0022]),
            ..TableSpec::default()
        };
        let tables = CouplingTables::build(&model, &plate, &spec, 2, &|_| {}).unwrap();
        let n_out = tables.top.n_out;
        let mut rng = Rng::new(5);
        let queries: Vec<(Layer, [f64; 3])> = (0..11)
            .map(|i| {
                let layer = if i % 3 == 0 {
                    Layer::Bottom
                } else {
                    Layer::Top
                };
                let g = &tables.table(layer).grid;
                let d = std::array::from_fn(|a| {
                    g.origin_m[a] + rng.uniform() * (g.upper_m(a) - g.origin_m[a])
                });
                (layer, d)
            })
            .collect();
        let mut many = vec![0.0; n_out * queries.len()];
        let mut warm = vec![0.0; n_out * queries.len()];
        tables.eval_many(&queries, &mut many).unwrap();
        tables.eval_many_warm(&queries, &mut warm).unwrap();
        let mut one = vec![0.0; n_out];
        for (q, (layer, d)) in queries.iter().enumerate() {
            tables.eval(*layer, d, &mut one).unwrap();
            assert_eq!(&many[q * n_out..(q + 1) * n_out], &one[..], "query {q}");
            assert_eq!(
                &warm[q * n_out..(q + 1) * n_out],
                &one[..],
                "warm query {q}"
            );
        }
        assert!(tables.eval_many(&queries, &mut many[1..]).is_err());
        assert!(tables.eval_many_warm(&queries, &mut many[1..]).is_err());
        let mut bad = queries.clone();
        bad[7].1[2] = 1.0;
        let e = tables.eval_many(&bad, &mut many).unwrap_err();
        assert!(e.contains("query 7") && e.contains("Δz"), "{e}");
        let e = tables.eval_many_warm(&bad, &mut many).unwrap_err();
        assert!(e.contains("query 7") && e.contains("Δz"), "{e}");
    }

    fn coarse_spec() -> TableSpec {
        TableSpec {
            spacing_xy_m: 0.025 / 6.0,
            xy_half_range_m: Some(0.0085),
            gap_range_m: Some([0.001, 0.0022]),
            ..TableSpec::default()
        }
    }

    /// The one-pass assembly as it was before the two-stage split (Vector3 sums, cross
    /// product, Φ rows from `magnet_data`), on the same pair lattice.
    fn one_pass_assembly(model: &DirectModel, plate: &PlateModel, pairs: &PairLattice) -> Vec<f32> {
        let (centers, phi_rows) = magnet_data(model, plate);
        let [nx, ny, nz] = pairs.grid.n;
        let n_out = N_WRENCH + plate.n_flexible();
        let mut values = Vec::with_capacity(nx * ny * nz * n_out);
        for iz in 0..nz {
            for iy in 0..ny {
                for ix in 0..nx {
                    let mut acc = vec![0.0; n_out];
                    for ty in &pairs.types {
                        for &(j, m, s) in &ty.members {
                            let ux = (ix as i64 - m[0] - ty.k_lo[0]) as usize;
                            let uy = (iy as i64 - m[1] - ty.k_lo[1]) as usize;
                            let p = ty.force[(iz * ty.nk[1] + uy) * ty.nk[0] + ux];
                            let f = s * Vector3::from(p);
                            let tq = centers[j].cross(&f);
                            for c in 0..3 {
                                acc[c] += f[c];
                                acc[3 + c] += tq[c];
                            }
                            for (k, ph) in phi_rows[j].iter().enumerate() {
                                acc[N_WRENCH + k] += ph[0] * f.x + ph[1] * f.y + ph[2] * f.z;
                            }
                        }
                    }
                    values.extend(acc.iter().map(|a| *a as f32));
                }
            }
        }
        values
    }

    #[test]
    fn two_stage_nominal_tables_equal_the_one_pass_sum_bit_for_bit() {
        let (model, plate) = setup();
        let spec = coarse_spec();
        let pairs = PairLattices::build(&model, &spec, 2, &|_| {}).unwrap();
        let t = CouplingTables::assemble(&pairs, &model, &plate, None, 2, &|_| {}).unwrap();
        for layer in [Layer::Top, Layer::Bottom] {
            let reference = one_pass_assembly(&model, &plate, pairs.layer(layer));
            let tab = t.table(layer);
            for (i, node) in reference.chunks_exact(tab.n_out).enumerate() {
                for (o, v) in node.iter().enumerate() {
                    assert_eq!(
                        tab.node_value(i, o),
                        *v,
                        "{} node {i} output {o}",
                        layer.name()
                    );
                }
            }
        }
        // explicit unit errors are the nominal plate: same key, same numbers
        let n = model.n_magnets();
        let unit = MagnetErrors {
            remanence_scale: vec![1.0; n],
            shift_m: vec![[0.0; 3]; n],
        };
        let t1 = CouplingTables::assemble(&pairs, &model, &plate, Some(&unit), 2, &|_| {}).unwrap();
        assert_eq!(t1, t);
        assert_eq!(t.key, table_key(&model, &plate, &spec).unwrap());
    }

    /// §3.7 scatter (1 % remanence, 50 µm placement in x, y and z) on every magnet: stage 2's
    /// first-order shift against the direct model with the magnets displaced, at table nodes
    /// (no interpolation error), relative to each output's peak; and the size of the effect.
    #[test]
    fn magnet_scatter_tables_match_the_direct_model_with_displaced_magnets_at_nodes() {
        let (model, plate) = setup();
        let spec = coarse_spec();
        // the coarse xy spacing τ_p/6 keeps the test fast; the gradient is a difference on the
        // pair lattice, so the default τ_p/12 is a little better (docs/coupling.md)
        let n = model.n_magnets();
        let errors = MagnetErrors::random(n, 0.01, [50e-6; 3], 42);
        let pairs = PairLattices::build(&model, &spec, 2, &|_| {}).unwrap();
        let t0 = std::time::Instant::now();
        let t =
            CouplingTables::assemble(&pairs, &model, &plate, Some(&errors), 2, &|_| {}).unwrap();
        println!("stage 2 with errors: {:.2} s", t0.elapsed().as_secs_f64());
        let nominal = CouplingTables::assemble(&pairs, &model, &plate, None, 2, &|_| {}).unwrap();
        assert_ne!(t.key, nominal.key);
        for layer in [Layer::Top, Layer::Bottom] {
            let tab = t.table(layer);
            let g = &tab.grid;
            let (mut worst, mut effect) = (0.0f64, f64::INFINITY);
            let mut out = vec![0.0; tab.n_out];
            let mut out0 = vec![0.0; tab.n_out];
            // interior and edge nodes (the z ends use one-sided differences)
            for (i, j, k) in [(0, 0, 0), (3, 2, 1), (2, 4, 3), (1, 1, 3)] {
                let d = [
                    g.origin_m[0] + i as f64 * g.spacing_m[0],
                    g.origin_m[1] + j as f64 * g.spacing_m[1],
                    g.origin_m[2] + k as f64 * g.spacing_m[2],
                ];
                tab.eval(&d, &mut out).unwrap();
                nominal.eval(layer, &d, &mut out0).unwrap();
                let r = direct_outputs_with_errors(&model, &plate, layer, &d, &errors).unwrap();
                let (mut w, mut e) = (0.0f64, 0.0f64);
                for o in 0..tab.n_out {
                    w = w.max((out[o] - r[o]).abs() / tab.peak[o]);
                    e = e.max((out0[o] - r[o]).abs() / tab.peak[o]);
                }
                worst = worst.max(w);
                effect = effect.min(e);
            }
            println!(
                "{}: first-order shift error / peak {worst:.2e}; smallest effect of the errors {effect:.2e}",
                layer.name()
            );
            assert!(worst < 4e-4 && worst < 0.1 * effect, "{worst} {effect}");
        }
    }

    #[test]
    fn magnet_errors_of_the_wrong_length_or_too_large_are_errors() {
        let g = Geometry::reference();
        let n = g.plate.magnets.len();
        let h = [0.002, 0.002, 0.0004];
        let e = MagnetErrors {
            remanence_scale: vec![1.0; n - 1],
            shift_m: vec![],
        };
        let msg = e.validate(n, &h).unwrap_err();
        assert!(
            msg.contains("remanence_scale") && msg.contains(&format!("{}", n - 1)),
            "{msg}"
        );
        let mut e = MagnetErrors::random(n, 0.01, [50e-6; 3], 1);
        assert!(e.validate(n, &h).is_ok());
        e.shift_m[3][2] = 0.0003;
        let msg = e.validate(n, &h).unwrap_err();
        assert!(msg.contains("shift_m[3][2]"), "{msg}");
    }

    /// C¹: at interior cell boundaries in x, y and z the one-sided slopes (second-order
    /// differences over ε = h/100 on each side) agree to 1e-3 of peak/h for every output; a
    /// C⁰-only interpolant (e.g. a wrong derivative weight) jumps by O(h·f″).
    #[test]
    fn lookup_first_derivative_is_continuous_across_cell_boundaries() {
        let (model, plate) = setup();
        let tables = CouplingTables::build(&model, &plate, &coarse_spec(), 2, &|_| {}).unwrap();
        let tab = &tables.top;
        let g = &tab.grid;
        let n = tab.n_out;
        let (mut fm, mut fp) = (vec![vec![0.0; n]; 3], vec![vec![0.0; n]; 3]);
        let mut worst = 0.0f64;
        for axis in 0..3 {
            let h = g.spacing_m[axis];
            let eps = 0.01 * h;
            for node in [1, 2] {
                let mut b = [
                    g.origin_m[0] + 1.37 * g.spacing_m[0],
                    g.origin_m[1] + 2.61 * g.spacing_m[1],
                    g.origin_m[2] + 1.45 * g.spacing_m[2],
                ];
                b[axis] = g.origin_m[axis] + node as f64 * h;
                for k in 0..3 {
                    let (mut m, mut p) = (b, b);
                    m[axis] -= k as f64 * eps;
                    p[axis] += k as f64 * eps;
                    tab.eval(&m, &mut fm[k]).unwrap();
                    tab.eval(&p, &mut fp[k]).unwrap();
                }
                for o in 0..n {
                    let left = (3.0 * fm[0][o] - 4.0 * fm[1][o] + fm[2][o]) / (2.0 * eps);
                    let right = (-3.0 * fp[0][o] + 4.0 * fp[1][o] - fp[2][o]) / (2.0 * eps);
                    worst = worst.max((left - right).abs() * h / tab.peak[o]);
                }
            }
        }
        println!("worst slope jump · h / peak: {worst:.2e}");
        assert!(worst < 1e-3, "{worst}");
    }

    #[test]
    fn a_truncated_or_corrupted_cache_is_rejected_and_rebuilt() {
        let (model, plate) = setup();
        // coarse and small: these tests check exactness at nodes and the cache, not accuracy
        let spec = TableSpec {
            spacing_xy_m: 0.025 / 6.0,
            xy_half_range_m: Some(0.0085),
            gap_range_m: Some([0.001, 0.0022]),
            ..TableSpec::default()
        };
        let dir = std::env::temp_dir().join(format!("dlpm-coupling-test-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let t = CouplingTables::load_or_build(&dir, &model, &plate, &spec, 2, &|_| {}).unwrap();
        let path = CouplingTables::cache_path(&dir, t.key);
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(CouplingTables::from_bytes(&bytes, t.key).unwrap(), t);
        assert!(CouplingTables::from_bytes(&bytes[..bytes.len() - 1], t.key).is_err());
        let mut bad = bytes.clone();
        bad[100] ^= 1;
        assert!(CouplingTables::from_bytes(&bad, t.key).is_err());
        assert!(CouplingTables::from_bytes(&bytes, t.key ^ 1).is_err());
        std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
        let log = std::sync::Mutex::new(String::new());
        let t2 = CouplingTables::load_or_build(&dir, &model, &plate, &spec, 2, &|s| {
            log.lock().unwrap().push_str(s)
        })
        .unwrap();
        assert_eq!(t2, t);
        assert!(log.lock().unwrap().contains("rebuilding"));
        let t3 = CouplingTables::load_or_build(&dir, &model, &plate, &spec, 2, &|_| {}).unwrap();
        assert_eq!(t3, t);
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// Full range, full gap range: build time, size, interpolation time and the worst errors at
    /// 200 random positions per layer. `cargo test -p dlpm --lib full_range -- --ignored --nocapture`
    #[test]
    #[ignore]
    fn full_range_tables_match_the_direct_model_within_0_2_percent() {
        let (model, plate) = setup();
        let spec = TableSpec::default();
        // the default tables from target/coupling-cache (built there, ~90 s, when missing)
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/coupling-cache");
        let t0 = std::time::Instant::now();
        let tables =
            CouplingTables::load_or_build(&dir, &model, &plate, &spec, 2, &|s| eprintln!("{s}"))
                .unwrap();
        println!("load or build {:.1} s", t0.elapsed().as_secs_f64());
        let bytes = tables.to_bytes().unwrap();
        println!("size {} bytes; grid {:?}", bytes.len(), tables.top.grid);
        let mut out = vec![0.0; tables.top.n_out];
        let n = 200_000;
        let t1 = std::time::Instant::now();
        let mut s = 0.0;
        for i in 0..n {
            let x = -0.17 + 0.34 * (i as f64 / n as f64);
            let d = [x, 0.3 * x, tables.top.grid.origin_m[2] + 0.001];
            tables.eval(Layer::Top, &d, &mut out).unwrap();
            s += out[2];
        }
        println!(
            "eval {:.0} ns per coil ({s:.3})",
            t1.elapsed().as_nanos() as f64 / n as f64
        );
        for (layer, seed) in [(Layer::Top, 11), (Layer::Bottom, 12)] {
            let worst = compare(&model, &plate, &tables, layer, 200, seed);
            let max = worst.iter().cloned().fold(0.0, f64::max);
            println!("{} peaks {}", layer.name(), fmt(&tables.table(layer).peak));
            println!(
                "{} worst error / peak: {}; max {max:.2e}",
                layer.name(),
                fmt(&worst)
            );
            assert!(max < 2e-3);
        }
    }

    /// The error of neglecting the coil's orientation relative to the plate: the direct model at
    /// rotated poses (|χ|, |ψ| = 1 mrad, |ζ| = 10 mrad) vs [R·F; R·τ; F_f] from the table at
    /// Δ = Rᵀ(c − t). `cargo test -p dlpm --lib coupling::tests::rotation -- --ignored --nocapture`
    #[test]
    #[ignore]
    fn rotation_neglect_error_is_below_0_3_percent_for_1_mrad_tilt_and_below_5_percent_for_10_mrad_yaw(
    ) {
        let (model, plate) = setup();
        let spec = TableSpec {
            xy_half_range_m: Some(0.0125),
            gap_range_m: Some([0.0005, 0.003]),
            ..TableSpec::default()
        };
        let tab = build_layer(&model, &plate, &spec, Layer::Top, 2, &|_| {}).unwrap();
        let (_, phi_rows) = magnet_data(&model, &plate);
        let coil = model.layer_coil(Layer::Top).unwrap();
        let c = Vector3::from(coil.center_m);
        let com_z = model.geometry().plate.mass_properties().com_build_m.z;
        for rot in [
            [1e-3, 0.0, 0.0],
            [0.0, 1e-3, 0.0],
            [0.0, 0.0, 10e-3],
            [1e-3, -1e-3, 10e-3],
        ] {
            let mut worst = vec![0.0f64; tab.n_out];
            for d0 in [[0.004, -0.003], [-0.008, 0.006], [0.0, 0.0]] {
                let pose = Pose::from_array([
                    c.x - d0[0],
                    c.y - d0[1],
                    0.0015 + com_z,
                    rot[0],
                    rot[1],
                    rot[2],
                ]);
                let r = pose.rotation();
                let delta = r.transpose() * (c - pose.translation());
                let mut out = vec![0.0; tab.n_out];
                tab.eval(&[delta.x, delta.y, delta.z], &mut out).unwrap();
                let f_t = r * Vector3::new(out[0], out[1], out[2]);
                let tq_t = r * Vector3::new(out[3], out[4], out[5]);
                let (f, w) = model.coil_forces(&pose, &coil).unwrap();
                let mut direct = w.to_vec();
                for k in 0..plate.n_flexible() {
                    direct.push(
                        f.iter()
                            .zip(&phi_rows)
                            .map(|(fj, ph)| {
                                let fp = r.transpose() * fj;
                                ph[k][0] * fp.x + ph[k][1] * fp.y + ph[k][2] * fp.z
                            })
                            .sum::<f64>(),
                    );
                }
                let mut table = vec![f_t.x, f_t.y, f_t.z, tq_t.x, tq_t.y, tq_t.z];
                table.extend_from_slice(&out[6..]);
                for o in 0..tab.n_out {
                    worst[o] = worst[o].max((table[o] - direct[o]).abs() / tab.peak[o]);
                }
            }
            let max = worst.iter().cloned().fold(0.0, f64::max);
            println!(
                "rotation {rot:?}: worst / peak {}; max {max:.2e}",
                fmt(&worst)
            );
            let bound = if rot[2] == 0.0 { 3e-3 } else { 5e-2 };
            assert!(max < bound, "{rot:?}: {max} ≥ {bound}");
        }
    }
}
#[cfg(test)]
mod timing {
    use super::*;
    use crate::force::Quadrature;
    use crate::plate::PlateSpec;
    use crate::rng::Rng;

    /// Min and median over repetitions of 40 lookups on the full cached default table
    /// (`dlpm coupling --build-tables target/coupling-cache` first): the min filters out the
    /// other users of a shared machine. `cargo test --release -p dlpm --lib coupling::timing -- --ignored --nocapture`
    #[test]
    #[ignore]
    fn lookup_timing_on_the_full_default_table() {
        let g = Geometry::reference();
        let model = DirectModel::new(&g, Quadrature::default()).unwrap();
        let plate = PlateModel::new(&PlateSpec::default()).unwrap();
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/coupling-cache");
        let t =
            CouplingTables::load_or_build(&dir, &model, &plate, &TableSpec::default(), 2, &|s| {
                eprintln!("{s}")
            })
            .unwrap();
        let mut rng = Rng::new(3);
        let pool: Vec<(Layer, [f64; 3])> = (0..1 << 16)
            .map(|i| {
                let layer = if i % 2 == 0 {
                    Layer::Top
                } else {
                    Layer::Bottom
                };
                let gr = &t.table(layer).grid;
                (
                    layer,
                    std::array::from_fn(|a| {
                        gr.origin_m[a] + rng.uniform() * (gr.upper_m(a) - gr.origin_m[a])
                    }),
                )
            })
            .collect();
        let n_out = t.top.n_out;
        let mut out = vec![0.0; 40 * n_out];
        let stats = |name: &str, f: &mut dyn FnMut(usize)| {
            let mut v: Vec<f64> = (0..2000)
                .map(|r| {
                    let t0 = std::time::Instant::now();
                    f(r);
                    t0.elapsed().as_nanos() as f64
                })
                .collect();
            v.sort_by(|a, b| a.total_cmp(b));
            println!(
                "{name}: min {:.0} ns, median {:.0} ns",
                v[0],
                v[v.len() / 2]
            );
        };
        stats("40 one by one, random", &mut |r| {
            let b = &pool[(r * 40) % (pool.len() - 40)..][..40];
            for (q, col) in b.iter().zip(out.chunks_exact_mut(n_out)) {
                t.eval(q.0, &q.1, col).unwrap();
            }
        });
        stats("40 eval_many, random", &mut |r| {
            let b = &pool[(r * 40) % (pool.len() - 40)..][..40];
            t.eval_many(b, &mut out).unwrap();
        });
        let same: Vec<(Layer, [f64; 3])> = vec![pool[0]; 40];
        stats("40 eval_many, one position 40 times (L1)", &mut |_| {
            t.eval_many(&same, &mut out).unwrap();
        });
        stats("40 windows only", &mut |r| {
            let b = &pool[(r * 40) % (pool.len() - 40)..][..40];
            for q in b {
                std::hint::black_box(t.table(q.0).window(&q.1).unwrap());
            }
        });
        let ws: Vec<Window> = pool[..40]
            .iter()
            .map(|q| t.table(q.0).window(&q.1).unwrap())
            .collect();
        stats("40 accumulate only, warm", &mut |_| {
            for (q, (w, col)) in pool[..40]
                .iter()
                .zip(ws.iter().zip(out.chunks_exact_mut(n_out)))
            {
                t.table(q.0).accumulate(w, col);
            }
        });
        stats("40 eval_many, warm", &mut |_| {
            t.eval_many(&pool[..40], &mut out).unwrap();
        });
        println!("{}", out[2]);
        let t0 = std::time::Instant::now();
        let name = default_tables_file_name().unwrap();
        println!(
            "default_tables_file_name {name}: {:.2} ms",
            t0.elapsed().as_secs_f64() * 1e3
        );
        let t0 = std::time::Instant::now();
        let _ =
            CouplingTables::from_bytes(&std::fs::read(dir.join(&name)).unwrap(), t.key).unwrap();
        println!(
            "load (read + check + decode) {:.2} s",
            t0.elapsed().as_secs_f64()
        );
        let t0 = std::time::Instant::now();
        let pairs =
            PairLattices::load_or_build(&dir, &model, &TableSpec::default(), 2, &|_| {}).unwrap();
        println!("pair lattices load {:.2} s", t0.elapsed().as_secs_f64());
        for errors in [
            None,
            Some(MagnetErrors::random(
                model.n_magnets(),
                0.01,
                [50e-6, 50e-6, 0.0],
                1,
            )),
        ] {
            let t0 = std::time::Instant::now();
            let tt = CouplingTables::assemble(&pairs, &model, &plate, errors.as_ref(), 2, &|_| {})
                .unwrap();
            println!(
                "stage 2 ({}) {:.2} s",
                if errors.is_some() {
                    "with errors"
                } else {
                    "nominal"
                },
                t0.elapsed().as_secs_f64()
            );
            if errors.is_none() {
                assert_eq!(tt, t);
            }
        }
    }
}
