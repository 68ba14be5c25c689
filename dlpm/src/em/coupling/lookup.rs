//! The tables at run time: the grid, the node blocks laid out one cache line each, and the C¹
//! cubic Hermite lookup of a coil's outputs per ampere at its offset from the plate.

use super::*;
use crate::geometry::Layer;
use serde::{Deserialize, Serialize};

/// Number of wrench outputs [Fx Fy Fz τx τy τz] (N/A, N·m/A).
pub const N_WRENCH: usize = 6;

/// Regular 3-D grid: node (i, j, k) at (x0 + i·hx, y0 + j·hy, z0 + k·hz), m.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Grid3 {
    pub origin_m: [f64; 3],
    pub spacing_m: [f64; 3],
    pub n: [usize; 3],
}

impl Grid3 {
    pub fn upper_m(&self, axis: usize) -> f64 {
        // through i64: the same exact integer as `usize as f64`, one instruction instead of
        // the unsigned conversion's six (this runs three times per lookup)
        self.origin_m[axis] + self.spacing_m[axis] * (self.n[axis] as i64 - 1) as f64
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
    #[serde(with = "node_bytes")]
    pub values: Vec<NodeBlock>,
    /// max |output| over the nodes (N/A, N·m/A), the "peak" of each output.
    pub peak: Vec<f64>,
}

/// The nodes on disk: their f32 as one byte string, little-endian, 64 bytes a block. postcard
/// writes it as a length and the bytes, so reading a table is one pass over its 34 MB instead
/// of 8.5 M visits of a deserialiser, one per f32.
mod node_bytes {
    use super::{NodeBlock, BLOCK};
    use serde::de::{Error, Visitor};
    use serde::{Deserializer, Serializer};

    const BYTES: usize = 4 * BLOCK;
    const _: () = assert!(std::mem::size_of::<NodeBlock>() == BYTES);

    pub fn serialize<S: Serializer>(v: &[NodeBlock], s: S) -> Result<S::Ok, S::Error> {
        let mut bytes = Vec::with_capacity(v.len() * BYTES);
        for b in v {
            for x in b.0 {
                bytes.extend_from_slice(&x.to_le_bytes());
            }
        }
        s.serialize_bytes(&bytes)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<NodeBlock>, D::Error> {
        struct Nodes;
        impl Visitor<'_> for Nodes {
            type Value = Vec<NodeBlock>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                write!(f, "table nodes as bytes, a multiple of {BYTES}")
            }
            fn visit_bytes<E: Error>(self, b: &[u8]) -> Result<Self::Value, E> {
                if !b.len().is_multiple_of(BYTES) {
                    return Err(E::invalid_length(b.len(), &self));
                }
                let mut v = vec![NodeBlock([0.0; BLOCK]); b.len() / BYTES];
                for (blk, c) in v.iter_mut().zip(b.chunks_exact(BYTES)) {
                    for (x, w) in blk.0.iter_mut().zip(c.chunks_exact(4)) {
                        *x = f32::from_le_bytes([w[0], w[1], w[2], w[3]]);
                    }
                }
                Ok(v)
            }
            fn visit_byte_buf<E: Error>(self, b: Vec<u8>) -> Result<Self::Value, E> {
                self.visit_bytes(&b)
            }
        }
        d.deserialize_bytes(Nodes)
    }
}

/// Hermite weights on the 4-node window starting at `start` for coordinate u (in cells).
#[inline]
fn axis_weights(u: f64, n: usize) -> (usize, [f64; 4]) {
    // truncation, not floor(): floor is a libm call without SSE4.1 (x86_64 baseline), and for
    // u < 0 (within the tolerance) both give cell 0 after the clamp
    let i = (u as isize).clamp(0, n as isize - 2);
    // the same value as `i as usize as f64`, without the unsigned conversion
    let t = u - i as f64;
    let i = i as usize;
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
pub(super) struct Window {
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

    pub(super) fn window(&self, delta_m: &[f64; 3]) -> Result<Window, String> {
        self.window_inside(delta_m)
            .ok_or_else(|| self.outside_message(delta_m))
    }

    /// [`Self::window`] without the message: None when Δ is outside the grid (beyond the
    /// 1e-9 m tolerance). Inlined, so that it compiles with the instruction set of its caller.
    #[inline(always)]
    fn window_inside(&self, delta_m: &[f64; 3]) -> Option<Window> {
        let g = &self.grid;
        let mut w = Window {
            starts: [0; 3],
            ws: [[0.0; 4]; 3],
        };
        for (a, &x) in delta_m.iter().enumerate() {
            if !(x >= g.origin_m[a] - 1e-9 && x <= g.upper_m(a) + 1e-9) {
                return None;
            }
            let u = (x - g.origin_m[a]) / g.spacing_m[a];
            (w.starts[a], w.ws[a]) = axis_weights(u, g.n[a]);
        }
        Some(w)
    }

    /// The error of a Δ outside the grid, naming the first axis outside.
    #[cold]
    fn outside_message(&self, delta_m: &[f64; 3]) -> String {
        let g = &self.grid;
        for (a, &x) in delta_m.iter().enumerate() {
            if !(x >= g.origin_m[a] - 1e-9 && x <= g.upper_m(a) + 1e-9) {
                return format!(
                    "coupling table ({}) Δ{}: expected in [{}, {}] m, got {x}",
                    self.layer.name(),
                    ["x", "y", "z"][a],
                    g.origin_m[a],
                    g.upper_m(a)
                );
            }
        }
        format!(
            "coupling table ({}): Δ {delta_m:?} is inside",
            self.layer.name()
        )
    }

    /// One lookup of a one-block table (n_out ≤ 16) into `out` (n_out values), or false when
    /// Δ is outside the grid (`out` then untouched): the window, the accumulation
    /// ([`Self::accumulate_one_block`]) and the f32 → f64 conversion (exact) in one inlined
    /// body, so that the AVX copies of [`CouplingTables::eval_many_warm`] compile all of it
    /// for their instruction set and nothing crosses a call or the stack between the parts.
    #[inline(always)]
    fn eval_one_block(&self, delta_m: &[f64; 3], out: &mut [f64]) -> bool {
        let Some(w) = self.window_inside(delta_m) else {
            return false;
        };
        let acc = self.accumulate_one_block(&w);
        for (o, a) in out.iter_mut().zip(&acc) {
            *o = *a as f64;
        }
        true
    }

    /// Σ over the 4×4×4 window of w_x·w_y·w_z·node, in f32 (64 terms: ~1e-6 relative). The 4
    /// x-nodes of a row are contiguous (4 cache lines); one slice per row, no per-node checks.
    pub(super) fn accumulate(&self, w: &Window, out: &mut [f64]) {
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
    pub(super) fn accumulate_one_block(&self, w: &Window) -> [f32; BLOCK] {
        let g = &self.grid;
        let wx: [f32; 4] = w.ws[0].map(|v| v as f32);
        // the 16 row weights w_z·w_y up front (the same products and roundings as inside the
        // loop), so that a row costs its loads, multiplies and adds and a broadcast
        let mut wzy = [0f32; 16];
        for (kz, wz) in w.ws[2].iter().enumerate() {
            for (ky, wy) in w.ws[1].iter().enumerate() {
                wzy[4 * kz + ky] = (wz * wy) as f32;
            }
        }
        // one bounds check for the window instead of one per row: the row index grows with
        // kz and ky, so every row lies at or before the last one
        let last = ((w.starts[2] + 3) * g.n[1] + w.starts[1] + 3) * g.n[0] + w.starts[0];
        let mut acc = [0f32; BLOCK];
        if last + 4 > self.values.len() {
            return acc; // unreachable: the window is inside the grid
        }
        for kz in 0..4 {
            let plane = (w.starts[2] + kz) * g.n[1] + w.starts[1];
            for ky in 0..4 {
                let wzy = wzy[4 * kz + ky];
                let row = (plane + ky) * g.n[0] + w.starts[0];
                // SAFETY: row + 4 <= last + 4 <= values.len() (checked above)
                let [n0, n1, n2, n3] =
                    unsafe { &*(self.values.as_ptr().add(row) as *const [NodeBlock; 4]) };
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
    pub(super) unsafe fn accumulate_one_block_avx(&self, w: &Window) -> [f32; BLOCK] {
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
    pub(super) unsafe fn accumulate_one_block_avx512(&self, w: &Window) -> [f32; BLOCK] {
        self.accumulate_one_block(w)
    }

    /// Asks the cache for the lines of a window (a hint: no effect on the result).
    #[inline]
    fn prefetch(&self, w: &Window) {
        // elsewhere no prefetch instruction is used: the hint is a no-op
        #[cfg(not(target_arch = "x86_64"))]
        let _ = w;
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

impl PairLattices {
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
        self.eval_many_impl(queries, out)
    }

    /// [`Self::eval_many`] without the prefetch, for positions at or next to those of the
    /// previous call (a time-stepping simulation: the plate moves a few µm per 10 kHz step,
    /// a 2.08 mm cell in hundreds of steps), whose lines are still in the cache: there the 64
    /// prefetches per lookup cost more than they save (docs/engineering/performance.md: 40 lookups 14.1
    /// against 21.6 µs, and 0.25 s of CPU in 30 000 closed-loop samples). Same numbers.
    ///
    /// One lookup after the other, each fused (window, accumulation, conversion) and, for
    /// one-block tables, the whole batch compiled for AVX-512F or AVX when the CPU has it
    /// (chosen at run time; bit-identical to the SSE2 baseline, as
    /// [`CouplingTable::accumulate_one_block_avx`] is, tested).
    pub fn eval_many_warm(
        &self,
        queries: &[(Layer, [f64; 3])],
        out: &mut [f64],
    ) -> Result<(), String> {
        let n_out = self.check_many_len(queries, out)?;
        if self.top.blocks_per_node != 1 || self.bottom.blocks_per_node != 1 {
            for (q, (layer, d)) in queries.iter().enumerate() {
                let tab = self.table(*layer);
                let w = tab
                    .window(d)
                    .map_err(|e| format!("coupling eval_many query {q}: {e}"))?;
                tab.accumulate(&w, &mut out[q * n_out..(q + 1) * n_out]);
            }
            return Ok(());
        }
        #[cfg(target_arch = "x86_64")]
        let outside = if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU has AVX-512F (checked just above).
            unsafe { self.eval_many_warm_avx512(queries, out, n_out) }
        } else if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU has AVX (checked just above).
            unsafe { self.eval_many_warm_avx(queries, out, n_out) }
        } else {
            self.eval_many_warm_one_block(queries, out, n_out)
        };
        #[cfg(not(target_arch = "x86_64"))]
        let outside = self.eval_many_warm_one_block(queries, out, n_out);
        match outside {
            None => Ok(()),
            Some(q) => {
                let (layer, d) = &queries[q];
                Err(format!(
                    "coupling eval_many query {q}: {}",
                    self.table(*layer).outside_message(d)
                ))
            }
        }
    }

    /// The body of [`Self::eval_many_warm`] for one-block tables, in the baseline instruction
    /// set: the index of the first query outside its grid, if any.
    #[inline(always)]
    pub(super) fn eval_many_warm_one_block(
        &self,
        queries: &[(Layer, [f64; 3])],
        out: &mut [f64],
        n_out: usize,
    ) -> Option<usize> {
        for (q, ((layer, d), col)) in queries.iter().zip(out.chunks_exact_mut(n_out)).enumerate() {
            if !self.table(*layer).eval_one_block(d, col) {
                return Some(q);
            }
        }
        None
    }

    /// [`Self::eval_many_warm_one_block`] compiled for AVX (same operations per lane in the
    /// same order, no fused multiply-add: bit-identical, tested).
    ///
    /// # Safety
    /// The CPU must support AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    pub(super) unsafe fn eval_many_warm_avx(
        &self,
        queries: &[(Layer, [f64; 3])],
        out: &mut [f64],
        n_out: usize,
    ) -> Option<usize> {
        self.eval_many_warm_one_block(queries, out, n_out)
    }

    /// [`Self::eval_many_warm_one_block`] compiled for AVX-512F (bit-identical, tested).
    ///
    /// # Safety
    /// The CPU must support AVX-512F.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn eval_many_warm_avx512(
        &self,
        queries: &[(Layer, [f64; 3])],
        out: &mut [f64],
        n_out: usize,
    ) -> Option<usize> {
        self.eval_many_warm_one_block(queries, out, n_out)
    }

    /// n_out, or the error of an `out` whose length is not n_out per query.
    fn check_many_len(&self, queries: &[(Layer, [f64; 3])], out: &[f64]) -> Result<usize, String> {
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
        Ok(n_out)
    }

    fn eval_many_impl(&self, queries: &[(Layer, [f64; 3])], out: &mut [f64]) -> Result<(), String> {
        let n_out = self.check_many_len(queries, out)?;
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
            tab.prefetch(&w);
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
}
