//! The call-sequence engine shared by the FMI 2.0 and FMI 3.0 targets: it decodes fuzzer bytes
//! into calls (which function, on which handle, with which values), applies the target's
//! [`Policy`], keeps track of instances and FMU states, runs the oracles that do not depend
//! on the standard's version, and compares the canonical run of a fresh instance with the one
//! before any input. What differs between FMI 2.0 and 3.0 — the function tables, the status
//! types, `nValues` and array variables, the version's own functions — is behind [`Abi`],
//! implemented by [`crate::fmi2::Fmi2`] and [`crate::fmi3::Fmi3`].
//!
//! Every pointer passed is valid for the length it is passed with (arrays are allocated for the
//! number of values passed, strings are NUL-terminated), as the standard lets the FMU assume.
//! Only instance and FMU-state *handles* may be NULL, freed, of another instance or not handles
//! at all: the layer promises to refuse those.

pub use libfuzzer_sys::arbitrary::Result as AResult;
use libfuzzer_sys::arbitrary::Unstructured;
use std::ffi::{c_char, c_void, CStr, CString};

/// An instance (FMI 2.0 component) or FMU-state handle: both versions use `void*`.
pub type Handle = *mut c_void;

/// Function shapes both versions share (both pass instances and FMU states as `void*`),
/// of the status type `S`.
pub type Call<S> = unsafe extern "C" fn(Handle) -> S;
/// Get FMU state, free FMU state: (instance, in/out state).
pub type StateOut<S> = unsafe extern "C" fn(Handle, *mut Handle) -> S;
/// Set FMU state.
pub type StateIn<S> = unsafe extern "C" fn(Handle, Handle) -> S;
/// Serialized FMU state size.
pub type StateSize<S> = unsafe extern "C" fn(Handle, Handle, *mut usize) -> S;
/// Serialize FMU state into bytes of type `B`.
pub type Serialize<S, B> = unsafe extern "C" fn(Handle, Handle, *mut B, usize) -> S;
/// Deserialize FMU state from bytes of type `B`.
pub type Deserialize<S, B> = unsafe extern "C" fn(Handle, *const B, usize, *mut Handle) -> S;

/// The FMU-state functions, which both versions have with the same arguments (status `S`,
/// serialised bytes `B`), and their names (for messages). Built by [`state_fns!`].
pub struct StateFns<S: 'static, B: 'static> {
    pub get: StateOut<S>,
    pub set: StateIn<S>,
    pub free: StateOut<S>,
    pub size: StateSize<S>,
    pub serialize: Serialize<S, B>,
    pub deserialize: Deserialize<S, B>,
    pub names: [&'static str; 6],
}

/// The calls of an instance's life that both versions have with the same arguments (status
/// `S`): exit initialisation, terminate, reset, free, and their names. Built by [`call_fns!`].
pub struct CallFns<S: 'static> {
    pub exit_init: Call<S>,
    pub terminate: Call<S>,
    pub reset: Call<S>,
    pub free_instance: unsafe extern "C" fn(Handle),
    pub names: [&'static str; 3],
}

/// The [`CallFns`] of the FMU crate `$m`: its exit initialisation, terminate, reset and free
/// functions, in that order.
#[macro_export]
macro_rules! call_fns {
    ($m:ident, $exit:ident, $term:ident, $reset:ident, $free:ident) => {
        $crate::engine::CallFns {
            exit_init: $m::$exit,
            terminate: $m::$term,
            reset: $m::$reset,
            free_instance: $m::$free,
            names: [stringify!($exit), stringify!($term), stringify!($reset)],
        }
    };
}

/// The [`StateFns`] of the FMU crate `$m`: its get, set, free, size, serialize and deserialize
/// functions, in that order.
#[macro_export]
macro_rules! state_fns {
    ($m:ident, $get:ident, $set:ident, $free:ident, $size:ident, $ser:ident, $de:ident) => {
        $crate::engine::StateFns {
            get: $m::$get,
            set: $m::$set,
            free: $m::$free,
            size: $m::$size,
            serialize: $m::$ser,
            deserialize: $m::$de,
            names: [
                stringify!($get),
                stringify!($set),
                stringify!($free),
                stringify!($size),
                stringify!($ser),
                stringify!($de),
            ],
        }
    };
}

/// The base type of a variable, as both versions' descriptions of our models have them
/// (FMI 2.0 Real, Integer/Enumeration, Boolean, String; FMI 3.0 Float64, Int32, Boolean, String).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Real,
    Integer,
    Boolean,
    String,
}

/// One variable of the model description (FMI 3.0: a scalar or an array of `size` values).
#[derive(Clone, Debug)]
pub struct Var {
    pub name: String,
    pub vr: u32,
    pub kind: Kind,
    /// Number of values (1 for a scalar, always 1 in FMI 2.0).
    pub size: usize,
}

/// What the engine needs from the model description.
#[derive(Clone, Debug)]
pub struct Model {
    /// The FMI 2.0 GUID or the FMI 3.0 instantiation token.
    pub token: CString,
    pub vars: Vec<Var>,
}

impl Model {
    pub fn var(&self, name: &str) -> Option<&Var> {
        self.vars.iter().find(|v| v.name == name)
    }

    fn var_at(&self, vr: u32) -> Option<&Var> {
        self.vars.iter().find(|v| v.vr == vr)
    }
}

/// The value of the XML attribute `name` in `tag`.
pub(crate) fn attr<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=\"");
    let start = tag.find(&key)? + key.len();
    let end = start + tag[start..].find('"')?;
    Some(&tag[start..end])
}

/// Communication step sizes a target keeps away from the fuzzer because they are slow, not
/// wrong: every accepted step size in `(above_s, up_to_s]` is replaced by `above_s`.
#[derive(Clone, Copy, Debug)]
pub struct StepCap {
    pub above_s: f64,
    pub up_to_s: f64,
}

/// What a target may not let the fuzzer do, because it would be slow rather than wrong.
pub struct Policy {
    /// Variables whose value is only set from the listed ones (e.g. the plant's damping ratio:
    /// it is part of the coupling-table key, any new value means a ~90 s table build).
    pub restricted_reals: &'static [(&'static str, &'static [f64])],
    /// The same for Integer and Boolean variables (C ints; e.g. the plant's `realism`: on, it
    /// asks for tables of scattered magnets and of another plate, a build of minutes).
    pub restricted_ints: &'static [(&'static str, &'static [i32])],
    /// File-name parameters: set only to [`test_files`] (a fuzzed path could name /dev/zero).
    pub file_params: &'static [&'static str],
    /// Step sizes that cost in proportion to their length (the controller computes every
    /// sample of a step), see [`StepCap`].
    pub step_cap: Option<StepCap>,
}

impl Policy {
    /// The step size `h` as the fuzzer may pass it.
    pub fn step(&self, h: f64) -> f64 {
        match self.step_cap {
            Some(c) if h > c.above_s && h <= c.up_to_s => c.above_s,
            _ => h,
        }
    }
}

/// A fuzzed real: mostly special values, else any bit pattern.
pub fn real(u: &mut Unstructured) -> AResult<f64> {
    const SPECIAL: [f64; 14] = [
        0.0,
        -0.0,
        1.0,
        -1.0,
        1e-4,
        0.5,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::MAX,
        f64::MIN,
        f64::MIN_POSITIVE,
        1e300,
        5e-324,
    ];
    Ok(match u.int_in_range(0..=3u8)? {
        0 | 1 => SPECIAL[u.choose_index(SPECIAL.len())?],
        2 => f64::from_bits(u.arbitrary()?),
        _ => u.int_in_range(-1000i32..=1000)? as f64 * 1e-3,
    })
}

/// A fuzzed NUL-terminated string (NUL bytes of the input become `x`), up to 1200 bytes.
pub fn string(u: &mut Unstructured) -> AResult<CString> {
    let len = u.int_in_range(0..=u.len().min(1200) as u32)? as usize;
    let bytes: Vec<u8> = u
        .bytes(len)?
        .iter()
        .map(|b| if *b == 0 { b'x' } else { *b })
        .collect();
    Ok(CString::new(bytes).unwrap_or_default())
}

/// Values for file-name parameters: empty, missing, a directory, and files that initialisation
/// must refuse (written once per process into a temporary directory).
pub fn test_files() -> &'static [CString] {
    static FILES: std::sync::OnceLock<Vec<CString>> = std::sync::OnceLock::new();
    FILES.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("dlpm-fuzz-{}", std::process::id()));
        let _ = std::fs::create_dir_all(&dir);
        let mut files = vec![CString::default(), c"/nonexistent/dlpm-fuzz.json".into()];
        for (name, text) in [
            ("bad.json", "{"),
            ("array.json", "[1, 2]"),
            ("unknown.toml", "no_such_key = 3\n"),
            ("wrongtype.json", "{\"seed\": \"one\"}"),
        ] {
            let p = dir.join(name);
            if std::fs::write(&p, text).is_ok() {
                files.push(CString::new(p.display().to_string()).unwrap_or_default());
            }
        }
        files.push(CString::new(dir.display().to_string()).unwrap_or_default());
        files
    })
}

/// Whether a status, read back as the C `int` it is, is OK (0), after checking that it is one
/// of the version's `n` statuses (`ty`), naming the function `what` otherwise.
pub fn status_ok(raw: i32, n: i32, ty: &str, what: &str) -> bool {
    assert!((0..n).contains(&raw), "{what} returned {ty} {raw}");
    raw == 0
}

/// [`status_ok`] of a version's status type (a `repr(C)` enum, i.e. a C `int`).
pub fn status<S: Copy>(s: S, n: i32, ty: &str, what: &str) -> bool {
    assert_eq!(std::mem::size_of::<S>(), 4, "a status is a C int");
    // SAFETY: S is a repr(C) enum of the size of an int; read it as the integer the C caller
    // sees (so that an out-of-range value is caught, not undefined behaviour).
    status_ok(
        unsafe { std::mem::transmute_copy::<S, i32>(&s) },
        n,
        ty,
        what,
    )
}

/// The engine's access to a version's value references: `(references, number of values)`
/// of a kind, as [`Driver`] chooses them.
pub type VrsFn<'a> = dyn FnMut(&mut Unstructured, Kind) -> AResult<(Vec<u32>, usize)> + 'a;

/// A logger callback's checks: a status of the version's `n`, non-NULL strings, each read
/// (so that a dangling one would show under the fuzzer).
///
/// # Safety
/// Each non-NULL pointer must be a NUL-terminated string.
pub unsafe fn check_log(status: i32, n: i32, strings: &[*const c_char]) {
    assert!(
        (0..n).contains(&status),
        "logger called with status {status}"
    );
    for p in strings {
        assert!(!p.is_null(), "logger called with a NULL string");
        std::hint::black_box(CStr::from_ptr(*p).to_bytes().len());
    }
}

/// The model description a library serves (`fmi2_layer_model_description`,
/// `fmi3_layer_model_description`: a NUL-terminated string alive for the process).
pub fn served_xml(f: extern "C" fn() -> *const c_char) -> String {
    // SAFETY: see above.
    unsafe { CStr::from_ptr(f()) }
        .to_string_lossy()
        .into_owned()
}

/// The strings a get call returned OK with: each must be non-NULL and readable.
///
/// # Safety
/// Each non-NULL pointer must be a NUL-terminated string (what the layer promises).
pub unsafe fn check_strings(out: &[*const c_char], what: &str) {
    for q in out {
        assert!(!q.is_null(), "{what} returned OK with a NULL string");
        std::hint::black_box(CStr::from_ptr(*q).to_bytes().len());
    }
}

/// Pointer for an array (NULL for an empty one, which the standard allows).
pub fn ptr<T>(v: &[T]) -> *const T {
    if v.is_empty() {
        std::ptr::null()
    } else {
        v.as_ptr()
    }
}

/// The arguments of a fuzzed instantiation that both versions have.
pub struct InstantiateArgs {
    pub name: CString,
    pub null_name: bool,
    pub token: CString,
    pub null_token: bool,
}

/// The values of one set call, one vector per kind (only the one of its kind is filled).
/// Booleans are C ints here; the FMI 3.0 front end passes their low byte (any byte, as a C
/// master could).
pub enum Values {
    Real(Vec<f64>),
    Integer(Vec<i32>),
    Boolean(Vec<i32>),
    String(Vec<*const c_char>),
}

/// One version of the C ABI of one FMU library, as the engine drives it. Every method checks
/// that the status returned is one of the version's own (naming the function otherwise) and
/// returns whether it was OK.
///
/// # Safety
/// The handles passed may be anything (NULL, freed, of another instance, not a handle); every
/// other pointer is valid for the length passed with it.
#[allow(clippy::missing_safety_doc)] // the Safety section above is every method's
pub trait Abi: Sync {
    /// "fmi2" or "fmi3", for messages.
    const VERSION: &'static str;
    /// Whether get/set calls pass the number of values (`nValues`, FMI 3.0) beside the number
    /// of value references: then the engine fuzzes it, and array variables count their size.
    const N_VALUES: bool;

    /// The model description the library serves.
    fn model(&self) -> Model;
    /// A handle of the library that is no handle of this version (a pointer to something else,
    /// or an FMI 2.0 component given to the FMI 3.0 ABI).
    fn alien(&self) -> Handle;
    /// Before the first input, once per process: keep an initialised instance alive (so that
    /// what the library's instances share stays loaded).
    fn keep_alive(&self);
    /// The canonical run before any input (`golden`, of `steps` steps of `h`) checked against
    /// what the library's other ABI gives (FMI 3.0: equal to FMI 2.0's bit for bit).
    fn cross_check(&self, golden: &[f64], steps: usize, h: f64);

    unsafe fn instantiate(&self, name: &CStr, model: &Model) -> Handle;
    unsafe fn instantiate_fuzzed(
        &self,
        u: &mut Unstructured,
        a: &InstantiateArgs,
    ) -> AResult<Handle>;
    /// The default experiment and initialisation: every call must return OK.
    unsafe fn initialise(&self, c: Handle) -> bool;
    /// The first call of initialisation with fuzzed arguments (FMI 2.0 fmi2SetupExperiment,
    /// FMI 3.0 fmi3EnterInitializationMode).
    unsafe fn setup_fuzzed(&self, u: &mut Unstructured, c: Handle) -> AResult<()>;
    unsafe fn enter_init(&self, c: Handle) -> bool;
    unsafe fn set_debug_logging(&self, c: Handle, on: i32, names: &[*const c_char]) -> bool;

    /// A get call of `kind`; `n` values (the number of references in FMI 2.0).
    unsafe fn get(&self, c: Handle, kind: Kind, vrs: &[u32], n: usize) -> bool;
    unsafe fn set(&self, c: Handle, vrs: &[u32], values: &Values) -> bool;
    /// The FMU's own time, if it reports one.
    unsafe fn time(&self, c: Handle) -> Option<f64>;
    /// A step, with the version's checks of what an OK step returns.
    unsafe fn do_step(&self, c: Handle, t: f64, h: f64, flag: i32) -> bool;

    /// The version's status type, its number of values and its name.
    type Status: Copy + 'static;
    const STATUSES: (i32, &'static str);
    /// The type of a serialised state's bytes.
    type Byte: 'static;
    fn states(&self) -> &StateFns<Self::Status, Self::Byte>;
    fn calls(&self) -> &CallFns<Self::Status>;

    unsafe fn exit_init(&self, c: Handle) -> bool {
        let f = self.calls();
        self.ok((f.exit_init)(c), f.names[0])
    }
    unsafe fn terminate(&self, c: Handle) -> bool {
        let f = self.calls();
        self.ok((f.terminate)(c), f.names[1])
    }
    unsafe fn reset(&self, c: Handle) -> bool {
        let f = self.calls();
        self.ok((f.reset)(c), f.names[2])
    }
    unsafe fn free_instance(&self, c: Handle) {
        (self.calls().free_instance)(c)
    }

    /// Whether `s` (of function `what`) is OK, after checking it is one of the version's.
    fn ok(&self, s: Self::Status, what: &str) -> bool {
        status(s, Self::STATUSES.0, Self::STATUSES.1, what)
    }
    unsafe fn get_state(&self, c: Handle, st: &mut Handle) -> bool {
        let f = self.states();
        self.ok((f.get)(c, st), f.names[0])
    }
    unsafe fn set_state(&self, c: Handle, st: Handle) -> bool {
        let f = self.states();
        self.ok((f.set)(c, st), f.names[1])
    }
    unsafe fn free_state(&self, c: Handle, st: *mut Handle) -> bool {
        let f = self.states();
        self.ok((f.free)(c, st), f.names[2])
    }
    unsafe fn state_size(&self, c: Handle, st: Handle, size: &mut usize) -> bool {
        let f = self.states();
        self.ok((f.size)(c, st, size), f.names[3])
    }
    unsafe fn serialize(&self, c: Handle, st: Handle, buf: &mut [u8]) -> bool {
        let f = self.states();
        let p = buf.as_mut_ptr() as *mut Self::Byte;
        self.ok((f.serialize)(c, st, p, buf.len()), f.names[4])
    }
    unsafe fn deserialize(&self, c: Handle, bytes: *const u8, len: usize, st: &mut Handle) -> bool {
        let f = self.states();
        let p = bytes as *const Self::Byte;
        self.ok((f.deserialize)(c, p, len, st), f.names[5])
    }

    /// One of the version's own calls (`which` in 0..4: FMI 2.0 cancelStep, the status
    /// functions, the derivatives; FMI 3.0 event mode and setTime, a type no variable has).
    unsafe fn extra(
        &self,
        u: &mut Unstructured,
        which: u8,
        c: Handle,
        vrs: &mut VrsFn,
    ) -> AResult<()>;

    /// The canonical run's outputs after its steps: (name, value) of every real the
    /// comparison covers, in the order the two versions share.
    unsafe fn outputs(&self, c: Handle, model: &Model) -> Vec<(String, f64)>;
}

/// The canonical run's outputs: (name, value) of each real it compares.
pub type Outputs = [(String, f64)];

/// An instance of this input with its FMU states.
struct Comp {
    c: Handle,
    states: Vec<Handle>,
    /// The process-wide base instance (see [`Driver::base_prologue`]): not freed at the end.
    persistent: bool,
}

/// The base instance and its FMU state right after initialisation, as addresses.
static BASE: std::sync::Mutex<Option<(usize, usize)>> = std::sync::Mutex::new(None);

/// What the list allows `name`, if it lists it.
fn bound_of<T: Copy>(list: &[(&str, T)], name: &str) -> Option<T> {
    list.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

/// What op `op` of [`Driver::op`] calls (for the trace).
fn op_name(op: u8) -> &'static str {
    match op {
        0 => "instantiate",
        1 => "free instance",
        2 => "setup (FMI 2.0) / enter initialisation (FMI 3.0), fuzzed",
        3 => "enter initialisation",
        4 => "exit initialisation",
        5 => "terminate",
        6 => "reset",
        7..=8 | 38..=39 => "get",
        9..=13 => "set",
        14..=25 => "doStep",
        26 => "get FMU state",
        27 => "set FMU state",
        28 => "free FMU state",
        29..=30 => "serialize FMU state",
        31..=32 => "deserialize FMU state",
        35 => "set debug logging",
        _ => "the version's own function",
    }
}

/// Whether to print every call (`DLPM_FUZZ_TRACE=1`, for triage: what an input does).
fn tracing() -> bool {
    static T: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *T.get_or_init(|| std::env::var_os("DLPM_FUZZ_TRACE").is_some())
}

/// The policy's bounds on the values of one set call, by position.
struct Restricted {
    reals: Vec<Option<&'static [f64]>>,
    ints: Vec<Option<&'static [i32]>>,
    file: Vec<bool>,
}

/// Decodes and runs the calls of one input.
pub struct Driver<'a, A: Abi> {
    abi: &'a A,
    model: &'a Model,
    policy: &'a Policy,
    comps: Vec<Comp>,
    freed: Vec<Handle>,
    /// Serialised FMU states seen so far (real ones, to be corrupted).
    blobs: Vec<Vec<u8>>,
    /// Keeps the strings passed to the FMU alive until the end of the input.
    strings: Vec<CString>,
    /// Instantiate calls of this input (see [`MAX_INSTANTIATIONS`]).
    instantiations: u8,
}

/// Fuzzed instantiate calls per input, besides the prologue's.
pub const MAX_INSTANTIATIONS: u8 = 2;

impl<'a, A: Abi> Driver<'a, A> {
    pub fn new(abi: &'a A, model: &'a Model, policy: &'a Policy) -> Self {
        Driver {
            abi,
            model,
            policy,
            comps: vec![],
            freed: vec![],
            blobs: vec![],
            strings: vec![],
            instantiations: 0,
        }
    }

    fn push(&mut self, c: Handle, persistent: bool) {
        self.comps.push(Comp {
            c,
            states: vec![],
            persistent,
        });
    }

    /// A valid instantiation and initialisation (what most inputs start with).
    pub fn prologue(&mut self) {
        let c = unsafe { self.abi.instantiate(c"fuzz", self.model) };
        if !c.is_null() {
            self.push(c, false);
            unsafe { self.abi.initialise(c) };
        }
    }

    /// Like [`Driver::prologue`] for models whose initialisation is expensive: one base
    /// instance lives across inputs and each input starts from it restored (set FMU state) to
    /// its state right after initialisation. The snapshot holds the state machine's state, the
    /// time and every variable, so this is the state a fresh initialisation gives. Only when an
    /// input has freed or reset the base is it built again.
    pub fn base_prologue(&mut self) {
        let abi = self.abi;
        let mut g = BASE.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((c, s0)) = *g {
            let c = c as Handle;
            if unsafe { abi.set_state(c, s0 as Handle) } {
                self.push(c, true);
                return;
            }
            // Freed by an input (then this is a no-op) or not restorable: start again.
            unsafe { abi.free_instance(c) };
            *g = None;
        }
        if tracing() {
            eprintln!("{} base instance (re)built", A::VERSION);
        }
        let c = unsafe { abi.instantiate(c"fuzz", self.model) };
        if c.is_null() {
            return;
        }
        self.push(c, true);
        let mut s0: Handle = std::ptr::null_mut();
        unsafe {
            assert!(abi.initialise(c), "the default initialisation failed");
            assert!(abi.get_state(c, &mut s0), "get FMU state (base) failed");
        }
        *g = Some((c as usize, s0 as usize));
    }

    /// Decodes and runs calls until the bytes run out (at most 64).
    pub fn run(&mut self, u: &mut Unstructured) -> AResult<()> {
        let mut n = 0;
        while !u.is_empty() && n < 64 {
            n += 1;
            self.op(u)?;
        }
        Ok(())
    }

    /// A handle: mostly a live one, sometimes NULL, freed or alien.
    fn component(&self, u: &mut Unstructured) -> AResult<Handle> {
        Ok(match u.int_in_range(0..=15u8)? {
            0 => std::ptr::null_mut(),
            1 if !self.freed.is_empty() => self.freed[u.choose_index(self.freed.len())?],
            2 => self.abi.alien(),
            _ if !self.comps.is_empty() => {
                if u.int_in_range(0..=3u8)? == 0 {
                    self.comps[u.choose_index(self.comps.len())?].c
                } else {
                    self.comps[self.comps.len() - 1].c
                }
            }
            _ => std::ptr::null_mut(),
        })
    }

    fn comp_index(&self, c: Handle) -> Option<usize> {
        self.comps.iter().position(|k| k.c == c)
    }

    fn remember_state(&mut self, c: Handle, st: Handle) {
        if let Some(k) = self.comp_index(c) {
            if !self.comps[k].states.contains(&st) {
                self.comps[k].states.push(st);
            }
        }
    }

    /// Value references (mostly of `kind`, else of another kind, an element inside an array,
    /// or unknown) and the number of values passed with them: what the references ask for,
    /// and with `nValues` (FMI 3.0) sometimes not.
    fn vrs(&self, u: &mut Unstructured, kind: Kind) -> AResult<(Vec<u32>, usize)> {
        vrs(self.model, A::N_VALUES, u, kind)
    }

    /// Which values of a set call are policy-bound, whichever position a restricted variable
    /// is at: what each position may be (reals, ints) and whether it is a file name.
    fn restricted(&self, vrs: &[u32], n: usize) -> Restricted {
        let mut r = Restricted {
            reals: vec![None; n],
            ints: vec![None; n],
            file: vec![false; n],
        };
        let mut at = 0;
        for vr in vrs {
            let v = self.model.var_at(*vr);
            if at < n {
                if let Some(v) = v {
                    let p = self.policy;
                    r.reals[at] = bound_of(p.restricted_reals, &v.name);
                    r.ints[at] = bound_of(p.restricted_ints, &v.name);
                    r.file[at] = p.file_params.contains(&v.name.as_str());
                }
            }
            at += v.map_or(1, |v| v.size);
        }
        r
    }

    fn op(&mut self, u: &mut Unstructured) -> AResult<()> {
        let abi = self.abi;
        // Weighted towards stepping and value exchange after a successful initialisation.
        let op = u.int_in_range(0..=39u8)?;
        if tracing() {
            eprintln!(
                "{} {} ({} instances)",
                A::VERSION,
                op_name(op),
                self.comps.len()
            );
        }
        unsafe {
            match op {
                0 => self.op_instantiate(u)?,
                1 => {
                    let c = self.component(u)?;
                    abi.free_instance(c);
                    if let Some(k) = self.comp_index(c) {
                        self.comps.remove(k);
                        self.freed.push(c);
                    }
                }
                2 => {
                    let c = self.component(u)?;
                    abi.setup_fuzzed(u, c)?;
                }
                3 => {
                    let c = self.component(u)?;
                    abi.enter_init(c);
                }
                4 => {
                    let c = self.component(u)?;
                    abi.exit_init(c);
                }
                5 => {
                    let c = self.component(u)?;
                    abi.terminate(c);
                }
                6 => {
                    let c = self.component(u)?;
                    abi.reset(c);
                }
                7..=8 | 38..=39 => self.op_get(u)?,
                9..=13 => self.op_set(u)?,
                14..=25 => self.op_step(u)?,
                26 => self.op_get_state(u)?,
                27 => {
                    let c = self.component(u)?;
                    let st = self.some_state(u, c)?;
                    abi.set_state(c, st);
                }
                28 => {
                    let c = self.component(u)?;
                    let mut st = self.some_state(u, c)?;
                    let null_arg = u.int_in_range(0..=15u8)? == 0;
                    let p = if null_arg {
                        std::ptr::null_mut()
                    } else {
                        &mut st as *mut _
                    };
                    if abi.free_state(c, p) && !null_arg {
                        assert!(
                            st.is_null(),
                            "{}FreeFMUstate returned OK but left *FMUstate set",
                            A::VERSION
                        );
                    }
                }
                29..=30 => self.op_serialize(u)?,
                31..=32 => self.op_deserialize(u)?,
                35 => {
                    let c = self.component(u)?;
                    let names: Vec<CString> = (0..u.int_in_range(0..=3u8)?)
                        .map(|_| {
                            if u.arbitrary().unwrap_or(false) {
                                c"logStatusError".into()
                            } else {
                                string(u).unwrap_or_default()
                            }
                        })
                        .collect();
                    let ptrs: Vec<*const c_char> = names.iter().map(|s| s.as_ptr()).collect();
                    abi.set_debug_logging(c, u.int_in_range(-1..=2)?, &ptrs);
                }
                _ => {
                    // 33, 34, 36, 37: the version's own functions
                    let c = self.component(u)?;
                    let which = match op {
                        33 => 0,
                        34 => 1,
                        36 => 2,
                        _ => 3,
                    };
                    let model = self.model;
                    abi.extra(u, which, c, &mut |u, k| vrs(model, A::N_VALUES, u, k))?;
                }
            }
        }
        Ok(())
    }

    unsafe fn op_instantiate(&mut self, u: &mut Unstructured) -> AResult<()> {
        // At most 3 live instances, and 2 instantiations per input besides the prologue's:
        // every instantiation writes and hashes the model description (the GUID), a large
        // part of the plant's time, and a third one in the same input runs the same code.
        if self.comps.len() >= 3 || self.instantiations >= MAX_INSTANTIATIONS {
            return Ok(());
        }
        self.instantiations += 1;
        let name: CString = match u.int_in_range(0..=3u8)? {
            0 => CString::default(),
            1 => string(u)?,
            _ => c"fuzz".into(),
        };
        let null_name = u.int_in_range(0..=15u8)? == 0;
        let token: CString = match u.int_in_range(0..=5u8)? {
            0 => string(u)?,
            1 => {
                let mut g = self.model.token.as_bytes().to_vec();
                if let Some(b) = g.last_mut() {
                    *b ^= 1;
                }
                CString::new(g).unwrap_or_default()
            }
            _ => self.model.token.clone(),
        };
        let null_token = u.int_in_range(0..=15u8)? == 0;
        let args = InstantiateArgs {
            name,
            null_name,
            token,
            null_token,
        };
        let c = self.abi.instantiate_fuzzed(u, &args)?;
        if !c.is_null() {
            self.push(c, false);
            self.freed.retain(|f| *f != c);
        }
        Ok(())
    }

    unsafe fn op_get(&mut self, u: &mut Unstructured) -> AResult<()> {
        let c = self.component(u)?;
        let kind = [Kind::Real, Kind::Integer, Kind::Boolean, Kind::String][u.choose_index(4)?];
        let (vrs, n) = self.vrs(u, kind)?;
        self.abi.get(c, kind, &vrs, n);
        Ok(())
    }

    unsafe fn op_set(&mut self, u: &mut Unstructured) -> AResult<()> {
        let c = self.component(u)?;
        let kind = [
            Kind::Real,
            Kind::Real,
            Kind::Integer,
            Kind::Boolean,
            Kind::String,
        ][u.choose_index(5)?];
        let (vrs, n) = self.vrs(u, kind)?;
        let r = self.restricted(&vrs, n);
        // a restricted int: one of its allowed values instead of the fuzzed one
        let bound = |u: &mut Unstructured, x: i32, k: usize| -> AResult<i32> {
            Ok(match r.ints[k] {
                Some(s) => s[u.choose_index(s.len())?],
                None => x,
            })
        };
        let values = match kind {
            Kind::Real => {
                let mut v = Vec::with_capacity(n);
                for s in &r.reals {
                    let mut x = real(u)?;
                    if let Some(s) = s {
                        x = s[u.choose_index(s.len())?];
                    }
                    v.push(x);
                }
                Values::Real(v)
            }
            Kind::Integer => {
                let mut v = Vec::with_capacity(n);
                for k in 0..n {
                    let x = match u.int_in_range(0..=2u8).unwrap_or(0) {
                        0 => u.arbitrary().unwrap_or(0),
                        _ => u.int_in_range(-1..=5).unwrap_or(0),
                    };
                    v.push(bound(u, x, k)?);
                }
                Values::Integer(v)
            }
            Kind::Boolean => {
                let mut v = Vec::with_capacity(n);
                for k in 0..n {
                    let x = match u.int_in_range(0..=3u8).unwrap_or(0) {
                        0 => u.arbitrary().unwrap_or(0),
                        k => (k as i32) - 2,
                    };
                    v.push(bound(u, x, k)?);
                }
                Values::Boolean(v)
            }
            Kind::String => {
                let files = test_files();
                let mut ptrs = Vec::with_capacity(n);
                for is_file in r.file {
                    let s = if is_file {
                        files[u.choose_index(files.len())?].clone()
                    } else {
                        string(u)?
                    };
                    let null = !is_file && u.int_in_range(0..=15u8)? == 0;
                    ptrs.push(if null { std::ptr::null() } else { s.as_ptr() });
                    self.strings.push(s);
                }
                Values::String(ptrs)
            }
        };
        let ok = self.abi.set(c, &vrs, &values);
        if tracing() {
            let names: Vec<&str> = vrs
                .iter()
                .map(|vr| self.model.var_at(*vr).map_or("?", |v| v.name.as_str()))
                .collect();
            let shown = match &values {
                Values::Real(v) => format!("{v:?}"),
                Values::Integer(v) | Values::Boolean(v) => format!("{v:?}"),
                Values::String(v) => format!("{} strings", v.len()),
            };
            eprintln!(
                "  set {names:?} = {shown}: {}",
                if ok { "OK" } else { "refused" }
            );
        }
        Ok(())
    }

    unsafe fn op_step(&mut self, u: &mut Unstructured) -> AResult<()> {
        let c = self.component(u)?;
        let now = self.abi.time(c);
        let t = match u.int_in_range(0..=7u8)? {
            0 => real(u)?,
            1 => now.unwrap_or(0.0) + 1e-3,
            _ => now.unwrap_or(0.0),
        };
        let h = match u.int_in_range(0..=9u8)? {
            0 => real(u)?,
            1 => 1e-6,
            2 => 1e-3,
            3 => 0.1,
            _ => 1e-4,
        };
        let h = self.policy.step(h);
        let ok = self.abi.do_step(c, t, h, u.int_in_range(-1..=2)?);
        if tracing() {
            eprintln!(
                "  doStep t = {t}, h = {h}: {}",
                if ok { "OK" } else { "refused" }
            );
        }
        Ok(())
    }

    /// An FMU state handle: one of `c`'s, one of another instance's, NULL, or alien.
    fn some_state(&self, u: &mut Unstructured, c: Handle) -> AResult<Handle> {
        let own = self.comp_index(c).map(|k| &self.comps[k].states);
        Ok(match u.int_in_range(0..=9u8)? {
            0 => std::ptr::null_mut(),
            1 => self.abi.alien(),
            2 => {
                let all: Vec<Handle> = self
                    .comps
                    .iter()
                    .flat_map(|k| k.states.iter().copied())
                    .collect();
                if all.is_empty() {
                    std::ptr::null_mut()
                } else {
                    all[u.choose_index(all.len())?]
                }
            }
            _ => match own {
                Some(s) if !s.is_empty() => s[u.choose_index(s.len())?],
                _ => std::ptr::null_mut(),
            },
        })
    }

    unsafe fn op_get_state(&mut self, u: &mut Unstructured) -> AResult<()> {
        let c = self.component(u)?;
        let mut st = if u.int_in_range(0..=3u8)? == 0 {
            self.some_state(u, c)?
        } else {
            std::ptr::null_mut()
        };
        if self.abi.get_state(c, &mut st) {
            self.remember_state(c, st);
        }
        Ok(())
    }

    unsafe fn op_serialize(&mut self, u: &mut Unstructured) -> AResult<()> {
        let c = self.component(u)?;
        let st = self.some_state(u, c)?;
        let mut size = 0usize;
        let ok = self.abi.state_size(c, st, &mut size);
        let len = match (ok, u.int_in_range(0..=7u8)?) {
            (true, 0) => size.saturating_sub(1),
            (true, 1) => size + 1,
            (true, _) => size,
            _ => u.int_in_range(0..=64usize)?,
        };
        let mut buf = vec![0u8; len.min(1 << 24)];
        if self.abi.serialize(c, st, &mut buf) {
            assert_eq!(
                buf.len(),
                size,
                "{}SerializeFMUstate accepted a wrong size",
                A::VERSION
            );
            if self.blobs.len() < 4 {
                self.blobs.push(buf);
            }
        }
        Ok(())
    }

    unsafe fn op_deserialize(&mut self, u: &mut Unstructured) -> AResult<()> {
        let c = self.component(u)?;
        let mut data = if self.blobs.is_empty() || u.int_in_range(0..=5u8)? == 0 {
            let n = u.int_in_range(0..=256usize)?;
            u.bytes(n.min(u.len()))?.to_vec()
        } else {
            self.blobs[u.choose_index(self.blobs.len())?].clone()
        };
        // Corrupt a real serialisation: truncate, extend, flip bits.
        match u.int_in_range(0..=4u8)? {
            0 => {
                let n = u.int_in_range(0..=data.len())?;
                data.truncate(n);
            }
            1 => {
                let n = u.int_in_range(0..=16usize)?.min(u.len());
                data.extend_from_slice(u.bytes(n)?);
            }
            2 => {
                for _ in 0..u.int_in_range(1..=4u8)? {
                    if !data.is_empty() {
                        let i = u.choose_index(data.len())?;
                        data[i] ^= u.arbitrary::<u8>()? | 1;
                    }
                }
            }
            _ => {}
        }
        let mut st = if u.arbitrary()? {
            self.some_state(u, c)?
        } else {
            std::ptr::null_mut()
        };
        let p = if u.int_in_range(0..=15u8)? == 0 {
            std::ptr::null()
        } else {
            data.as_ptr()
        };
        if self.abi.deserialize(c, p, data.len(), &mut st) {
            self.remember_state(c, st);
        }
        Ok(())
    }

    /// Frees every instance of this input (their FMU states go with them).
    pub fn finish(&mut self) {
        for k in self.comps.drain(..) {
            if !k.persistent {
                // SAFETY: a live instance of this driver.
                unsafe { self.abi.free_instance(k.c) };
            }
        }
    }
}

impl<A: Abi> Drop for Driver<'_, A> {
    fn drop(&mut self) {
        self.finish();
    }
}

/// Value references and the number of values (see [`Driver::vrs`]).
fn vrs(
    model: &Model,
    n_values: bool,
    u: &mut Unstructured,
    kind: Kind,
) -> AResult<(Vec<u32>, usize)> {
    let n = match u.int_in_range(0..=9u8)? {
        0 => 0,
        1 => u.int_in_range(100..=2000usize)?,
        _ => u.int_in_range(1..=8usize)?,
    };
    let of_kind: Vec<&Var> = model.vars.iter().filter(|v| v.kind == kind).collect();
    let mut out = Vec::with_capacity(n);
    let mut values = 0;
    for _ in 0..n {
        let v = match u.int_in_range(0..=11u8)? {
            0 => {
                out.push([u32::MAX, model.vars.len() as u32, 1_000_000][u.choose_index(3)?]);
                values += 1;
                continue;
            }
            1 => &model.vars[u.choose_index(model.vars.len())?],
            2 => {
                out.push(u.arbitrary()?);
                values += 1;
                continue;
            }
            _ if !of_kind.is_empty() => of_kind[u.choose_index(of_kind.len())?],
            _ => {
                out.push(u.arbitrary()?);
                values += 1;
                continue;
            }
        };
        // an element inside an array (FMI 3.0: not a variable's reference)
        if v.size > 1 && u.int_in_range(0..=7u8)? == 0 {
            out.push(v.vr + u.int_in_range(1..=(v.size as u32 - 1))?);
            values += 1;
        } else {
            out.push(v.vr);
            values += v.size;
        }
    }
    // nValues: mostly what the references ask for, sometimes not
    if n_values && u.int_in_range(0..=7u8)? == 0 {
        values = u.int_in_range(0..=values + 3)?;
    }
    Ok((out, values))
}

/// The canonical sequence on a fresh instance: defaults, `steps` steps of `h` from t = 0;
/// the outputs the version compares ([`Abi::outputs`]).
pub fn canonical_run<A: Abi>(abi: &A, model: &Model, steps: usize, h: f64) -> Vec<(String, f64)> {
    unsafe {
        let c = abi.instantiate(c"canonical", model);
        assert!(!c.is_null(), "a valid {}Instantiate failed", A::VERSION);
        assert!(abi.initialise(c), "the default initialisation failed");
        for k in 0..steps {
            assert!(abi.do_step(c, k as f64 * h, h, 1), "{}DoStep", A::VERSION);
        }
        let out = abi.outputs(c, model);
        assert!(abi.terminate(c), "{}Terminate", A::VERSION);
        abi.free_instance(c);
        out
    }
}

/// One fuzz target of the FMU ABIs (each `fuzz_targets/abi*_*.rs` is one of these).
pub struct Target<A: Abi + 'static> {
    pub abi: &'static A,
    pub policy: Policy,
    /// Inputs between two fresh-instance checks (every input with `DLPM_FUZZ_CHECK_ALL`, as
    /// when replaying files).
    pub check_every: usize,
    /// Steps of `h_s` (s) of the canonical run.
    pub steps: usize,
    pub h_s: f64,
    /// Keep an initialised instance for the whole process, so that what the instances of the
    /// library share (the coupling tables) stays loaded between inputs.
    pub keep_alive: bool,
    /// The valid start of an input is [`Driver::base_prologue`] (else [`Driver::prologue`]).
    pub base_prologue: bool,
    /// The model's own check of the canonical run's outputs (its physics).
    pub physics: Option<fn(&Outputs)>,
}

struct Fixture {
    model: Model,
    golden: Vec<(String, f64)>,
}

impl<A: Abi + 'static> Target<A> {
    /// The model and its canonical run before any input; once per process (a fuzz target is
    /// one process).
    fn fixture(&self) -> &'static Fixture {
        static F: std::sync::OnceLock<Fixture> = std::sync::OnceLock::new();
        F.get_or_init(|| {
            let model = self.abi.model();
            if self.keep_alive {
                self.abi.keep_alive();
            }
            let golden = canonical_run(self.abi, &model, self.steps, self.h_s);
            let values: Vec<f64> = golden.iter().map(|(_, v)| *v).collect();
            self.abi.cross_check(&values, self.steps, self.h_s);
            if let Some(p) = self.physics {
                p(&golden);
            }
            Fixture { model, golden }
        })
    }

    /// One fuzz input: a valid start on most inputs (the first byte's low bits), the calls,
    /// then (every `check_every` inputs) the canonical run on a fresh instance, which must
    /// equal the one before any input bit for bit, and the model's own check.
    pub fn fuzz(&self, data: &[u8]) {
        let f = self.fixture();
        let mut u = Unstructured::new(data);
        {
            let mut d = Driver::new(self.abi, &f.model, &self.policy);
            if u.int_in_range(0..=7u8).unwrap_or(0) != 0 {
                if self.base_prologue {
                    d.base_prologue();
                } else {
                    d.prologue();
                }
            }
            let _ = d.run(&mut u);
            d.finish();
        }
        static COUNT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let n = COUNT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        if !n.is_multiple_of(self.check_every) && std::env::var_os("DLPM_FUZZ_CHECK_ALL").is_none()
        {
            return;
        }
        let now = canonical_run(self.abi, &f.model, self.steps, self.h_s);
        assert_same(&f.golden, &now);
        if let Some(p) = self.physics {
            p(&now);
        }
    }
}

/// Bit-for-bit equality (NaN == NaN of the same bits), naming the first difference.
pub fn assert_same(golden: &[(String, f64)], now: &[(String, f64)]) {
    assert_eq!(golden.len(), now.len());
    for ((name, a), (_, b)) in golden.iter().zip(now) {
        assert!(
            a.to_bits() == b.to_bits(),
            "a fresh instance after the fuzzed calls differs: {name} = {b}, was {a} before any fuzzing",
        );
    }
}

/// The value of `name` among the outputs.
pub fn output(out: &[(String, f64)], name: &str) -> f64 {
    out.iter()
        .find(|(n, _)| n == name)
        .unwrap_or_else(|| panic!("no output {name}"))
        .1
}
