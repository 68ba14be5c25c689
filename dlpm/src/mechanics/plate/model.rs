//! The flexible plate's modal model [`PlateModel`]: built from a spec (assembly, eigenproblem,
//! updating), shared between instances of one process, and its geometric queries.

use super::*;
use crate::mechanics::rigid_body::RigidBody;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The flexible plate's modal model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlateModel {
    pub spec: PlateSpec,
    /// Rigid-body properties: `RigidBody::from_spec`, i.e. the discrete magnet plate's
    /// (`geometry::MagnetPlate::mass_properties`) when the spec came from the geometry (the
    /// default), plus the corner mass. Its centre of mass is the origin of frame T.
    pub rigid: RigidBody,
    pub(super) grid: Grid,
    /// Mode coefficients with the mode index innermost: [field][m][n][k], so one pass over the
    /// basis evaluates every mode at a point (vectorised, no allocation).
    pub(super) coeffs: Vec<f64>,
    /// ω_k of the discrete model of this spec (with its modulus factor and corner mass),
    /// before updating, rad/s.
    pub model_omega_rad_s: Vec<f64>,
    /// ω_k used in (3), after updating, rad/s, ascending.
    pub omega_rad_s: Vec<f64>,
    /// ζ_k, (3).
    pub zeta: Vec<f64>,
    pub update: Option<UpdateReport>,
    /// The contact candidates of [`Self::lowest_point_z_m`] (frame T) with every mode's z
    /// deflection there, n_f values each: fixed body points, so evaluated once here instead
    /// of in every plant step (the same numbers: same function, same point). Not saved:
    /// recomputed from the rest on load (microseconds).
    #[serde(skip)]
    pub(super) contact: Vec<([f64; 3], [f64; MAX_MODES])>,
}

/// Magic of a saved plate model ([`PlateModel::to_bytes`]); bump the digit when its fields
/// change meaning.
const PLATE_MAGIC: &[u8; 8] = b"DLPMPLT1";

impl PlateModel {
    /// Builds the model (assembly, eigenproblem, updating). About 0.1–1 s for p = 12.
    pub fn new(spec: &PlateSpec) -> Result<Self, String> {
        spec.validate()?;
        let rigid = RigidBody::from_spec(spec)?;
        let disc = assemble(spec, &rigid);
        let nf = spec.n_flexible;
        let mut eig = solve_eigen(&disc, nf)?;
        let model_omega: Vec<f64> = eig.omega_sq.iter().map(|w2| w2.sqrt()).collect();

        // The controller's (nominal) plate: the updating is computed on it, and a perturbed
        // plate's modes take the sign of the nominal mode of the same index (dot product of
        // their w coefficients, same planform basis), so plant and controller agree on the sign
        // of q_f.
        let nominal = spec.nominal();
        let nominal_eig = if nominal == *spec {
            None
        } else {
            let rb = RigidBody::from_spec(&nominal)?;
            Some(solve_eigen(&assemble(&nominal, &rb), nf)?)
        };
        if let Some(ne) = &nominal_eig {
            let nb2 = disc.grid.nb * disc.grid.nb;
            for k in 0..nf {
                let dot: f64 = (W * nb2..(W + 1) * nb2)
                    .map(|i| eig.phi[(i, k)] * ne.phi[(i, k)])
                    .sum();
                if dot < 0.0 {
                    for i in 0..eig.phi.nrows() {
                        eig.phi[(i, k)] = -eig.phi[(i, k)];
                    }
                }
            }
        }
        let (omega, update) = if spec.updating.enabled {
            let nominal_omega: Vec<f64> = match &nominal_eig {
                None => model_omega.clone(),
                Some(e) => e.omega_sq.iter().map(|w2| w2.sqrt()).collect(),
            };
            let (omega, rep) = spec.updating.update(&nominal_omega, &model_omega);
            (omega, Some(rep))
        } else {
            (model_omega.clone(), None)
        };
        let zeta = (0..nf)
            .map(|k| {
                spec.damping_ratio_per_mode
                    .get(k)
                    .copied()
                    .unwrap_or(spec.damping_ratio)
            })
            .collect();
        let n = disc.grid.n_dof();
        let mut coeffs = vec![0.0; n * nf];
        for i in 0..n {
            for k in 0..nf {
                coeffs[i * nf + k] = eig.phi[(i, k)];
            }
        }
        let mut model = PlateModel {
            spec: spec.clone(),
            rigid,
            grid: disc.grid,
            coeffs,
            model_omega_rad_s: model_omega,
            omega_rad_s: omega,
            zeta,
            update,
            contact: Vec::new(),
        };
        model.set_contact();
        Ok(model)
    }

    fn set_contact(&mut self) {
        self.contact = self
            .contact_points()
            .into_iter()
            .map(|p| {
                let mut w = [0.0; MAX_MODES];
                self.mode_component(p, 2, &mut w);
                (p, w)
            })
            .collect();
    }

    /// Key of the model of `spec` on disk: the spec (everything [`Self::new`] reads), the
    /// file format and the source of the code that solves it (`DLPM_SOURCE_HASH`, a hash of
    /// this crate's source files made by its build script), so a file another build wrote is
    /// never taken for this one's result.
    pub fn key_of(spec: &PlateSpec) -> Result<u64, String> {
        let s = serde_json::to_string(spec).map_err(|e| format!("plate spec: {e}"))?;
        let text = format!(
            "{}|{}|{s}",
            String::from_utf8_lossy(PLATE_MAGIC),
            env!("DLPM_SOURCE_HASH")
        );
        Ok(crate::shared::fnv1a64(text.as_bytes()))
    }

    /// File name of the model of `spec` (in an FMU's resources or the cache directory).
    pub fn file_name(spec: &PlateSpec) -> Result<String, String> {
        Ok(format!("plate-{:016x}.bin", Self::key_of(spec)?))
    }

    /// The framed, checksummed file of this model (`shared::frame`, postcard payload).
    pub fn to_bytes(&self) -> Result<Vec<u8>, String> {
        let payload = postcard::to_stdvec(self).map_err(|e| format!("plate model: {e}"))?;
        Ok(crate::shared::frame(
            PLATE_MAGIC,
            Self::key_of(&self.spec)?,
            &payload,
        ))
    }

    /// The model of `spec` from a file of [`Self::to_bytes`]; Err (with the reason) when the
    /// file is of another spec, format or build, corrupt, or inconsistent.
    pub fn from_bytes(bytes: &[u8], spec: &PlateSpec) -> Result<Self, String> {
        let payload =
            crate::shared::unframe(bytes, PLATE_MAGIC, Self::key_of(spec)?, "plate model")?;
        let mut m: PlateModel =
            postcard::from_bytes(payload).map_err(|e| format!("plate model payload: {e}"))?;
        let nf = spec.n_flexible;
        if m.spec != *spec
            || m.omega_rad_s.len() != nf
            || m.model_omega_rad_s.len() != nf
            || m.zeta.len() != nf
            || m.coeffs.len() != m.grid.n_dof() * nf
            || m.grid.nb != spec.basis_degree + 1
        {
            return Err("plate model: inconsistent with its spec".into());
        }
        m.set_contact();
        Ok(m)
    }

    /// The model of `spec`: read from `shipped` (an FMU's resources) or the cache directory
    /// (`em::actuation::cache_dir`) when a valid file is there, else solved (0.1–0.3 s) and
    /// saved to the cache directory for the next process. The file holds exactly what
    /// [`Self::new`] returns (tested bit for bit); a file that fails its checks is solved
    /// again and replaced, and one that cannot be written only costs the next process the
    /// solve (logged).
    pub fn load_or_solve(
        spec: &PlateSpec,
        shipped: Option<&Path>,
        log: &dyn Fn(&str),
    ) -> Result<Self, String> {
        let name = Self::file_name(spec)?;
        let cache = crate::em::actuation::cache_dir();
        let read = |dir: &Path| -> Option<Self> {
            let path = dir.join(&name);
            let bytes = std::fs::read(&path).ok()?;
            Self::from_bytes(&bytes, spec)
                .map_err(|e| log(&format!("{e}: {path:?} not used")))
                .ok()
        };
        if let Some(m) = shipped.and_then(read).or_else(|| read(&cache)) {
            return Ok(m);
        }
        let m = PlateModel::new(spec)?;
        let path: PathBuf = cache.join(&name);
        if let Err(e) = m
            .to_bytes()
            .and_then(|b| crate::shared::save_atomic(&cache, &path, &b, "plate model"))
        {
            log(&format!("{e} (the next process solves the plate again)"));
        }
        Ok(m)
    }

    /// The same model as [`Self::new`] of an equal spec built earlier in this process, else
    /// [`Self::load_or_solve`] (and remembered). A co-simulation master that instantiates one
    /// plant after another (`cargo xtask reproduce` runs 8 per worker process) then solves
    /// each distinct plate once, and a second process not at all: the solve is deterministic,
    /// so the clone is what `new` would return. Keeps the last few specs (a model is ≈ 40 kB).
    pub fn shared(
        spec: &PlateSpec,
        shipped: Option<&Path>,
        log: &dyn Fn(&str),
    ) -> Result<Self, String> {
        static CACHE: Mutex<Vec<PlateModel>> = Mutex::new(Vec::new());
        const KEEP: usize = 4;
        let found = {
            let cache = CACHE.lock().unwrap_or_else(|e| e.into_inner());
            cache.iter().find(|m| m.spec == *spec).cloned()
        };
        if let Some(m) = found {
            return Ok(m);
        }
        let m = PlateModel::load_or_solve(spec, shipped, log)?;
        let mut cache = CACHE.lock().unwrap_or_else(|e| e.into_inner());
        if !cache.iter().any(|c| c.spec == *spec) {
            if cache.len() >= KEEP {
                cache.remove(0);
            }
            cache.push(m.clone());
        }
        Ok(m)
    }

    /// n_f.
    pub fn n_flexible(&self) -> usize {
        self.omega_rad_s.len()
    }

    /// If controlling the first `n_controlled` flexible modes (S_f) would cut through a
    /// near-degenerate pair, i.e. ω_{n+1}/ω_n − 1 < `relative_tolerance`, that relative gap;
    /// None when the cut is clean (docs/design.md §3.4 "Beware of symmetry").
    pub fn pair_split_by_cut(&self, n_controlled: usize, relative_tolerance: f64) -> Option<f64> {
        if n_controlled == 0 || n_controlled >= self.n_flexible() {
            return None;
        }
        let gap = self.omega_rad_s[n_controlled] / self.omega_rad_s[n_controlled - 1] - 1.0;
        (gap < relative_tolerance).then_some(gap)
    }

    /// Flexible frequencies used in (3), Hz.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.omega_rad_s
            .iter()
            .map(|w| w / (2.0 * std::f64::consts::PI))
            .collect()
    }

    /// Planform of the plate in frame T: (x_min, x_max, y_min, y_max), m.
    pub fn planform_t_m(&self) -> (f64, f64, f64, f64) {
        let g = &self.grid;
        (
            g.xc - g.half_a,
            g.xc + g.half_a,
            g.yc - g.half_b,
            g.yc + g.half_b,
        )
    }

    /// z of the top surface (top mirror) and of the magnets' bottom face in frame T, m.
    pub fn top_and_bottom_z_t_m(&self) -> (f64, f64) {
        let zc = self.rigid.com_g_m[2];
        (self.spec.stack_height_m() - zc, -zc)
    }

    /// Lowest point of the plate's underside in the stator/metrology frame at pose q_r with
    /// modal coordinates q_f (docs/design.md §3.6: contact when it reaches z = 0), m, and that point
    /// in frame T. Checks the bottom corners of the planform and the outer bottom corners of the
    /// side mirrors (exact rotation, flexible z deflection added): with rotations of ~1e-4 rad
    /// the rigid part (~10 µm across the plate) dominates the flexible one (nm–µm), whose
    /// extremes on a free plate sit at the corners for the low modes.
    pub fn lowest_point_z_m(&self, q_r: &[f64; 6], q_f: &[f64]) -> (f64, [f64; 3]) {
        let r = crate::geometry::rotation(q_r[3], q_r[4], q_r[5]);
        let nf = self.n_flexible();
        let mut best = (f64::INFINITY, self.contact[0].0);
        for (p, w) in &self.contact {
            let flex: f64 = w[..nf].iter().zip(q_f).map(|(a, b)| a * b).sum();
            let z = q_r[2] + r[(2, 0)] * p[0] + r[(2, 1)] * p[1] + r[(2, 2)] * p[2] + flex;
            if z < best.0 {
                best = (z, *p);
            }
        }
        best
    }

    /// The candidates of [`Self::lowest_point_z_m`] in frame T, in the order they are tried
    /// (the first of equal heights wins): the bottom corners of the planform, then the outer
    /// bottom corners of each side mirror.
    pub(super) fn contact_points(&self) -> Vec<[f64; 3]> {
        let (x0, x1, y0, y1) = self.planform_t_m();
        let (_, zbot) = self.top_and_bottom_z_t_m();
        let mut points = vec![
            [x0, y0, zbot],
            [x1, y0, zbot],
            [x0, y1, zbot],
            [x1, y1, zbot],
        ];
        for m in &self.spec.side_mirrors {
            let (lo, hi) = m.offset_range_m(self.spec.length_x_m, self.spec.width_y_m);
            let outer = if lo.abs() > hi.abs() { lo } else { hi };
            let z = m.z_bottom_m - self.rigid.com_g_m[2];
            let half = 0.5 * m.length_m;
            let c = self.g_to_t([0.0, 0.0, 0.0]);
            match m.face {
                MirrorFace::PlusX | MirrorFace::MinusX => {
                    let x = outer - self.rigid.com_g_m[0];
                    points.push([x, c[1] - half, z]);
                    points.push([x, c[1] + half, z]);
                }
                MirrorFace::PlusY | MirrorFace::MinusY => {
                    let y = outer - self.rigid.com_g_m[1];
                    points.push([c[0] - half, y, z]);
                    points.push([c[0] + half, y, z]);
                }
            }
        }
        points
    }

    /// z in frame T of the mid-height of layer `index` (0 = magnets: the depth of the magnet
    /// centres for Φ_f^I), m; None if there is no such layer.
    pub fn layer_mid_z_t_m(&self, index: usize) -> Option<f64> {
        let layers = &self.spec.layers;
        let layer = layers.get(index)?;
        let below: f64 = layers[..index].iter().map(|l| l.thickness_m).sum();
        Some(below + 0.5 * layer.thickness_m - self.rigid.com_g_m[2])
    }

    /// Converts a point of frame G (spec geometry: planform centre, bottom of magnets) to T.
    pub fn g_to_t(&self, p_g: [f64; 3]) -> [f64; 3] {
        let c = self.rigid.com_g_m;
        [p_g[0] - c[0], p_g[1] - c[1], p_g[2] - c[2]]
    }
}
/// Frequency parameters λ_k = ω_k a² √(ρh/D) of the first flexible modes of a homogeneous free
/// square plate of side a (Leissa's normalisation), from this Ritz model with degree p.
pub fn square_plate_lambdas(nu: f64, degree: usize, count: usize) -> Result<Vec<f64>, String> {
    let (a, h, e, rho) = (1.0, 0.01, 1.0e9, 1000.0);
    let mut spec = PlateSpec::homogeneous(a, a, h, e, nu, rho);
    spec.basis_degree = degree;
    spec.n_flexible = count;
    let model = PlateModel::new(&spec)?;
    let d = e * h.powi(3) / (12.0 * (1.0 - nu * nu));
    Ok(model
        .model_omega_rad_s
        .iter()
        .map(|w| w * a * a * (rho * h / d).sqrt())
        .collect())
}
