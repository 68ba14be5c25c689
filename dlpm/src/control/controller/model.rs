//! The controller's model of the motor [`NominalModel`]: nominal geometry, nominal plate and the
//! coupling tables built from them.

use crate::em::actuation::load_tables;
use crate::em::coupling::{CouplingTables, TableSpec};
use crate::em::force::{DirectModel, Quadrature};
use crate::geometry::Geometry;
use crate::mechanics::plate::{PlateModel, PlateSpec};
use std::path::Path;
use std::sync::Arc;

/// The controller's model of the motor: nominal geometry, nominal plate and the coupling tables
/// built from them (docs/design.md §3.3: the controller uses the nominal magnets). Shared between
/// controllers (the tables are ~30 MB).
#[derive(Debug)]
pub struct NominalModel {
    pub geometry: Geometry,
    pub plate: PlateModel,
    pub tables: Arc<CouplingTables>,
}

impl NominalModel {
    /// The reference geometry, the default (nominal) plate and default table grid; plate model
    /// and tables from `shipped` (an FMU's resources) if there, else the cache directory (built
    /// on a miss: the tables ~90 s on 2 threads, progress through `log`).
    pub fn reference(
        shipped: Option<&Path>,
        threads: usize,
        log: &dyn Fn(&str),
    ) -> Result<Self, String> {
        let geometry = Geometry::reference();
        // shipped beside the tables, else solved once per machine into the cache directory
        let plate = PlateModel::shared(&PlateSpec::default(), shipped, log)?;
        let model = DirectModel::new(&geometry, Quadrature::default())?;
        let tables = load_tables(
            shipped,
            &model,
            &plate,
            &TableSpec::default(),
            None,
            threads,
            log,
        )?;
        Ok(NominalModel {
            geometry,
            plate,
            tables,
        })
    }
}

/// The full nominal model and tables, loaded (or built, ~90 s the first time, then cached in
/// `actuation::cache_dir()`) once per process: for the tests of every module, the library's and
/// the command-line tool's (which is why it is public, though not part of the API).
#[doc(hidden)]
pub fn nominal_for_tests() -> &'static NominalModel {
    static M: std::sync::OnceLock<NominalModel> = std::sync::OnceLock::new();
    M.get_or_init(|| {
        NominalModel::reference(None, 2, &|s| eprintln!("{s}")).expect("nominal model and tables")
    })
}
