//! The FMI 3.0 `modelDescription.xml`, written with `fmi-schema`'s FMI 3 types from the same
//! variable table as the FMI 2.0 one ([`fmi2::description`]).
//!
//! What differs from FMI 2.0, and why:
//! - each array of the table is one variable with a `<Dimension start="n"/>` (FMI 3.0
//!   §2.4.7.6), named without brackets (`i`, not `i[1]`..`i[40]`) and with its first
//!   element's value reference, so every variable and array has the same value reference in
//!   both descriptions; its start is the list of the elements' starts;
//! - Real is `Float64`, Integer is `Int32` (the sizes the table stores), `min`/`max` are on the
//!   variable (the FMI 3 types have them there);
//! - a unit goes through a `Float64Type` named after its quantity, as in the FMI 2.0 file
//!   (fmi-schema's `Float64` variable has no `unit` attribute); an array whose elements have
//!   different units (a pose: m and rad) has none, and its description lists them;
//! - FMI 3.0 requires one independent variable: `time`, value reference [`TIME_VR`];
//! - the instantiation token is a hash of everything else in the file, as the FMI 2.0 GUID.

use crate::TIME_VR;
use fmi2::description::{hash_id, pretty, table_of, used_units};
use fmi2::units;
use fmi2::variables::{Causality, Initial, Table, Value, Var, VarType};
use fmi2::Slave;
use fmi_schema::fmi3 as md;
use fmi_schema::utils::AttrList;

/// Log categories of the layer, as in FMI 2.0 (the same names; the texts name the FMI 3.0
/// functions).
pub const LAYER_CATEGORIES: &[(&str, &str)] = &[
    (
        "logStatusWarning",
        "Warnings (on unless switched off by fmi3SetDebugLogging)",
    ),
    (
        "logStatusError",
        "Errors: every refused call and failed step says why (on unless switched off)",
    ),
    ("logStatusFatal", "Fatal errors (on unless switched off)"),
    (
        "logCalls",
        "Every fmi3 function call with its arguments (debug; off unless loggingOn)",
    ),
];

fmi2::__schema_conversions!();

/// FMI 3.0 name of a table type.
pub fn type_name(t: VarType) -> &'static str {
    match t {
        VarType::Real => "Float64",
        VarType::Integer => "Int32",
        VarType::Boolean => "Boolean",
        VarType::String => "String",
    }
}

/// One FMI 3.0 variable: a scalar of the table, or a whole array.
struct Item<'a> {
    name: &'a str,
    vr: u32,
    description: &'a str,
    elements: &'a [Var],
    dimension: Option<u64>,
}

fn items(table: &Table) -> Vec<Item<'_>> {
    let mut out = vec![];
    let mut vr = 0;
    while vr < table.vars.len() {
        match table.array_of(vr) {
            Some(a) => {
                out.push(Item {
                    name: &a.name,
                    vr: a.first as u32,
                    description: &a.description,
                    elements: &table.vars[a.first..a.first + a.len],
                    dimension: Some(a.len as u64),
                });
                vr = a.first + a.len;
            }
            None => {
                let v = &table.vars[vr];
                out.push(Item {
                    name: &v.name,
                    vr: vr as u32,
                    description: &v.description,
                    elements: std::slice::from_ref(v),
                    dimension: None,
                });
                vr += 1;
            }
        }
    }
    out
}

/// A property shared by all elements, else None.
fn common<T: PartialEq + Copy>(elements: &[Var], f: impl Fn(&Var) -> Option<T>) -> Option<T> {
    let x = f(&elements[0])?;
    elements.iter().all(|e| f(e) == Some(x)).then_some(x)
}

fn variable(item: &Item) -> md::Variable {
    let v0 = &item.elements[0];
    let dims: Vec<md::Dimension> = item
        .dimension
        .map(|n| vec![md::Dimension::Fixed(n)])
        .unwrap_or_default();
    let calculated = v0.initial == Some(Initial::Calculated);
    let min = common(item.elements, |e| e.min.map(f64::to_bits)).map(f64::from_bits);
    let max = common(item.elements, |e| e.max.map(f64::to_bits)).map(f64::from_bits);
    let name = item.name.to_string();
    let description = Some(item.description.to_string());
    let causality = Some(causality(v0.causality));
    let variability = Some(variability(v0.variability));
    let init = v0.initial.map(initial);
    match v0.vtype {
        VarType::Real => md::Variable::Float64(md::FmiFloat64 {
            name,
            value_reference: item.vr,
            description,
            causality,
            variability,
            declared_type: common(item.elements, |e| e.unit)
                .and_then(units::lookup)
                .map(|u| u.quantity.to_string()),
            dimensions: dims,
            start: (!calculated).then(|| {
                AttrList(
                    item.elements
                        .iter()
                        .map(|e| match e.start {
                            Some(Value::Real(x)) => x,
                            _ => 0.0,
                        })
                        .collect(),
                )
            }),
            initial: init,
            min,
            max,
            ..Default::default()
        }),
        VarType::Integer => md::Variable::Int32(md::FmiInt32 {
            name,
            value_reference: item.vr,
            description,
            causality,
            variability,
            dimensions: dims,
            start: (!calculated).then(|| {
                AttrList(
                    item.elements
                        .iter()
                        .map(|e| match e.start {
                            Some(Value::Integer(x)) => x,
                            _ => 0,
                        })
                        .collect(),
                )
            }),
            initial: init,
            min: min.map(|x| x as i32),
            max: max.map(|x| x as i32),
            ..Default::default()
        }),
        VarType::Boolean => md::Variable::Boolean(md::FmiBoolean {
            name,
            value_reference: item.vr,
            description,
            causality,
            variability,
            dimensions: dims,
            start: (!calculated).then(|| {
                AttrList(
                    item.elements
                        .iter()
                        .map(|e| matches!(e.start, Some(Value::Boolean(true))))
                        .collect(),
                )
            }),
            initial: init,
            ..Default::default()
        }),
        VarType::String => md::Variable::String(md::FmiString {
            name,
            value_reference: item.vr,
            description,
            causality,
            variability,
            dimensions: dims,
            start: if calculated {
                vec![]
            } else {
                item.elements
                    .iter()
                    .map(|e| md::StringStart {
                        value: match &e.start {
                            Some(Value::String(s)) => s.clone(),
                            _ => String::new(),
                        },
                    })
                    .collect()
            },
            initial: init,
            ..Default::default()
        }),
    }
}

fn description_with_token<S: Slave>(table: &Table, token: &str) -> md::Fmi3ModelDescription {
    let info = S::info();
    let mut units_used = used_units(table);
    // the unit of `time`, whether or not a variable of the table uses it
    if let Some(s) = units::lookup("s").filter(|s| !units_used.iter().any(|u| u.name == s.name)) {
        units_used.push(s);
    }
    let unit_definitions = md::UnitDefinitions {
        units: units_used
            .iter()
            .map(|u| md::Fmi3Unit {
                name: u.name.to_string(),
                base_unit: base_unit(u),
                ..Default::default()
            })
            .collect(),
    };
    let type_definitions = md::TypeDefinitions {
        type_definitions: units_used
            .iter()
            .map(|u| {
                md::TypeDefinition::Float64(md::Float64Type {
                    name: u.quantity.to_string(),
                    quantity: Some(u.quantity.to_string()),
                    unit: Some(u.name.to_string()),
                    ..Default::default()
                })
            })
            .collect(),
    };
    let items = items(table);
    let time = md::Variable::Float64(md::FmiFloat64 {
        name: "time".into(),
        value_reference: TIME_VR,
        description: Some("Simulation time".into()),
        causality: Some(md::Causality::Independent),
        variability: Some(md::Variability::Continuous),
        declared_type: units::lookup("s").map(|u| u.quantity.to_string()),
        ..Default::default()
    });
    let variables = std::iter::once(time)
        .chain(items.iter().map(variable))
        .collect();
    let unknown = |vr: u32| md::Fmi3Unknown {
        value_reference: vr,
        ..Default::default()
    };
    let mut unknowns: Vec<md::VariableDependency> = items
        .iter()
        .filter(|i| i.elements[0].causality == Causality::Output)
        .map(|i| md::VariableDependency::Output(unknown(i.vr)))
        .collect();
    unknowns.extend(
        items
            .iter()
            .filter(|i| {
                let v = &i.elements[0];
                (v.causality == Causality::Output
                    && matches!(v.initial, Some(Initial::Approx | Initial::Calculated)))
                    || v.causality == Causality::CalculatedParameter
            })
            .map(|i| md::VariableDependency::InitialUnknown(unknown(i.vr))),
    );
    let mut categories: Vec<md::Category> = LAYER_CATEGORIES
        .iter()
        .chain(info.log_categories.iter())
        .map(|(n, d)| md::Category {
            name: n.to_string(),
            description: Some(d.to_string()),
            ..Default::default()
        })
        .collect();
    categories.dedup_by(|a, b| a.name == b.name);
    md::Fmi3ModelDescription {
        fmi_version: "3.0".into(),
        model_name: info.model_name.into(),
        instantiation_token: token.into(),
        description: Some(info.description.into()),
        author: Some(info.author.into()),
        version: Some(info.version.into()),
        generation_tool: Some(format!("fmi3 layer {} (Rust)", env!("CARGO_PKG_VERSION"))),
        variable_naming_convention: Some("structured".into()),
        co_simulation: Some(md::Fmi3CoSimulation {
            model_identifier: info.model_identifier.into(),
            needs_execution_tool: Some(false),
            can_be_instantiated_only_once_per_process: Some(false),
            can_get_and_set_fmu_state: Some(true),
            can_serialize_fmu_state: Some(true),
            provides_directional_derivatives: Some(false),
            provides_adjoint_derivatives: Some(false),
            provides_per_element_dependencies: Some(false),
            can_handle_variable_communication_step_size: Some(true),
            max_output_derivative_order: Some(0),
            provides_intermediate_update: Some(false),
            might_return_early_from_do_step: Some(false),
            can_return_early_after_intermediate_update: Some(false),
            has_event_mode: Some(false),
            provides_evaluate_discrete_states: Some(false),
            ..Default::default()
        }),
        unit_definitions: (!unit_definitions.units.is_empty()).then_some(unit_definitions),
        type_definitions: (!type_definitions.type_definitions.is_empty())
            .then_some(type_definitions),
        log_categories: Some(md::LogCategories { categories }),
        default_experiment: Some(md::DefaultExperiment {
            start_time: Some(info.default_start_time),
            stop_time: Some(info.default_stop_time),
            step_size: Some(info.default_step_size),
            ..Default::default()
        }),
        model_variables: md::ModelVariables { variables },
        model_structure: md::ModelStructure { unknowns },
        ..Default::default()
    }
}

fn to_xml(d: &md::Fmi3ModelDescription) -> String {
    use fmi_schema::traits::FmiModelDescription;
    let body = d
        .serialize()
        .unwrap_or_else(|e| format!("<!-- cannot serialise: {e} -->"));
    // fmi-schema 0.8 writes the ampere exponent of a BaseUnit as `a`; the FMI 3.0 schema's
    // attribute is `A` (fmi3Unit.xsd). Only BaseUnit elements have an attribute of that name.
    let mut fixed = String::with_capacity(body.len());
    let mut rest = body.as_str();
    while let Some(pos) = rest.find("<BaseUnit ") {
        let end = rest[pos..].find('>').map_or(rest.len(), |e| pos + e);
        fixed.push_str(&rest[..pos]);
        fixed.push_str(&rest[pos..end].replace(" a=\"", " A=\""));
        rest = &rest[end..];
    }
    fixed.push_str(rest);
    let body = fixed;
    pretty(&format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n{body}\n"
    ))
}

/// Instantiation token: the hash of the description written with a placeholder token, in the
/// form of the FMI 2.0 GUID ([`hash_id`]).
pub fn instantiation_token<S: Slave>(table: &Table) -> String {
    fmi2::description::once_per_model::<S>(3, || {
        hash_id(&to_xml(&description_with_token::<S>(table, "{}")))
    })
}

/// The FMI 3.0 model description of a model, as written into its FMU.
pub fn model_description_xml<S: Slave>() -> String {
    let (table, _) = table_of::<S>();
    let token = instantiation_token::<S>(&table);
    to_xml(&description_with_token::<S>(&table, &token))
}
