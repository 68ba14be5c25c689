//! One FMU instance: its values, its state in the FMI state machine, its logger, its saved FMU
//! states, and the versioned, checksummed format those states are serialised in.
//!
//! Everything an instance needs lives in it: instances share nothing mutable, so any number of
//! them can run in one process, on different threads.
//!
//! The instance is independent of the FMI version apart from its mode type `M` and its log
//! sink: the `fmi3` crate's ABI runs the very same instance (values, model, FMU states and
//! their format) with its own state machine and logger, so both ABIs of a model share one
//! implementation of everything but the C signatures.

use crate::state_machine::{FuncName, State};
use crate::types::*;
use crate::variables::{Causality, Number, Store, Table, Value, View};
use crate::{ModelError, Severity, Slave};
use serde::{Deserialize, Serialize};
use std::collections::HashSet;
use std::ffi::{c_void, CStr, CString};
use std::path::PathBuf;

/// Log categories every FMU of this layer declares (model categories come after these).
pub const LAYER_CATEGORIES: &[(&str, &str)] = &[
    (
        "logStatusWarning",
        "Warnings (on unless switched off by fmi2SetDebugLogging)",
    ),
    (
        "logStatusError",
        "Errors: every refused call and failed step says why (on unless switched off)",
    ),
    ("logStatusFatal", "Fatal errors (on unless switched off)"),
    (
        "logCalls",
        "Every fmi2 function call with its arguments (debug; off unless loggingOn)",
    ),
];
const CAT_WARNING: usize = 0;
const CAT_ERROR: usize = 1;
const CAT_FATAL: usize = 2;
pub(crate) const CAT_CALLS: usize = 3;

/// A log function of another ABI: `(status, category, message)`.
pub type PlainLogger = Box<dyn Fn(fmi2Status, &CStr, &CStr)>;

/// Where log messages go: the master's FMI 2.0 callbacks, or a function given by another ABI
/// (FMI 3.0's `fmi3LogMessageCallback` is not variadic and takes no instance name). The status
/// is an `fmi2Status`, whose codes 0..=4 FMI 3.0's `fmi3Status` shares.
pub enum Sink {
    Fmi2(fmi2CallbackFunctions),
    /// `(status, category, message)`; the message is plain text, not a format.
    Plain(Option<PlainLogger>),
}

impl Sink {
    fn is_some(&self) -> bool {
        match self {
            Sink::Fmi2(c) => c.logger.is_some(),
            Sink::Plain(f) => f.is_some(),
        }
    }
}

/// Logging and environment for model code: how a model talks to the master.
pub struct Context {
    instance_name: CString,
    sink: Sink,
    categories: Vec<&'static str>,
    enabled: Vec<bool>,
    /// Directory of the FMU's unpacked `resources/`, if the master gave a `file:` location.
    pub resource_dir: Option<PathBuf>,
    warned: bool,
}

impl Context {
    pub fn new(
        name: &str,
        sink: Sink,
        categories: Vec<&'static str>,
        logging_on: bool,
        resource_dir: Option<PathBuf>,
    ) -> Self {
        let enabled = (0..categories.len())
            .map(|i| i <= CAT_FATAL || logging_on)
            .collect();
        Context {
            instance_name: CString::new(name.replace('\0', "?")).unwrap_or_default(),
            sink,
            categories,
            enabled,
            resource_dir,
            warned: false,
        }
    }

    fn emit(&self, category: usize, status: fmi2Status, message: &str) {
        if !self.enabled.get(category).copied().unwrap_or(false) {
            return;
        }
        let cat = CString::new(self.categories[category]).unwrap_or_default();
        match &self.sink {
            Sink::Fmi2(callbacks) => {
                let Some(logger) = callbacks.logger else {
                    return;
                };
                // The message is the format string (FMI 2.0: masters format it like printf),
                // with every '%' doubled so that it prints as written. No variadic arguments
                // are passed, so a master that prints `message` without formatting still shows
                // the text.
                let msg =
                    CString::new(message.replace('\0', "?").replace('%', "%%")).unwrap_or_default();
                // SAFETY: the master's logger, called with a format that has no conversions.
                unsafe {
                    logger(
                        callbacks.componentEnvironment,
                        self.instance_name.as_ptr(),
                        status,
                        cat.as_ptr(),
                        msg.as_ptr(),
                    );
                }
            }
            Sink::Plain(Some(f)) => {
                let msg = CString::new(message.replace('\0', "?")).unwrap_or_default();
                f(status, &cat, &msg);
            }
            Sink::Plain(None) => {}
        }
    }

    /// The FMU's unpacked `resources/` folder, when the master gave a usable location.
    pub fn resource_dir(&self) -> Option<&std::path::Path> {
        self.resource_dir.as_deref()
    }

    /// Where a file named by a parameter (such as `config`) is: an absolute path as given; a
    /// relative one first in the FMU's unpacked `resources/` folder, then in the process's
    /// working directory. The error names every place tried.
    pub fn resolve_path(&self, name: &str) -> Result<PathBuf, String> {
        let p = std::path::Path::new(name);
        if p.is_absolute() {
            return if p.exists() {
                Ok(p.to_path_buf())
            } else {
                Err(format!("file {name} does not exist"))
            };
        }
        let mut tried = vec![];
        if let Some(res) = &self.resource_dir {
            let c = res.join(p);
            if c.exists() {
                return Ok(c);
            }
            tried.push(c.display().to_string());
        }
        let cwd = std::env::current_dir()
            .map_err(|e| format!("file {name}: no working directory ({e})"))?;
        let c = cwd.join(p);
        if c.exists() {
            return Ok(c);
        }
        tried.push(c.display().to_string());
        Err(format!(
            "file {name} not found (looked in {})",
            tried.join(" and ")
        ))
    }

    /// Log in a model-specific category (declared in [`crate::ModelInfo::log_categories`]);
    /// unknown names are ignored.
    pub fn log(&self, category: &str, message: &str) {
        if let Some(i) = self.categories.iter().position(|c| *c == category) {
            self.emit(i, fmi2Status::fmi2OK, message);
        }
    }

    /// Is a category switched on? Lets a model skip formatting messages nobody reads.
    pub fn is_enabled(&self, category: &str) -> bool {
        self.categories
            .iter()
            .position(|c| *c == category)
            .is_some_and(|i| self.enabled[i])
    }

    /// Log a warning; the current call then returns `fmi2Warning`.
    pub fn warn(&mut self, message: &str) {
        self.warned = true;
        self.emit(CAT_WARNING, fmi2Status::fmi2Warning, message);
    }

    pub fn error(&self, message: &str) {
        self.emit(CAT_ERROR, fmi2Status::fmi2Error, message);
    }

    pub fn fatal(&self, message: &str) {
        self.emit(CAT_FATAL, fmi2Status::fmi2Fatal, message);
    }

    pub fn call(&self, message: impl FnOnce() -> String) {
        if self.enabled[CAT_CALLS] && self.sink.is_some() {
            self.emit(CAT_CALLS, fmi2Status::fmi2OK, &message());
        }
    }

    /// `fmi2SetDebugLogging`: switch the named categories (all if none named). Returns the
    /// names it did not know.
    pub fn set_logging(&mut self, on: bool, names: &[String]) -> Vec<String> {
        if names.is_empty() {
            self.enabled.iter_mut().for_each(|e| *e = on);
            return vec![];
        }
        let mut unknown = vec![];
        for n in names {
            match self.categories.iter().position(|c| c == n) {
                Some(i) => self.enabled[i] = on,
                None => unknown.push(n.clone()),
            }
        }
        unknown
    }

    pub fn categories(&self) -> &[&'static str] {
        &self.categories
    }

    pub fn take_warned(&mut self) -> bool {
        std::mem::take(&mut self.warned)
    }
}

pub use crate::state_machine::Mode;

/// How an ABI names the FMU-state handle and the size function in its messages.
pub struct StateNames {
    pub handle: &'static str,
    pub size_function: &'static str,
}

/// A saved FMU state (`fmi2FMUstate` and `fmi3FMUState` point to one of these).
#[derive(Serialize, Deserialize)]
#[serde(bound = "")]
pub struct Snapshot<S: Slave, M: Mode = State> {
    state: M,
    time: f64,
    store: Store,
    slave: Option<S::State>,
    last_step_status: u8,
}

/// First bytes of every serialised FMU state of this layer.
pub const SNAPSHOT_MAGIC: &[u8; 8] = b"FMI2RSST";
/// Version of the serialised format; bumped whenever the layout changes, the layer's or a
/// model's `Slave::State` (the GUID does not change with the state: a state of an older build
/// with the same variables would otherwise decode into wrong values). 2: the plant's state
/// holds no noise generators (counter-based noise). 3: the plant's state holds its multiplexers'
/// last selection and pending switches.
pub const SNAPSHOT_FORMAT: u32 = 3;

/// One FMU instance. The fields are public for the ABI layers (this crate's `abi` and the
/// `fmi3` crate's); models never see an instance, only a [`View`] and a [`Context`].
pub struct Instance<S: Slave, M: Mode = State> {
    pub ctx: Context,
    pub table: Table,
    pub vars: S::Vars,
    pub store: Store,
    pub state: M,
    pub slave: Option<S>,
    /// A parameter or input changed since the slave was last built in initialisation mode.
    pub stale: bool,
    pub time: f64,
    pub last_step_status: fmi2Status,
    /// The GUID (FMI 2.0) or instantiation token (FMI 3.0) of the description served.
    pub guid: String,
    /// Strings handed out by the last get of strings, alive until the next call.
    pub string_buf: Vec<CString>,
    /// FMU states handed out by this instance and not yet freed.
    pub snapshots: HashSet<usize>,
}

fn status_from_u8(x: u8) -> fmi2Status {
    match x {
        1 => fmi2Status::fmi2Warning,
        2 => fmi2Status::fmi2Discard,
        3 => fmi2Status::fmi2Error,
        4 => fmi2Status::fmi2Fatal,
        5 => fmi2Status::fmi2Pending,
        _ => fmi2Status::fmi2OK,
    }
}

impl<S: Slave, M: Mode> Instance<S, M> {
    /// A new instance in mode `M::INSTANTIATED`, logging to `sink`, serving the description
    /// whose GUID or instantiation token is `guid`.
    pub fn with_sink(
        name: &str,
        sink: Sink,
        logging_on: bool,
        resource_dir: Option<PathBuf>,
        (table, vars): (Table, S::Vars),
        guid: String,
    ) -> Self {
        let mut categories: Vec<&'static str> = LAYER_CATEGORIES.iter().map(|c| c.0).collect();
        categories.extend(S::info().log_categories.iter().map(|c| c.0));
        let store = table.start_store();
        Instance {
            ctx: Context::new(name, sink, categories, logging_on, resource_dir),
            guid,
            table,
            vars,
            store,
            state: M::INSTANTIATED,
            slave: None,
            stale: true,
            time: 0.0,
            last_step_status: fmi2Status::fmi2OK,
            string_buf: vec![],
            snapshots: HashSet::new(),
        }
    }

    /// Write number `x` to variable `vr` after [`Table::check_number`] passed: as
    /// [`Self::write_value`], without the [`Value`].
    #[inline]
    pub fn write_number<T: Number>(&mut self, vr: usize, x: T, initializing: bool) {
        let c = self.table.checks[vr];
        x.store(&mut self.store, c.slot as usize);
        if c.causality == Causality::Parameter || initializing {
            self.stale = true;
        }
    }

    /// Write a value that passed the checks of a set; a parameter, or in initialisation mode
    /// any value, makes the model stale (rebuilt before the next output is read).
    pub fn write_value(&mut self, slot: usize, causality: Causality, x: Value, initializing: bool) {
        match x {
            Value::Real(x) => self.store.reals[slot] = x,
            Value::Integer(x) => self.store.integers[slot] = x,
            Value::Boolean(x) => self.store.booleans[slot] = x,
            Value::String(x) => self.store.strings[slot] = x,
        }
        // Initial outputs may depend on inputs too.
        if causality == Causality::Parameter || initializing {
            self.stale = true;
        }
    }

    /// Log a refused call or a failure and return the status that goes with it.
    pub fn fail(&self, func: impl FuncName, message: impl AsRef<str>) -> fmi2Status {
        self.ctx
            .error(&format!("{}: {}", func.name(), message.as_ref()));
        fmi2Status::fmi2Error
    }

    /// Build (or rebuild) the slave from the current parameters, as initialisation mode needs.
    pub fn ensure_initialized(&mut self, func: impl FuncName) -> Result<(), fmi2Status> {
        if self.slave.is_some() && !self.stale {
            return Ok(());
        }
        let mut view = View {
            table: &self.table,
            store: &mut self.store,
        };
        match S::initialize(&self.vars, &mut view, &mut self.ctx) {
            Ok(s) => {
                self.slave = Some(s);
                self.stale = false;
                Ok(())
            }
            Err(e) => Err(self.model_failed(func, e, false)),
        }
    }

    /// A model error: log it; in a step it also moves the instance to `error` or `fatal`.
    pub fn model_failed(
        &mut self,
        func: impl FuncName,
        e: ModelError,
        in_step: bool,
    ) -> fmi2Status {
        match e.severity {
            Severity::Error => {
                self.ctx.error(&format!("{}: {}", func.name(), e.message));
                if in_step {
                    self.state = M::ERROR;
                }
                fmi2Status::fmi2Error
            }
            Severity::Fatal => {
                self.ctx.fatal(&format!("{}: {}", func.name(), e.message));
                self.state = M::FATAL;
                fmi2Status::fmi2Fatal
            }
        }
    }

    pub fn snapshot(&self) -> Snapshot<S, M> {
        Snapshot {
            state: self.state,
            time: self.time,
            store: self.store.clone(),
            slave: self.slave.as_ref().map(|s| s.state()),
            last_step_status: self.last_step_status as u8,
        }
    }

    /// Parameters are the values a slave is built from: if they differ, the slave is rebuilt.
    fn same_parameters(&self, other: &Store) -> bool {
        use crate::variables::{Causality, VarType};
        self.table
            .vars
            .iter()
            .filter(|v| matches!(v.causality, Causality::Parameter))
            .all(|v| match v.vtype {
                VarType::Real => {
                    self.store.reals[v.slot].to_bits() == other.reals[v.slot].to_bits()
                }
                VarType::Integer => self.store.integers[v.slot] == other.integers[v.slot],
                VarType::Boolean => self.store.booleans[v.slot] == other.booleans[v.slot],
                VarType::String => self.store.strings[v.slot] == other.strings[v.slot],
            })
    }

    pub fn restore(&mut self, func: impl FuncName, snap: &Snapshot<S, M>) -> fmi2Status {
        if snap.store.reals.len() != self.store.reals.len()
            || snap.store.integers.len() != self.store.integers.len()
            || snap.store.booleans.len() != self.store.booleans.len()
            || snap.store.strings.len() != self.store.strings.len()
        {
            return self.fail(func, "the FMU state does not match this model's variables");
        }
        if let Some(st) = &snap.slave {
            let rebuild = self.slave.is_none() || !self.same_parameters(&snap.store);
            if rebuild {
                let mut store = snap.store.clone();
                let mut view = View {
                    table: &self.table,
                    store: &mut store,
                };
                match S::initialize(&self.vars, &mut view, &mut self.ctx) {
                    Ok(s) => self.slave = Some(s),
                    Err(e) => return self.model_failed(func, e, false),
                }
            }
            if let Some(s) = self.slave.as_mut() {
                s.restore(st);
            }
            self.stale = false;
        } else {
            self.slave = None;
            self.stale = true;
        }
        self.store = snap.store.clone();
        self.state = snap.state;
        self.time = snap.time;
        self.last_step_status = status_from_u8(snap.last_step_status);
        fmi2Status::fmi2OK
    }

    /// `fmi2GetFMUstate` / `fmi3GetFMUState`: a new snapshot into `*state`, or the snapshot
    /// `*state` already is of this instance overwritten.
    ///
    /// # Safety
    /// `state` is NULL or valid for one handle.
    pub unsafe fn get_state(
        &mut self,
        n: &StateNames,
        state: *mut *mut c_void,
    ) -> Result<(), String> {
        if state.is_null() {
            return Err(format!("{} is NULL", n.handle));
        }
        let existing = *state;
        if !existing.is_null() && !self.snapshots.contains(&(existing as usize)) {
            return Err(format!(
                "*{} is not NULL and not an FMU state of this instance",
                n.handle
            ));
        }
        let snap = self.snapshot();
        self.keep_snapshot(snap, state);
        Ok(())
    }

    /// Into the snapshot `*state` is, if it is one of this instance's, else into a new one.
    ///
    /// # Safety
    /// `state` is valid for one handle.
    unsafe fn keep_snapshot(&mut self, snap: Snapshot<S, M>, state: *mut *mut c_void) {
        let existing = *state;
        if !existing.is_null() && self.snapshots.contains(&(existing as usize)) {
            *(existing as *mut Snapshot<S, M>) = snap;
        } else {
            let p = Box::into_raw(Box::new(snap));
            self.snapshots.insert(p as usize);
            *state = p as *mut c_void;
        }
    }

    /// The snapshot behind an FMU-state handle of this instance (others are refused, not read).
    ///
    /// # Safety
    /// None beyond the handle's check: only handles this instance handed out are dereferenced.
    pub unsafe fn snapshot_at<'a>(
        &self,
        n: &StateNames,
        s: *mut c_void,
    ) -> Result<&'a Snapshot<S, M>, String> {
        if s.is_null() {
            return Err(format!("{} is NULL", n.handle));
        }
        if !self.snapshots.contains(&(s as usize)) {
            return Err(format!(
                "{} was not created by this instance (or was freed)",
                n.handle
            ));
        }
        Ok(&*(s as *const Snapshot<S, M>))
    }

    /// `fmi2SetFMUstate` / `fmi3SetFMUState`.
    ///
    /// # Safety
    /// As [`Instance::snapshot_at`].
    pub unsafe fn set_state(
        &mut self,
        func: impl FuncName,
        n: &StateNames,
        s: *mut c_void,
    ) -> fmi2Status {
        match self.snapshot_at(n, s) {
            Ok(snap) => self.restore(func, snap),
            Err(e) => self.fail(func, e),
        }
    }

    /// `fmi2FreeFMUstate` / `fmi3FreeFMUState`: frees `*state` (NULL: nothing to do) and sets
    /// it to NULL.
    ///
    /// # Safety
    /// `state` is NULL or valid for one handle.
    pub unsafe fn free_state(
        &mut self,
        n: &StateNames,
        state: *mut *mut c_void,
    ) -> Result<(), String> {
        if state.is_null() {
            return Err(format!("{} is NULL", n.handle));
        }
        let p = *state;
        if p.is_null() {
            return Ok(());
        }
        if !self.snapshots.remove(&(p as usize)) {
            return Err(format!(
                "{} was not created by this instance (or was already freed)",
                n.handle
            ));
        }
        drop(Box::from_raw(p as *mut Snapshot<S, M>));
        *state = std::ptr::null_mut();
        Ok(())
    }

    /// The serialised size of an FMU state into `*size`.
    ///
    /// # Safety
    /// `size` is NULL or valid for one `usize`.
    pub unsafe fn state_size(
        &self,
        n: &StateNames,
        s: *mut c_void,
        size: *mut usize,
    ) -> Result<(), String> {
        if size.is_null() {
            return Err("size is NULL".into());
        }
        let b = self.serialize_snapshot(self.snapshot_at(n, s)?)?;
        *size = b.len();
        Ok(())
    }

    /// An FMU state serialised into `bytes`, which must be exactly its size.
    ///
    /// # Safety
    /// `bytes` is NULL or valid for `size` bytes.
    pub unsafe fn serialize_state(
        &self,
        n: &StateNames,
        s: *mut c_void,
        bytes: *mut u8,
        size: usize,
    ) -> Result<(), String> {
        if bytes.is_null() {
            return Err("serializedState is NULL".into());
        }
        let b = self.serialize_snapshot(self.snapshot_at(n, s)?)?;
        if b.len() != size {
            return Err(format!(
                "size is {size}, the state needs exactly {} bytes ({})",
                b.len(),
                n.size_function
            ));
        }
        std::ptr::copy_nonoverlapping(b.as_ptr(), bytes, size);
        Ok(())
    }

    /// Serialised bytes into a new FMU state in `*state` (or into the one `*state` is).
    ///
    /// # Safety
    /// `bytes` is NULL or valid for `size` bytes, `state` NULL or valid for one handle.
    pub unsafe fn deserialize_state(
        &mut self,
        n: &StateNames,
        bytes: *const u8,
        size: usize,
        state: *mut *mut c_void,
    ) -> Result<(), String> {
        if bytes.is_null() || state.is_null() {
            return Err(format!("serializedState or {} is NULL", n.handle));
        }
        let snap = self.deserialize_snapshot(std::slice::from_raw_parts(bytes, size))?;
        self.keep_snapshot(snap, state);
        Ok(())
    }

    /// Frees the instance behind `c` with the FMU states it handed out.
    ///
    /// # Safety
    /// `c` came from `Box::into_raw` of an `Instance<S, M>` and is freed only once.
    pub unsafe fn free(c: *mut c_void) {
        let inst = Box::from_raw(c as *mut Instance<S, M>);
        for p in &inst.snapshots {
            drop(Box::from_raw(*p as *mut Snapshot<S, M>));
        }
    }

    /// Serialised form: magic, format version, GUID, payload length, postcard payload, CRC-32 of
    /// everything before it. Foreign (other GUID), corrupt and truncated bytes are all detected.
    pub fn serialize_snapshot(&self, snap: &Snapshot<S, M>) -> Result<Vec<u8>, String> {
        let payload =
            postcard::to_stdvec(snap).map_err(|e| format!("cannot encode the FMU state: {e}"))?;
        let mut out = Vec::with_capacity(payload.len() + 64);
        out.extend_from_slice(SNAPSHOT_MAGIC);
        out.extend_from_slice(&SNAPSHOT_FORMAT.to_le_bytes());
        out.extend_from_slice(&(self.guid.len() as u32).to_le_bytes());
        out.extend_from_slice(self.guid.as_bytes());
        out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        out.extend_from_slice(&payload);
        let crc = crc32fast::hash(&out);
        out.extend_from_slice(&crc.to_le_bytes());
        Ok(out)
    }

    pub fn deserialize_snapshot(&self, bytes: &[u8]) -> Result<Snapshot<S, M>, String> {
        let n = bytes.len();
        if n < 8 + 4 + 4 + 8 + 4 {
            return Err(format!("{n} bytes is too short for a serialised FMU state"));
        }
        if &bytes[..8] != SNAPSHOT_MAGIC {
            return Err("not a serialised FMU state of this FMU (wrong magic bytes)".into());
        }
        let (body, crc_bytes) = bytes.split_at(n - 4);
        let crc = u32::from_le_bytes([crc_bytes[0], crc_bytes[1], crc_bytes[2], crc_bytes[3]]);
        if crc32fast::hash(body) != crc {
            return Err("serialised FMU state is corrupt or truncated (checksum mismatch)".into());
        }
        let rd_u32 = |at: usize| -> Option<u32> {
            body.get(at..at + 4)
                .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        };
        let version = rd_u32(8).ok_or("truncated header")?;
        if version != SNAPSHOT_FORMAT {
            return Err(format!("serialised FMU state has format version {version}, this FMU reads version {SNAPSHOT_FORMAT}"));
        }
        let glen = rd_u32(12).ok_or("truncated header")? as usize;
        let guid = body.get(16..16 + glen).ok_or("truncated GUID")?;
        if guid != self.guid.as_bytes() {
            return Err(format!(
                "serialised FMU state belongs to another FMU (GUID {}, this FMU is {})",
                String::from_utf8_lossy(guid),
                self.guid
            ));
        }
        let at = 16 + glen;
        let plen = body
            .get(at..at + 8)
            .map(|b| u64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]]))
            .ok_or("truncated length")?;
        let payload = body.get(at + 8..).ok_or("truncated payload")?;
        if payload.len() as u64 != plen {
            return Err(format!(
                "serialised FMU state payload is {} bytes, its header says {plen}",
                payload.len()
            ));
        }
        postcard::from_bytes(payload)
            .map_err(|e| format!("serialised FMU state cannot be decoded: {e}"))
    }
}

/// The addresses of the live instances a library handed out, each with its type (model and
/// FMI version, `core::Inst`): only bookkeeping of which pointers are ours (instances share no
/// model data). A handle is dereferenced only as the type it was registered with, so an FMI 2.0
/// component passed to an FMI 3.0 function (or one of another model) is refused.
pub struct Registry(std::sync::Mutex<Option<std::collections::HashMap<usize, std::any::TypeId>>>);

impl Registry {
    pub const fn new() -> Self {
        Registry(std::sync::Mutex::new(None))
    }

    /// Record `p` as a live `I`.
    pub fn register<I: 'static>(&self, p: usize) {
        let mut g = self.0.lock().unwrap_or_else(|e| e.into_inner());
        g.get_or_insert_with(Default::default)
            .insert(p, std::any::TypeId::of::<I>());
    }

    pub fn unregister(&self, p: usize) -> bool {
        let mut g = self.0.lock().unwrap_or_else(|e| e.into_inner());
        g.as_mut().is_some_and(|m| m.remove(&p).is_some())
    }

    pub fn is_live<I: 'static>(&self, p: usize) -> bool {
        let g = self.0.lock().unwrap_or_else(|e| e.into_inner());
        g.as_ref()
            .and_then(|m| m.get(&p))
            .is_some_and(|t| *t == std::any::TypeId::of::<I>())
    }

    /// The `I` behind `c`, if `c` was registered as a live `I`.
    ///
    /// # Safety
    /// `c` is checked against the live set before it is dereferenced.
    pub unsafe fn get<'a, I: 'static>(&self, c: *mut std::ffi::c_void) -> Option<&'a mut I> {
        if c.is_null() || !self.is_live::<I>(c as usize) {
            None
        } else {
            Some(&mut *(c as *mut I))
        }
    }
}

impl Default for Registry {
    fn default() -> Self {
        Self::new()
    }
}

/// The message of a caught panic, for the log.
pub fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".into()
    }
}

/// Read a C string argument; `None` for a null pointer or invalid UTF-8.
///
/// # Safety
/// `p` is null or points to a NUL-terminated string.
pub unsafe fn c_str<'a>(p: fmi2String) -> Option<&'a str> {
    if p.is_null() {
        None
    } else {
        CStr::from_ptr(p).to_str().ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ctx(resource_dir: Option<PathBuf>) -> Context {
        let cb = fmi2CallbackFunctions {
            logger: None,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        };
        Context::new(
            "t",
            Sink::Fmi2(cb),
            vec![
                "logStatusWarning",
                "logStatusError",
                "logStatusFatal",
                "logCalls",
            ],
            false,
            resource_dir,
        )
    }

    #[test]
    fn relative_files_are_found_in_resources_first_then_the_working_directory() {
        let dir = std::env::temp_dir().join(format!("fmi2-res-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("over.toml"), "x = 1").unwrap();
        let c = ctx(Some(dir.clone()));
        assert_eq!(c.resolve_path("over.toml").unwrap(), dir.join("over.toml"));
        // Cargo runs tests in the crate folder, which has a Cargo.toml but resources/ has not.
        assert!(c
            .resolve_path("Cargo.toml")
            .unwrap()
            .ends_with("Cargo.toml"));
        let e = c.resolve_path("missing.json").unwrap_err();
        assert!(
            e.contains("not found") && e.contains(&dir.display().to_string()),
            "{e}"
        );
        assert!(ctx(None)
            .resolve_path("/no/such/file")
            .unwrap_err()
            .contains("does not exist"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
