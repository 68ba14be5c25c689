//! The tables on disk: keys of everything the tables depend on, the framed and checksummed file
//! format, and the atomic write (a temporary file renamed), so that a truncated or concurrent
//! file is never read as valid and a bad one is rebuilt.

use super::*;
use crate::em::force::{DirectModel, Quadrature};
use crate::geometry::Geometry;
use crate::mechanics::plate::{PlateModel, PlateSpec};
use std::path::{Path, PathBuf};

/// Cache file format version: bump when the table layout or the build changes.
const FORMAT_VERSION: u64 = 3;
const MAGIC: &[u8; 8] = b"DLPMCPL3";
/// Pair-lattice (stage 1) file format version and magic.
const PAIR_FORMAT_VERSION: u64 = 2;
const PAIR_MAGIC: &[u8; 8] = b"DLPMPAR2";

/// The hash of the cache keys (FNV-1a, 64 bit).
pub use crate::shared::fnv1a64;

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
/// Φ_f^I) without its damping ratios, the magnet errors (`None` or nominal errors: "nominal")
/// and the format version. Needs no `DirectModel` or `PlateModel` (≈ 0.1 ms: a JSON of the
/// geometry), so an FMU can name its shipped file without building anything.
pub fn table_key_of(
    geometry: &Geometry,
    quadrature: &Quadrature,
    plate: &PlateSpec,
    spec: &TableSpec,
    errors: Option<&MagnetErrors>,
) -> Result<u64, String> {
    let pk = pair_key_of(geometry, quadrature, spec)?;
    // The damping sets how the modes move, not their shapes, so not the tables. In the key it
    // gave the plant and the shipped tables, when their ζ differed, two names for
    // byte-identical tables: the plant never found the file in its FMU and built its own.
    let shapes = PlateSpec {
        damping_ratio: 0.0,
        damping_ratio_per_mode: Vec::new(),
        ..plate.clone()
    };
    let p = serde_json::to_string(&shapes).map_err(|e| format!("plate spec: {e}"))?;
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

impl PairLattices {
    /// Cache path of a pair key in `dir`.
    pub fn cache_path(dir: &Path, key: u64) -> PathBuf {
        dir.join(format!("coupling-pairs-{key:016x}.bin"))
    }

    pub fn to_bytes(&self) -> Result<Vec<u8>, String> {
        let payload = postcard::to_stdvec(self).map_err(|e| format!("coupling pairs: {e}"))?;
        Ok(crate::shared::frame(PAIR_MAGIC, self.key, &payload))
    }

    pub fn from_bytes(bytes: &[u8], expected_key: u64) -> Result<Self, String> {
        let payload = crate::shared::unframe(bytes, PAIR_MAGIC, expected_key, "coupling cache")?;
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
        crate::shared::save_atomic(dir, &path, &t.to_bytes()?, "coupling cache")?;
        log(&format!("coupling pair lattices saved to {path:?}"));
        Ok(t)
    }
}
impl CouplingTables {
    /// Cache file framing: magic, key, payload length, payload, checksum of the payload.
    pub fn to_bytes(&self) -> Result<Vec<u8>, String> {
        let payload = postcard::to_stdvec(self).map_err(|e| format!("coupling cache: {e}"))?;
        Ok(crate::shared::frame(MAGIC, self.key, &payload))
    }

    /// Parses a cache file; Err (with the reason) on a wrong magic, key, length or checksum.
    pub fn from_bytes(bytes: &[u8], expected_key: u64) -> Result<Self, String> {
        let payload = crate::shared::unframe(bytes, MAGIC, expected_key, "coupling cache")?;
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
        crate::shared::save_atomic(dir, &path, &self.to_bytes()?, "coupling cache")?;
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
