//! Building the tables: stage 1, the per-type pair lattices evaluated with the direct model
//! (nominal magnets, 60–135 s once, then cached); stage 2, the exact lattice sums at every table
//! node for a plate model and optional magnet errors (seconds); and the direct outputs the tables
//! are checked against.

use super::*;
use crate::em::force::DirectModel;
use crate::geometry::{Geometry, Layer, Pose};
use crate::mechanics::plate::PlateModel;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicUsize, Ordering};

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

/// Errors of the true magnets (docs/design.md §3.7), one entry per magnet in the order of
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
pub(super) fn magnet_data(
    model: &DirectModel,
    plate: &PlateModel,
) -> (Vec<Vector3<f64>>, Vec<Vec<[f64; 3]>>) {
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
