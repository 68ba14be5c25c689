//! `modelDescription.xml`, generated from the variable table with `fmi-schema`.
//!
//! Units: the schema types carry `unit` on a `SimpleType`, so every unit used gets a
//! `<Unit>` (with SI base exponents) and a `<SimpleType>` named after its quantity, and each Real
//! variable with a unit declares that type. The GUID is a hash of everything else in the file, so
//! it changes whenever the interface does, and an FMU binary only accepts its own description.
//!
//! Ranges: fmi-schema's ScalarVariable elements have no `min`/`max`, so a variable with a range
//! declares a `SimpleType` that carries it, named after its quantity and the range (e.g.
//! `Length [-0.2, 0.2]`, `Integer [0, 3]`), one per distinct unit and range. The bounds are
//! those the layer checks on every set.

use crate::instance::LAYER_CATEGORIES;
use crate::units::{self, Unit};
use crate::variables::{Causality, Initial, Table, TableBuilder, Value, Var, VarType};
use crate::Slave;
use fmi_schema::fmi2 as md;
use sha2::{Digest, Sha256};

/// The table and handles of a model.
pub fn table_of<S: Slave>() -> (Table, S::Vars) {
    let mut b = TableBuilder::new();
    let vars = S::declare(&mut b);
    (b.build(), vars)
}

/// `causality`, `variability`, `initial` and `base_unit`: the table's enums and a unit's SI
/// exponents as the types of the fmi-schema
/// module in scope as `md` (`fmi_schema::fmi2` here, `fmi3` in the FMI 3.0 layer; the variants
/// have the same names in both).
#[doc(hidden)]
#[macro_export]
macro_rules! __schema_conversions {
    () => {
        fn causality(c: $crate::variables::Causality) -> md::Causality {
            use $crate::variables::Causality;
            match c {
                Causality::Parameter => md::Causality::Parameter,
                Causality::CalculatedParameter => md::Causality::CalculatedParameter,
                Causality::Input => md::Causality::Input,
                Causality::Output => md::Causality::Output,
                Causality::Local => md::Causality::Local,
                Causality::Independent => md::Causality::Independent,
            }
        }

        fn variability(v: $crate::variables::Variability) -> md::Variability {
            use $crate::variables::Variability;
            match v {
                Variability::Constant => md::Variability::Constant,
                Variability::Fixed => md::Variability::Fixed,
                Variability::Tunable => md::Variability::Tunable,
                Variability::Discrete => md::Variability::Discrete,
                Variability::Continuous => md::Variability::Continuous,
            }
        }

        /// The SI exponents of a unit (kg, m, s, A, rad), zeros left out.
        fn base_unit(u: &$crate::units::Unit) -> Option<md::BaseUnit> {
            let nz = |x: i32| if x != 0 { Some(x) } else { None };
            u.base.map(|[kg, m, s, a, rad]| md::BaseUnit {
                kg: nz(kg),
                m: nz(m),
                s: nz(s),
                a: nz(a),
                rad: nz(rad),
                ..Default::default()
            })
        }

        fn initial(i: $crate::variables::Initial) -> md::Initial {
            use $crate::variables::Initial;
            match i {
                Initial::Exact => md::Initial::Exact,
                Initial::Approx => md::Initial::Approx,
                Initial::Calculated => md::Initial::Calculated,
            }
        }
    };
}

crate::__schema_conversions!();

pub fn used_units(table: &Table) -> Vec<&'static Unit> {
    let mut out: Vec<&'static Unit> = vec![];
    for v in &table.vars {
        if let Some(u) = v.unit.and_then(units::lookup) {
            if !out.iter().any(|x| x.name == u.name) {
                out.push(u);
            }
        }
    }
    out
}

/// The declared type of a variable with a range: (name, element), or None without a range.
fn ranged_type(v: &Var) -> Option<(String, md::SimpleTypeElement)> {
    if v.min.is_none() && v.max.is_none() {
        return None;
    }
    let bound = |b: Option<f64>| b.map_or(String::new(), |x| x.to_string());
    let range = format!("[{}, {}]", bound(v.min), bound(v.max));
    match v.vtype {
        VarType::Real => {
            let u = v.unit.and_then(units::lookup);
            Some((
                format!("{} {range}", u.map_or("Real", |u| u.quantity)),
                md::SimpleTypeElement::Real(md::RealAttributes {
                    quantity: u.map(|u| u.quantity.to_string()),
                    unit: u.map(|u| u.name.to_string()),
                    min: v.min,
                    max: v.max,
                    ..Default::default()
                }),
            ))
        }
        VarType::Integer => Some((
            format!("Integer {range}"),
            md::SimpleTypeElement::Integer(md::IntegerAttributes {
                quantity: None,
                min: v.min,
                max: v.max,
            }),
        )),
        VarType::Boolean | VarType::String => None,
    }
}

/// The description without its UnitDefinitions and TypeDefinitions, which come separately (see
/// [`to_xml`]).
fn description_with_guid<S: Slave>(
    table: &Table,
    guid: &str,
) -> (
    md::Fmi2ModelDescription,
    md::UnitDefinitions,
    md::TypeDefinitions,
) {
    let info = S::info();
    let units_used = used_units(table);
    let unit_definitions = md::UnitDefinitions {
        units: units_used
            .iter()
            .map(|u| md::Fmi2Unit {
                name: u.name.to_string(),
                base_unit: base_unit(u),
                display_unit: vec![],
            })
            .collect(),
    };
    let mut types: Vec<md::SimpleType> = units_used
        .iter()
        .map(|u| md::SimpleType {
            name: u.quantity.to_string(),
            description: None,
            elem: md::SimpleTypeElement::Real(md::RealAttributes {
                quantity: Some(u.quantity.to_string()),
                unit: Some(u.name.to_string()),
                ..Default::default()
            }),
        })
        .collect();
    for (name, elem) in table.vars.iter().filter_map(ranged_type) {
        if !types.iter().any(|t| t.name == name) {
            types.push(md::SimpleType {
                name,
                description: None,
                elem,
            });
        }
    }
    let type_definitions = md::TypeDefinitions { types };
    let variables = table
        .vars
        .iter()
        .enumerate()
        .map(|(vr, v)| {
            let declared_type = ranged_type(v).map(|(name, _)| name).or_else(|| {
                v.unit
                    .and_then(units::lookup)
                    .map(|u| u.quantity.to_string())
            });
            let elem = match (v.vtype, &v.start) {
                (VarType::Real, s) => md::ScalarVariableElement::Real(md::Real {
                    declared_type,
                    start: match s {
                        Some(Value::Real(x)) => Some(*x),
                        _ => None,
                    },
                    ..Default::default()
                }),
                (VarType::Integer, s) => md::ScalarVariableElement::Integer(md::Integer {
                    declared_type,
                    start: match s {
                        Some(Value::Integer(x)) => Some(*x),
                        _ => None,
                    },
                }),
                (VarType::Boolean, s) => md::ScalarVariableElement::Boolean(md::Boolean {
                    declared_type: None,
                    start: match s {
                        Some(Value::Boolean(x)) => Some(*x),
                        _ => None,
                    },
                }),
                (VarType::String, _) => md::ScalarVariableElement::String,
            };
            md::ScalarVariable {
                name: v.name.clone(),
                value_reference: vr as u32,
                description: Some(v.description.clone()),
                causality: causality(v.causality),
                variability: Some(variability(v.variability)),
                initial: v.initial.map(initial),
                elem,
            }
        })
        .collect();
    // ModelStructure indices are 1-based positions in ModelVariables.
    let unknown = |i: usize| md::Fmi2VariableDependency {
        index: (i + 1) as u32,
        ..Default::default()
    };
    let outputs = table
        .vars
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .map(|(i, _)| unknown(i))
        .collect();
    let initial_unknowns = table
        .vars
        .iter()
        .enumerate()
        .filter(|(_, v)| {
            (v.causality == Causality::Output
                && matches!(v.initial, Some(Initial::Approx | Initial::Calculated)))
                || v.causality == Causality::CalculatedParameter
        })
        .map(|(i, _)| unknown(i))
        .collect();
    let mut categories: Vec<md::Category> = LAYER_CATEGORIES
        .iter()
        .chain(info.log_categories.iter())
        .map(|(n, d)| md::Category {
            name: n.to_string(),
            description: Some(d.to_string()),
        })
        .collect();
    categories.dedup_by(|a, b| a.name == b.name);
    let d = md::Fmi2ModelDescription {
        fmi_version: "2.0".into(),
        model_name: info.model_name.into(),
        guid: guid.into(),
        description: Some(info.description.into()),
        author: Some(info.author.into()),
        version: Some(info.version.into()),
        generation_tool: Some(format!("fmi2 layer {} (Rust)", env!("CARGO_PKG_VERSION"))),
        variable_naming_convention: Some("structured".into()),
        number_of_event_indicators: Some(0),
        co_simulation: Some(md::CoSimulation {
            model_identifier: info.model_identifier.into(),
            needs_execution_tool: Some(false),
            can_handle_variable_communication_step_size: Some(true),
            can_interpolate_inputs: Some(false),
            max_output_derivative_order: Some(0),
            can_run_asynchronuously: Some(false),
            can_be_instantiated_only_once_per_process: Some(false),
            can_not_use_memory_management_functions: Some(true),
            can_get_and_set_fmu_state: Some(true),
            can_serialize_fmu_state: Some(true),
            provides_directional_derivative: Some(false),
            ..Default::default()
        }),
        log_categories: Some(md::LogCategories { categories }),
        default_experiment: Some(md::DefaultExperiment {
            start_time: Some(info.default_start_time),
            stop_time: Some(info.default_stop_time),
            tolerance: None,
            step_size: Some(info.default_step_size),
        }),
        unit_definitions: None,
        type_definitions: None,
        model_variables: md::ModelVariables { variables },
        model_structure: md::ModelStructure {
            outputs: md::Outputs { unknowns: outputs },
            derivatives: md::Derivatives::default(),
            initial_unknowns: md::InitialUnknowns {
                unknowns: initial_unknowns,
            },
        },
        ..Default::default()
    };
    (d, unit_definitions, type_definitions)
}

fn to_xml(
    parts: &(
        md::Fmi2ModelDescription,
        md::UnitDefinitions,
        md::TypeDefinitions,
    ),
    table: &Table,
) -> String {
    use fmi_schema::traits::FmiModelDescription;
    use hard_xml::XmlWrite;
    let fail = |e: &dyn std::fmt::Display| format!("<!-- cannot serialise: {e} -->");
    // fmi-schema 0.8 writes UnitDefinitions and TypeDefinitions after LogCategories and
    // DefaultExperiment, but the FMI 2.0 schema wants them right after CoSimulation: write the
    // description without them, then insert them (written by fmi-schema too) where they belong.
    let (d, units, types) = parts;
    let mut body = d.serialize().unwrap_or_else(|e| fail(&e));
    let mut insert = String::new();
    if !units.units.is_empty() {
        insert.push_str(&units.to_string().unwrap_or_else(|e| fail(&e)));
    }
    if !types.types.is_empty() {
        insert.push_str(&types.to_string().unwrap_or_else(|e| fail(&e)));
    }
    if let Some(pos) = body.find("<LogCategories") {
        body.insert_str(pos, &insert);
    }
    // fmi-schema's String element has no `start` attribute, but FMI 2.0 requires one on a
    // parameter with initial="exact": add it to exactly those elements, in order.
    let mut out = String::with_capacity(body.len() + 1024);
    let mut rest = body.as_str();
    let mut strings = table.vars.iter().filter(|v| v.vtype == VarType::String);
    while let Some(pos) = rest.find("<String/>") {
        out.push_str(&rest[..pos]);
        match strings.next().and_then(|v| v.start.as_ref()) {
            Some(Value::String(s)) => {
                out.push_str(&format!("<String start=\"{}\"/>", xml_escape(s)))
            }
            _ => out.push_str("<String/>"),
        }
        rest = &rest[pos + "<String/>".len()..];
    }
    out.push_str(rest);
    // An empty <Derivatives/> is not valid against the schema (Unknown has minOccurs 1).
    let out = out.replace("<Derivatives/>", "");
    pretty(&format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n{out}\n"
    ))
}

pub fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// One element per line, indented: the committed files are read and diffed by people.
pub fn pretty(xml: &str) -> String {
    let mut out = String::with_capacity(xml.len() * 2);
    let mut depth: usize = 0;
    let mut i = 0;
    let b = xml.as_bytes();
    while i < b.len() {
        if b[i] == b'<' {
            let end = match xml[i..].find('>') {
                Some(e) => i + e + 1,
                None => b.len(),
            };
            let tag = &xml[i..end];
            let closing = tag.starts_with("</");
            let selfclosing = tag.ends_with("/>") || tag.starts_with("<?") || tag.starts_with("<!");
            if closing {
                depth = depth.saturating_sub(1);
            }
            if !out.is_empty() && !out.ends_with('\n') {
                out.push('\n');
            }
            out.push_str(&"  ".repeat(depth));
            out.push_str(tag);
            if !closing && !selfclosing {
                depth += 1;
            }
            i = end;
        } else {
            let end = xml[i..].find('<').map(|e| i + e).unwrap_or(b.len());
            let text = xml[i..end].trim();
            out.push_str(text);
            i = end;
        }
    }
    out.push('\n');
    out
}

/// GUID: SHA-256 of the description written with a placeholder GUID, as 8-4-4-4-12 hex.
pub fn guid<S: Slave>(table: &Table) -> String {
    once_per_model::<S>(2, || {
        hash_id(&to_xml(&description_with_guid::<S>(table, "{}"), table))
    })
}

/// `compute`'s identifier of model `S` for FMI version `version`, computed once per process.
/// The description is a function of the model type alone (its table is what `S::declare`
/// declares), and writing and hashing it took about a quarter of an instantiation of the plant.
pub fn once_per_model<S: 'static>(version: u8, compute: impl FnOnce() -> String) -> String {
    use std::collections::HashMap;
    use std::sync::Mutex;
    type Ids = Mutex<Option<HashMap<(std::any::TypeId, u8), String>>>;
    static IDS: Ids = Mutex::new(None);
    let key = (std::any::TypeId::of::<S>(), version);
    let known = IDS.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(id) = known.as_ref().and_then(|m| m.get(&key)) {
        return id.clone();
    }
    // computed without the lock held; two first calls at once compute the same value
    drop(known);
    let id = compute();
    IDS.lock()
        .unwrap_or_else(|e| e.into_inner())
        .get_or_insert_with(HashMap::new)
        .insert(key, id.clone());
    id
}

/// The first 128 bits of the SHA-256 of `text` as `{8-4-4-4-12}` hex: the FMI 2.0 GUID and the
/// FMI 3.0 instantiation token, each of its own description written with a placeholder.
pub fn hash_id(text: &str) -> String {
    let h = Sha256::digest(text.as_bytes());
    let hex: String = h.iter().take(16).map(|b| format!("{b:02x}")).collect();
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &hex[0..8],
        &hex[8..12],
        &hex[12..16],
        &hex[16..20],
        &hex[20..32]
    )
}

/// The model description of a model, as written into its FMU.
pub fn model_description_xml<S: Slave>() -> String {
    let (table, _) = table_of::<S>();
    let g = guid::<S>(&table);
    to_xml(&description_with_guid::<S>(&table, &g), &table)
}
