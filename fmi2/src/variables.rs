//! The variable table: the single source of truth for an FMU's interface.
//!
//! A model declares its variables once, through a [`TableBuilder`], and gets back typed handles
//! ([`Real`], [`RealArray`], ...). From the same table come the value references the C ABI
//! serves, the checks on every get and set (type, causality, variability, range, finiteness), and
//! the generated `modelDescription.xml` ([`crate::description`]). Arrays use FMI 2.0 structured
//! names with 1-based indices (`i[1]` .. `i[40]`) and occupy consecutive value references.

use serde::{Deserialize, Serialize};

/// FMI base type of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
    String,
}

impl VarType {
    pub fn name(self) -> &'static str {
        match self {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
            VarType::String => "String",
        }
    }
}

/// FMI 2.0 causality.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
    Independent,
}

/// FMI 2.0 variability.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

/// FMI 2.0 `initial` attribute.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

/// A start or current value.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
}

/// One scalar variable of the table.
#[derive(Clone, Debug)]
pub struct Var {
    pub name: String,
    pub vtype: VarType,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Option<Initial>,
    pub start: Option<Value>,
    /// Unit (a name from [`crate::units::UNITS`]); Real only.
    pub unit: Option<&'static str>,
    pub description: String,
    /// Inclusive bounds checked on every set (Real and Integer).
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// Index of this variable in its type's value array of the [`Store`].
    pub slot: usize,
}

impl Var {
    /// May the master set this variable in the given phase? (FMI 2.0 §2.2.7 and the
    /// co-simulation state table, footnotes 1–3.)
    pub fn settable_in(&self, phase: SetPhase) -> bool {
        settable(self.causality, self.variability, self.initial, phase)
    }
}

fn settable(
    causality: Causality,
    variability: Variability,
    initial: Option<Initial>,
    phase: SetPhase,
) -> bool {
    if variability == Variability::Constant {
        return false;
    }
    match phase {
        SetPhase::Instantiated => {
            matches!(initial, Some(Initial::Exact | Initial::Approx))
                || causality == Causality::Input
        }
        SetPhase::Initialization => {
            initial == Some(Initial::Exact) || causality == Causality::Input
        }
        SetPhase::Stepping => {
            causality == Causality::Input
                || (causality == Causality::Parameter && variability == Variability::Tunable)
        }
    }
}

/// What every get and set checks of a variable, packed (32 bytes, two to a cache line) apart
/// from its [`Var`] (≈ 170 bytes with the name and description): a step's gets and sets of
/// some 200 values touch these lines only, and the `Var` only to word a refusal.
#[derive(Clone, Copy, Debug)]
pub struct Checks {
    pub slot: u32,
    pub vtype: VarType,
    pub causality: Causality,
    /// Settable in [`SetPhase`] `k`: bit k.
    settable: u8,
    /// The declared range, ±∞ when none (Real and Integer).
    min: f64,
    max: f64,
}

impl Checks {
    fn of(v: &Var) -> Self {
        let mut settable_bits = 0u8;
        for (k, phase) in [
            SetPhase::Instantiated,
            SetPhase::Initialization,
            SetPhase::Stepping,
        ]
        .into_iter()
        .enumerate()
        {
            if v.settable_in(phase) {
                settable_bits |= 1 << k;
            }
        }
        Checks {
            slot: v.slot as u32,
            vtype: v.vtype,
            causality: v.causality,
            settable: settable_bits,
            min: v.min.unwrap_or(f64::NEG_INFINITY),
            max: v.max.unwrap_or(f64::INFINITY),
        }
    }

    /// [`Var::settable_in`].
    #[inline]
    pub fn settable_in(&self, phase: SetPhase) -> bool {
        let k = match phase {
            SetPhase::Instantiated => 0,
            SetPhase::Initialization => 1,
            SetPhase::Stepping => 2,
        };
        self.settable & (1 << k) != 0
    }

    /// Whether `x` is within the declared range ([`Var::check_range`] words the refusal).
    #[inline]
    pub fn in_range(&self, x: f64) -> bool {
        !(x < self.min || x > self.max)
    }
}

impl Var {
    /// [`Var::settable_in`] as a message naming the variable and the ABI's state.
    pub fn check_settable(&self, phase: SetPhase, state: &str) -> Result<(), String> {
        if self.settable_in(phase) {
            Ok(())
        } else {
            Err(format!(
                "`{}` ({:?}, {:?}) cannot be set in state {state}",
                self.name, self.causality, self.variability
            ))
        }
    }

    /// The declared range (inclusive), checked on every set by both ABIs.
    pub fn check_range(&self, x: &Value) -> Result<(), String> {
        let x = match x {
            Value::Real(x) => *x,
            Value::Integer(i) => *i as f64,
            _ => return Ok(()),
        };
        let unit = || self.unit.map(|u| format!(" {u}")).unwrap_or_default();
        if let Some(lo) = self.min.filter(|lo| x < *lo) {
            return Err(format!(
                "`{}` = {x} is below its minimum {lo}{}",
                self.name,
                unit()
            ));
        }
        if let Some(hi) = self.max.filter(|hi| x > *hi) {
            return Err(format!(
                "`{}` = {x} is above its maximum {hi}{}",
                self.name,
                unit()
            ));
        }
        Ok(())
    }
}

/// The phases in which `fmi2Set*` is allowed at all.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SetPhase {
    Instantiated,
    Initialization,
    Stepping,
}

/// Handle to a Real scalar.
#[derive(Clone, Copy, Debug)]
pub struct Real(pub usize);
/// Handle to an Integer scalar.
#[derive(Clone, Copy, Debug)]
pub struct Integer(pub usize);
/// Handle to a Boolean scalar.
#[derive(Clone, Copy, Debug)]
pub struct Boolean(pub usize);
/// Handle to a String scalar.
#[derive(Clone, Copy, Debug)]
pub struct Str(pub usize);
/// Handle to consecutive Real scalars `name[1..=len]`.
#[derive(Clone, Copy, Debug)]
pub struct RealArray {
    pub first: usize,
    pub len: usize,
}
/// Handle to consecutive Integer scalars `name[1..=len]`.
#[derive(Clone, Copy, Debug)]
pub struct IntegerArray {
    pub first: usize,
    pub len: usize,
}

/// Description of one variable (or array) before it gets its value reference.
#[derive(Clone, Debug)]
pub struct Decl {
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Option<Initial>,
    pub unit: Option<&'static str>,
    pub description: String,
    pub min: Option<f64>,
    pub max: Option<f64>,
}

impl Decl {
    fn new(
        causality: Causality,
        variability: Variability,
        initial: Option<Initial>,
        description: &str,
    ) -> Self {
        Decl {
            causality,
            variability,
            initial,
            unit: None,
            description: description.to_string(),
            min: None,
            max: None,
        }
    }
    /// A fixed parameter the master may set before or during initialisation.
    pub fn parameter(description: &str) -> Self {
        Self::new(
            Causality::Parameter,
            Variability::Fixed,
            Some(Initial::Exact),
            description,
        )
    }
    /// A tunable parameter, settable between steps too.
    pub fn tunable(description: &str) -> Self {
        Self::new(
            Causality::Parameter,
            Variability::Tunable,
            Some(Initial::Exact),
            description,
        )
    }
    /// A parameter computed by the FMU from the others (FMI `calculatedParameter`).
    pub fn calculated(description: &str) -> Self {
        Self::new(
            Causality::CalculatedParameter,
            Variability::Fixed,
            Some(Initial::Calculated),
            description,
        )
    }
    /// A sampled (discrete) input, held between communication points.
    pub fn input(description: &str) -> Self {
        Self::new(Causality::Input, Variability::Discrete, None, description)
    }
    /// A continuous-time input (Real only).
    pub fn continuous_input(description: &str) -> Self {
        Self::new(Causality::Input, Variability::Continuous, None, description)
    }
    /// A continuous-time output (Real only), computed by the FMU.
    pub fn output(description: &str) -> Self {
        Self::new(
            Causality::Output,
            Variability::Continuous,
            Some(Initial::Calculated),
            description,
        )
    }
    /// A discrete output, changing only at communication points.
    pub fn discrete_output(description: &str) -> Self {
        Self::new(
            Causality::Output,
            Variability::Discrete,
            Some(Initial::Calculated),
            description,
        )
    }
    pub fn unit(mut self, unit: &'static str) -> Self {
        self.unit = Some(unit);
        self
    }
    pub fn range(mut self, min: f64, max: f64) -> Self {
        self.min = Some(min);
        self.max = Some(max);
        self
    }
}

/// `decl` for element k of an array, with `{k}` in its description replaced by k + 1.
fn numbered(decl: Decl) -> impl Fn(usize) -> Decl {
    move |k| Decl {
        description: decl.description.replace("{k}", &(k + 1).to_string()),
        ..decl.clone()
    }
}

/// An array of the table: in FMI 2.0 the scalars `name[1]` .. `name[len]`, in FMI 3.0 one
/// variable `name` with a `<Dimension>` (FMI 3.0 §2.4.7.6), whose value reference is its first
/// element's (so both descriptions give every parameter and array the same reference).
#[derive(Clone, Debug)]
pub struct Array {
    pub name: String,
    /// Value reference (position in [`Table::vars`]) of the first element.
    pub first: usize,
    pub len: usize,
    /// What the array as a whole is, for the FMI 3.0 variable.
    pub description: String,
}

/// Builds the table; each call declares one variable or array and returns its handle.
#[derive(Default)]
pub struct TableBuilder {
    vars: Vec<Var>,
    counts: [usize; 4],
    arrays: Vec<Array>,
}

/// One description for a whole array from its elements' (for [`TableBuilder::real_array_with`],
/// whose elements are declared one by one): their common beginning, then the part that differs
/// per element, with each element's unit when the units differ (an FMI 3.0 array has one unit).
fn array_description(elements: &[Var]) -> String {
    let first = &elements[0].description;
    let mut prefix = first.len();
    for e in elements {
        prefix = prefix.min(
            first
                .char_indices()
                .zip(e.description.chars())
                .find(|((_, a), b)| a != b)
                .map_or(first.len().min(e.description.len()), |((i, _), _)| i),
        );
    }
    let mixed_units = elements.iter().any(|e| e.unit != elements[0].unit);
    let tails: Vec<String> = elements
        .iter()
        .enumerate()
        .map(|(k, e)| {
            let tail = &e.description[prefix..];
            let tail = if tail.is_empty() {
                format!("{}", k + 1)
            } else {
                tail.to_string()
            };
            match (mixed_units, e.unit) {
                (true, Some(u)) => format!("{tail} ({u})"),
                _ => tail,
            }
        })
        .collect();
    format!("{}[{}]", &first[..prefix], tails.join(", "))
}

fn type_index(t: VarType) -> usize {
    match t {
        VarType::Real => 0,
        VarType::Integer => 1,
        VarType::Boolean => 2,
        VarType::String => 3,
    }
}

impl TableBuilder {
    pub fn new() -> Self {
        Self::default()
    }

    fn push(&mut self, name: String, vtype: VarType, decl: &Decl, start: Option<Value>) -> usize {
        let slot = self.counts[type_index(vtype)];
        self.counts[type_index(vtype)] += 1;
        let vr = self.vars.len();
        self.vars.push(Var {
            name,
            vtype,
            causality: decl.causality,
            variability: decl.variability,
            initial: decl.initial,
            // Calculated variables must not carry a start value (FMI 2.0 §2.2.7).
            start: if decl.initial == Some(Initial::Calculated) {
                None
            } else {
                start
            },
            unit: decl.unit,
            description: decl.description.clone(),
            min: decl.min,
            max: decl.max,
            slot,
        });
        vr
    }

    pub fn real(&mut self, name: &str, decl: Decl, start: f64) -> Real {
        Real(self.push(name.into(), VarType::Real, &decl, Some(Value::Real(start))))
    }
    pub fn integer(&mut self, name: &str, decl: Decl, start: i32) -> Integer {
        Integer(self.push(
            name.into(),
            VarType::Integer,
            &decl,
            Some(Value::Integer(start)),
        ))
    }
    pub fn boolean(&mut self, name: &str, decl: Decl, start: bool) -> Boolean {
        Boolean(self.push(
            name.into(),
            VarType::Boolean,
            &decl,
            Some(Value::Boolean(start)),
        ))
    }
    pub fn string(&mut self, name: &str, decl: Decl, start: &str) -> Str {
        Str(self.push(
            name.into(),
            VarType::String,
            &decl,
            Some(Value::String(start.into())),
        ))
    }
    /// `name[1..=len]` in consecutive value references, element k (0-based) declared by
    /// `decl(k)` with start value `start(k)`.
    /// `template` is the description with `{k}` of a numbered array (see [`numbered`]).
    fn array(
        &mut self,
        name: &str,
        len: usize,
        vtype: VarType,
        decl: impl Fn(usize) -> Decl,
        start: impl Fn(usize) -> Value,
        template: Option<&str>,
    ) -> usize {
        let first = self.vars.len();
        for k in 0..len {
            self.push(
                format!("{name}[{}]", k + 1),
                vtype,
                &decl(k),
                Some(start(k)),
            );
        }
        if len > 0 {
            let description = match template {
                Some(t) => format!("{} (k = 1..{len})", t.replace("{k}", "k")),
                None => array_description(&self.vars[first..]),
            };
            self.arrays.push(Array {
                name: name.to_string(),
                first,
                len,
                description,
            });
        }
        first
    }

    /// `name[1..=len]`, start value `start(k)` for 0-based k; `{k}` in the description is
    /// replaced by the 1-based index.
    pub fn real_array(
        &mut self,
        name: &str,
        len: usize,
        decl: Decl,
        start: impl Fn(usize) -> f64,
    ) -> RealArray {
        let template = decl.description.clone();
        let first = self.array(
            name,
            len,
            VarType::Real,
            numbered(decl),
            |k| Value::Real(start(k)),
            Some(&template),
        );
        RealArray { first, len }
    }

    /// Like [`TableBuilder::real_array`] with a declaration per element (mixed units, as in a
    /// pose [x y z χ ψ ζ]).
    pub fn real_array_with(
        &mut self,
        name: &str,
        len: usize,
        decl: impl Fn(usize) -> Decl,
        start: impl Fn(usize) -> f64,
    ) -> RealArray {
        let first = self.array(
            name,
            len,
            VarType::Real,
            decl,
            |k| Value::Real(start(k)),
            None,
        );
        RealArray { first, len }
    }

    /// Integer counterpart of [`TableBuilder::real_array`].
    pub fn integer_array(
        &mut self,
        name: &str,
        len: usize,
        decl: Decl,
        start: impl Fn(usize) -> i32,
    ) -> IntegerArray {
        let template = decl.description.clone();
        let first = self.array(
            name,
            len,
            VarType::Integer,
            numbered(decl),
            |k| Value::Integer(start(k)),
            Some(&template),
        );
        IntegerArray { first, len }
    }

    pub fn build(self) -> Table {
        let mut array_of = vec![None; self.vars.len()];
        for (a, arr) in self.arrays.iter().enumerate() {
            for slot in &mut array_of[arr.first..arr.first + arr.len] {
                *slot = Some(a);
            }
        }
        Table {
            checks: self.vars.iter().map(Checks::of).collect(),
            vars: self.vars,
            counts: self.counts,
            arrays: self.arrays,
            array_of,
        }
    }
}

/// The finished table. Value reference = position in [`Table::vars`].
#[derive(Clone, Debug)]
pub struct Table {
    pub vars: Vec<Var>,
    /// [`Checks`] of each variable, by value reference.
    pub checks: Vec<Checks>,
    counts: [usize; 4],
    pub arrays: Vec<Array>,
    /// For each variable, the index in `arrays` of the array it is an element of.
    array_of: Vec<Option<usize>>,
}

impl Table {
    /// Whether number `x` may be set to variable `vr` in `phase`: [`Self::check_settable`],
    /// the type's own validity (a Real must be finite) and [`Self::check_range`], in that
    /// order, from the packed checks; Err with their words (naming the variable).
    #[inline]
    pub fn check_number<T: Number>(
        &self,
        vr: usize,
        phase: SetPhase,
        state: &str,
        x: T,
    ) -> Result<(), String> {
        let c = &self.checks[vr];
        if c.settable_in(phase) && x.valid() && c.in_range(x.in_range_as()) {
            return Ok(());
        }
        Err(self.number_refusal(vr, phase, state, x))
    }

    /// The words of a refused [`Self::check_number`].
    #[cold]
    fn number_refusal<T: Number>(&self, vr: usize, phase: SetPhase, state: &str, x: T) -> String {
        if let Err(e) = self.check_settable(vr, phase, state) {
            return e;
        }
        match x.value() {
            Err(e) => format!("`{}`: {e}", self.vars[vr].name),
            Ok(v) => self
                .check_range(vr, &v)
                .err()
                .unwrap_or_else(|| "internal: the packed checks disagree".to_string()),
        }
    }

    /// May variable `vr` be set in `phase`? Decided on its packed [`Checks`]; the refusal
    /// (worded by the variable, naming the ABI's `state`) is built only when it is one. Both
    /// ABIs' sets call this, then [`Self::check_range`] (numbers through
    /// [`Self::check_number`]).
    #[inline]
    pub fn check_settable(&self, vr: usize, phase: SetPhase, state: &str) -> Result<(), String> {
        if self.checks[vr].settable_in(phase) {
            return Ok(());
        }
        Err(self.vars[vr]
            .check_settable(phase, state)
            .err()
            .unwrap_or_else(|| "internal: the packed checks disagree".to_string()))
    }

    /// Is `x` within variable `vr`'s declared range? As [`Self::check_settable`].
    #[inline]
    pub fn check_range(&self, vr: usize, x: &Value) -> Result<(), String> {
        let c = &self.checks[vr];
        let inside = match *x {
            Value::Real(x) => c.in_range(x),
            Value::Integer(i) => c.in_range(f64::from(i)),
            _ => true,
        };
        if inside {
            return Ok(());
        }
        Err(self.vars[vr]
            .check_range(x)
            .err()
            .unwrap_or_else(|| "internal: the packed checks disagree".to_string()))
    }

    /// The array that variable `vr` is an element of.
    pub fn array_of(&self, vr: usize) -> Option<&Array> {
        self.array_of
            .get(vr)
            .copied()
            .flatten()
            .map(|a| &self.arrays[a])
    }

    pub fn var(&self, vr: u32) -> Option<&Var> {
        self.vars.get(vr as usize)
    }

    pub fn find(&self, name: &str) -> Option<(u32, &Var)> {
        self.vars
            .iter()
            .enumerate()
            .find(|(_, v)| v.name == name)
            .map(|(i, v)| (i as u32, v))
    }

    /// Values at their start (calculated ones at a neutral zero until the model computes them).
    pub fn start_store(&self) -> Store {
        let mut s = Store {
            reals: vec![0.0; self.counts[0]],
            integers: vec![0; self.counts[1]],
            booleans: vec![false; self.counts[2]],
            strings: vec![String::new(); self.counts[3]],
        };
        for v in &self.vars {
            match &v.start {
                Some(Value::Real(x)) => s.reals[v.slot] = *x,
                Some(Value::Integer(x)) => s.integers[v.slot] = *x,
                Some(Value::Boolean(x)) => s.booleans[v.slot] = *x,
                Some(Value::String(x)) => s.strings[v.slot] = x.clone(),
                None => {}
            }
        }
        s
    }

    /// Slot of a handle's variable in its type array.
    fn slot(&self, vr: usize) -> usize {
        self.vars[vr].slot
    }
}

/// The current values of all variables, one array per type. Models read parameters and inputs
/// and write outputs here through their handles; the C ABI reads and writes the same arrays.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Store {
    pub reals: Vec<f64>,
    pub integers: Vec<i32>,
    pub booleans: Vec<bool>,
    pub strings: Vec<String>,
}

/// Typed access through handles. Handles come from the same table, so the lookups cannot fail
/// for a table built once per model (the table is immutable after `build`).
pub struct View<'a> {
    pub table: &'a Table,
    pub store: &'a mut Store,
}

impl View<'_> {
    pub fn real(&self, h: Real) -> f64 {
        self.store.reals[self.table.slot(h.0)]
    }
    pub fn set_real(&mut self, h: Real, x: f64) {
        let s = self.table.slot(h.0);
        self.store.reals[s] = x;
    }
    pub fn integer(&self, h: Integer) -> i32 {
        self.store.integers[self.table.slot(h.0)]
    }
    pub fn set_integer(&mut self, h: Integer, x: i32) {
        let s = self.table.slot(h.0);
        self.store.integers[s] = x;
    }
    pub fn boolean(&self, h: Boolean) -> bool {
        self.store.booleans[self.table.slot(h.0)]
    }
    pub fn set_boolean(&mut self, h: Boolean, x: bool) {
        let s = self.table.slot(h.0);
        self.store.booleans[s] = x;
    }
    pub fn string(&self, h: Str) -> &str {
        &self.store.strings[self.table.slot(h.0)]
    }
    /// Consecutive slots: arrays are declared in one go, so their slots are contiguous.
    pub fn reals(&self, h: RealArray) -> &[f64] {
        let s = self.table.slot(h.first);
        &self.store.reals[s..s + h.len]
    }
    pub fn reals_mut(&mut self, h: RealArray) -> &mut [f64] {
        let s = self.table.slot(h.first);
        &mut self.store.reals[s..s + h.len]
    }
    pub fn integers(&self, h: IntegerArray) -> &[i32] {
        let s = self.table.slot(h.first);
        &self.store.integers[s..s + h.len]
    }
    pub fn integers_mut(&mut self, h: IntegerArray) -> &mut [i32] {
        let s = self.table.slot(h.first);
        &mut self.store.integers[s..s + h.len]
    }
}

/// The numbers of the sets of Real and Integer variables (fmi2SetReal, fmi2SetInteger,
/// fmi3SetFloat64, fmi3SetInt32: a step's 40 currents and quadrants): checked
/// ([`Table::check_number`]) and written ([`crate::instance::Instance::write_number`]) as
/// themselves, without a [`Value`] per element (building, range-checking out of line and
/// matching those was a quarter of a plant step's FMI time).
pub trait Number: Copy {
    const VTYPE: VarType;
    /// The value as the declared range compares it.
    fn in_range_as(self) -> f64;
    /// Whether a value of this type may be set at all (Real: finite).
    fn valid(self) -> bool;
    /// The general path's value, for the words of a refusal.
    fn value(self) -> Result<Value, String>;
    fn store(self, store: &mut Store, slot: usize);
}

impl Number for f64 {
    const VTYPE: VarType = VarType::Real;
    #[inline]
    fn in_range_as(self) -> f64 {
        self
    }
    #[inline]
    fn valid(self) -> bool {
        self.is_finite()
    }
    fn value(self) -> Result<Value, String> {
        if self.is_finite() {
            Ok(Value::Real(self))
        } else {
            Err(format!("value must be finite, got {self}"))
        }
    }
    #[inline]
    fn store(self, store: &mut Store, slot: usize) {
        store.reals[slot] = self;
    }
}

impl Number for i32 {
    const VTYPE: VarType = VarType::Integer;
    #[inline]
    fn in_range_as(self) -> f64 {
        f64::from(self)
    }
    #[inline]
    fn valid(self) -> bool {
        true
    }
    fn value(self) -> Result<Value, String> {
        Ok(Value::Integer(self))
    }
    #[inline]
    fn store(self, store: &mut Store, slot: usize) {
        store.integers[slot] = self;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The packed checks decide as the variables do: every kind of variable, every phase, and
    /// values at, inside and just outside each range.
    #[test]
    fn packed_checks_agree_with_the_variables() {
        let mut t = TableBuilder::new();
        t.real("p", Decl::parameter("fixed").range(-1.0, 2.0), 0.0);
        t.real("k", Decl::tunable("tunable").range(0.0, 10.0), 1.0);
        t.integer("n", Decl::parameter("fixed").range(1.0, 4.0), 1);
        t.real("c", Decl::calculated("calculated"), 0.0);
        t.real_array("u", 3, Decl::input("input {k}").unit("m"), |_| 0.0);
        t.real("x", Decl::continuous_input("continuous input"), 0.0);
        t.real("y", Decl::output("output"), 0.0);
        t.integer("s", Decl::discrete_output("discrete output"), 0);
        t.boolean("b", Decl::parameter("flag"), false);
        let table = t.build();
        assert_eq!(table.checks.len(), table.vars.len());
        let phases = [
            SetPhase::Instantiated,
            SetPhase::Initialization,
            SetPhase::Stepping,
        ];
        for (v, c) in table.vars.iter().zip(&table.checks) {
            assert_eq!(
                (c.slot as usize, c.vtype, c.causality),
                (v.slot, v.vtype, v.causality)
            );
            for p in phases {
                assert_eq!(c.settable_in(p), v.settable_in(p), "{} {p:?}", v.name);
            }
            let (lo, hi) = (v.min.unwrap_or(-1e300), v.max.unwrap_or(1e300));
            for x in [lo, hi, 0.5 * (lo + hi), lo - 1e-9, hi + 1e-9, -1e308, 1e308] {
                let value = match v.vtype {
                    VarType::Integer => Value::Integer(x.clamp(-1e9, 1e9) as i32),
                    _ => Value::Real(x),
                };
                let xf = match value {
                    Value::Integer(i) => f64::from(i),
                    Value::Real(x) => x,
                    _ => unreachable!(),
                };
                assert_eq!(
                    c.in_range(xf),
                    v.check_range(&value).is_ok(),
                    "{} = {xf}",
                    v.name
                );
            }
        }
    }
}
