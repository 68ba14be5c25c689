//! `cargo xtask <command>`: the project's automation, in Rust so that it runs wherever cargo does.
//! `cargo xtask --help` lists the commands, `cargo xtask <command> --help` a command's options
//! (both answer before anything is built). The commands and options are the tables [`COMMANDS`],
//! checked before any work starts, so that a typo fails at once instead of after a build.
//!
//! - `dist [--dev] [--with-test-model] [--targets LIST]`: build the FMU libraries (release, or the
//!   optimised dev profile) and write `dist/DLPMPlant.fmu`, `dist/DLPMController.fmu` (and, with
//!   `--with-test-model`, the layer's test model `Dahlquist.fmu`), each with its generated modelDescription.xml, the FMI 3.0 FMUs of the
//!   same libraries under `dist/fmi3/` (same names, `binaries/x86_64-linux/`), then the assembled system
//!   `dist/dlpm.ssp` (also `examples/dlpm.ssp`) and `dist/DLPMSystem.fmu` (fmpy container). The
//!   product FMUs also carry the win64/`x86_64-windows` and `aarch64-linux` libraries of every
//!   cross target built (`cross`, docs/platforms.md); the other commands build the host's only;
//! - `model-descriptions`: rewrite the committed `modelDescription/*.xml` and
//!   `modelDescription/fmi3/*.xml` from the code (a test fails while they differ);
//! - `test`: formatting and lint checks, all Rust tests, the FMUs, a pinned Python `.venv` with
//!   `python/` installed in it (editable), and the pytest suite under `tests/`; also the FMUs
//!   with the cross targets' libraries, which `tests/test_cross_platform.py` runs under wine and
//!   qemu-user (skipped with a warning where the toolchain cannot be installed, outside CI:
//!   `cross_fmus`);
//! - `reproduce [options]`: release FMUs, `.venv`, and the paper's experiments through fmpy
//!   (`python -m dlpm_cosim.reproduce`): tables, `out/tables.json`, figures, traces;
//! - `sweep [options]`: release FMUs, `.venv`, and a robustness sweep of experiments 1-3 over
//!   seeds and scales of the plant's realism on Dask (`python -m dlpm_cosim.sweep`):
//!   `out/sweep/results.csv`, `summary.json`, `sweep.png`;
//! - `wheel`: release FMUs, `.venv`, and the platform wheel of the `dlpm-cosim` package with the
//!   FMUs and the `dlpm` tool inside (`python/build_wheel.py`): `dist/dlpm_cosim-*.whl`;
//! - `reference-results`: release FMUs, `.venv`, then rewrite the reference results beside each
//!   FMU (`fmu-plant/reference/`, `fmu-controller/reference/`; `python/dlpm_cosim/reference.py`)
//!   that `tests/test_reference_results.py` compares against: only after an intended change.
//!
//! The coupling tables go to the one cache every part uses (`dlpm::em::actuation::cache_dir`:
//! `$DLPM_CACHE_DIR`, else `$XDG_CACHE_HOME/dlpm`, else `~/.cache/dlpm`); xtask does not choose
//! it, the `dlpm` CLI does, so the FMUs run by hand later find what xtask built.

mod cross;

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

struct Fmu {
    /// Model identifier: FMU file name and shared-library name inside it.
    id: &'static str,
    /// Cargo package that builds its cdylib.
    package: &'static str,
    /// Shipped in the FMU's `resources/` folder, when it exists.
    resources: &'static str,
    /// Part of the product (committed description under modelDescription/) or the layer's test model.
    product: bool,
}

const FMUS: &[Fmu] = &[
    Fmu {
        id: "DLPMPlant",
        package: "fmu-plant",
        resources: "fmu-plant/resources",
        product: true,
    },
    Fmu {
        id: "DLPMController",
        package: "fmu-controller",
        resources: "fmu-controller/resources",
        product: true,
    },
    Fmu {
        id: "Dahlquist",
        package: "fmu-dahlquist",
        resources: "fmu-dahlquist/resources",
        product: false,
    },
];

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}

fn run(cmd: &mut Command) -> Result<(), String> {
    eprintln!("xtask: running {cmd:?}");
    let st = cmd
        .status()
        .map_err(|e| format!("cannot start {cmd:?}: {e}"))?;
    if st.success() {
        Ok(())
    } else {
        Err(format!("{cmd:?} failed ({st})"))
    }
}

/// The CSV formatter of the traces (crate `trace-csv`) and the variable that tells
/// `python/dlpm_cosim/csvfast.py` where it is.
const TRACE_CSV_LIB: &str = "libtrace_csv.so";
const TRACE_CSV_ENV: &str = "DLPM_TRACE_CSV_LIB";
/// The compiled loop of the Python master (crate `master-loop`) and the variable that tells
/// `python/dlpm_cosim/master.py` where it is.
const MASTER_LOOP_LIB: &str = "libmaster_loop.so";
const MASTER_LOOP_ENV: &str = "DLPM_MASTER_LOOP_LIB";

/// Cargo's target directory: `CARGO_TARGET_DIR`, else `target/` of the repository.
fn target_dir() -> PathBuf {
    std::env::var("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|_| root().join("target"))
}

fn cargo() -> Command {
    let mut c = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    c.current_dir(root());
    if NOT_INCREMENTAL.load(std::sync::atomic::Ordering::Relaxed) {
        c.env("CARGO_INCREMENTAL", "0");
    }
    c
}

/// Set by `test` when the dev build of `dlpm` has never run in this target directory (CI: a
/// fresh clone): its builds then go without incremental compilation (cargo's dev default),
/// whose caches such a run writes and never uses (a fresh-clone CI run here: build 317 s
/// against 399 s). Where `dlpm` was built before, incremental stays on, for the edit-and-test
/// loop; the first build after a non-incremental one recompiles our crates once.
static NOT_INCREMENTAL: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// What `test` and `dist --dev` build: what `cargo test --workspace` needs (dev-dependencies
/// on, so the same features and the same compiled dependencies), with every library (the FMUs'
/// cdylibs) and binary, but not the benches (clippy checks them; building them cost ≈ 50 s of
/// a fresh CI run here).
const DEV_SELECTION: &[&str] = &["--workspace", "--lib", "--bins", "--tests", "--examples"];

/// What [`dist`] writes besides the host's FMUs.
struct DistOpts<'a> {
    with_test_model: bool,
    /// The default coupling tables in the product FMUs' resources.
    ship_tables: bool,
    /// `dlpm.ssp` and `DLPMSystem.fmu` beside the FMUs (needs the .venv, and the tables).
    assemble: bool,
    /// The platforms of the binaries ([`cross::TARGETS`]); the host's first. The test model
    /// is built for the host only.
    targets: &'a [&'static cross::Target],
}

impl DistOpts<'_> {
    /// The FMUs as the commands other than `dist` use them: host binaries, tables, system.
    const HOST: DistOpts<'static> = DistOpts {
        with_test_model: false,
        ship_tables: true,
        assemble: true,
        targets: &[&cross::TARGETS[0]],
    };
}

/// Build the cdylibs and zip the FMUs into `out_dir`. Returns the FMU paths.
fn dist(release: bool, out_dir: &Path, o: &DistOpts) -> Result<Vec<PathBuf>, String> {
    let (with_test_model, ship_tables) = (o.with_test_model, o.ship_tables);
    let mut build = cargo();
    build.arg("build");
    if release {
        build.arg("--release");
        for f in FMUS {
            build.args(["-p", f.package]);
        }
        // the CLI that builds the shipped coupling tables, and the trace formatter the
        // Python master loads (python/dlpm_cosim/csvfast.py)
        build.args(["-p", "dlpm", "-p", "trace-csv", "-p", "master-loop"]);
    } else {
        build.args(DEV_SELECTION);
    }
    run(&mut build)?;
    let target = target_dir();
    let lib_dir = target.join(if release { "release" } else { "debug" });
    std::fs::create_dir_all(out_dir)
        .map_err(|e| format!("cannot create {}: {e}", out_dir.display()))?;
    let abi_dir = target.join("fmi2-abi");
    std::fs::create_dir_all(&abi_dir)
        .map_err(|e| format!("cannot create {}: {e}", abi_dir.display()))?;
    let tables = if ship_tables {
        default_tables(&lib_dir)?
    } else {
        vec![]
    };
    // The cross builds: one cargo invocation per target for every product cdylib.
    let products: Vec<&Fmu> = FMUS.iter().filter(|f| f.product).collect();
    let packages: Vec<&str> = products.iter().map(|f| f.package).collect();
    let mut cross_libs: Vec<(&cross::Target, Vec<PathBuf>)> = vec![];
    for t in o.targets.iter().filter(|t| t.linker.is_some()) {
        let tc = cross::prepare(&root(), t, false).map_err(cross::Missing::message)?;
        let libs = cross::build(&target_dir(), cargo(), t, &tc, release, &packages)?;
        cross_libs.push((t, libs));
    }
    let mut written = vec![];
    for f in FMUS.iter().filter(|f| f.product || with_test_model) {
        let so = lib_dir.join(format!("lib{}.so", f.package.replace('-', "_")));
        let extra = if f.product { tables.clone() } else { vec![] };
        // One library serves both ABIs; each FMU gets its version's description and layout.
        for v in FMI_VERSIONS {
            let dir = out_dir.join(v.subdir);
            std::fs::create_dir_all(&dir)
                .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
            let path = dir.join(format!("{}.fmu", f.id));
            // The description from the host build: the same code, the same XML everywhere.
            let (xml, header) = generated_texts(&so, v)?;
            let host = cross::host();
            let mut binaries = vec![(v.platform(host), host.ext, so.clone())];
            if let Some(k) = products.iter().position(|p| p.id == f.id) {
                for (t, libs) in &cross_libs {
                    if let Some(platform) = v.platform(t) {
                        binaries.push((Some(platform), t.ext, libs[k].clone()));
                    }
                }
            }
            let binaries: Vec<(String, PathBuf)> = binaries
                .into_iter()
                .filter_map(|(p, ext, lib)| {
                    p.map(|p| (format!("binaries/{p}/{}.{ext}", f.id), lib))
                })
                .collect();
            write_fmu(&path, f, &binaries, &xml, &extra)?;
            std::fs::write(
                abi_dir.join(format!("{}{}.h", f.id, v.header_suffix)),
                header,
            )
            .map_err(|e| format!("cannot write ABI header: {e}"))?;
            eprintln!("xtask: wrote {}", path.display());
            written.push(path);
        }
    }
    if o.assemble {
        // The assembled system: dlpm.ssp and the container FMU DLPMSystem.fmu next
        // to the FMUs, built by fmpy in the pinned .venv (about 2 s of CPU); for dist/ also
        // examples/dlpm.ssp (a hard link).
        let py = venv()?;
        let mut asm = Command::new(&py);
        asm.arg(root().join("python/assemble_dist.py")).arg(out_dir);
        if out_dir == root().join("dist") {
            asm.arg("--examples").arg(root().join("examples"));
        }
        let t0 = std::time::Instant::now();
        run(asm.current_dir(root()))?;
        eprintln!(
            "xtask: dlpm.ssp and DLPMSystem.fmu took {:.1} s",
            t0.elapsed().as_secs_f64()
        );
        written.push(out_dir.join("dlpm.ssp"));
        written.push(out_dir.join("DLPMSystem.fmu"));
    }
    Ok(written)
}

/// The FMUs of `test` with the win64 and aarch64-linux binaries too (dev profile, as the host
/// ones), which tests/test_cross_platform.py runs under wine and qemu-user, into `dir`.
/// Returns why they were not built when that is allowed ([`cross::need`]): where this machine
/// cannot install the toolchain (not root, no apt, the archive unreachable) outside CI, or
/// `DLPM_CROSS=skip`; the tests are then skipped with that reason. In CI, or with
/// `DLPM_CROSS=require`, a missing toolchain is an error.
fn cross_fmus(dir: &Path) -> Result<Option<String>, String> {
    let need = cross::need()?;
    if need == cross::Need::Skip {
        return Ok(Some("DLPM_CROSS=skip".into()));
    }
    let t0 = std::time::Instant::now();
    for t in cross::TARGETS.iter().filter(|t| t.linker.is_some()) {
        match cross::prepare(&root(), t, true) {
            Ok(_) => {}
            Err(cross::Missing::CannotInstall(m)) if need == cross::Need::WhereInstallable => {
                let why = format!("the {} toolchain cannot be installed here: {m}", t.name);
                eprintln!(
                    "xtask: WARNING: {why}; the cross-platform tests are SKIPPED (CI, or \
                     DLPM_CROSS=require, makes this an error)"
                );
                return Ok(Some(why));
            }
            Err(e) => return Err(e.message()),
        }
    }
    let every: Vec<&cross::Target> = cross::TARGETS.iter().collect();
    let o = DistOpts {
        assemble: false,
        targets: &every,
        ..DistOpts::HOST
    };
    dist(false, dir, &o)?;
    eprintln!(
        "xtask: the cross-platform FMUs took {:.0} s",
        t0.elapsed().as_secs_f64()
    );
    Ok(None)
}

/// `dist [--dev] [--with-test-model] [--targets LIST]`.
fn dist_command(rest: &[String]) -> Result<(), String> {
    let targets = match rest.iter().position(|a| a == "--targets") {
        Some(i) => cross::parse(rest.get(i + 1).map_or("", String::as_str))?,
        None => cross::available(),
    };
    let o = DistOpts {
        with_test_model: rest.iter().any(|a| a == "--with-test-model"),
        targets: &targets,
        ..DistOpts::HOST
    };
    let written = dist(!rest.iter().any(|a| a == "--dev"), &root().join("dist"), &o)?;
    for p in written
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "fmu"))
    {
        let mb = std::fs::metadata(p).map_or(0.0, |m| m.len() as f64 / 1e6);
        eprintln!("xtask: {} {mb:.1} MB", p.display());
    }
    Ok(())
}

/// The default (nominal) coupling tables, built once by the `dlpm` CLI of this build into the
/// cache directory (about 90 s the first time, then loaded), and the nominal plate model
/// beside them, to ship in both FMUs' resources (their paths, in that order).
/// No directory is passed: the CLI's default is the FMUs' and the tests' (module docs).
fn default_tables(bin_dir: &Path) -> Result<Vec<PathBuf>, String> {
    let dlpm = bin_dir.join("dlpm");
    let mut cmd = Command::new(&dlpm);
    cmd.args(["coupling", "--build-tables", "--json"]);
    eprintln!("xtask: running {cmd:?}");
    let out = cmd
        .stderr(std::process::Stdio::inherit())
        .output()
        .map_err(|e| format!("cannot start {}: {e}", dlpm.display()))?;
    if !out.status.success() {
        return Err(format!("{cmd:?} failed ({})", out.status));
    }
    let v: serde_json::Value = serde_json::from_slice(&out.stdout)
        .map_err(|e| format!("{cmd:?}: expected JSON on stdout: {e}"))?;
    ["path", "plate_path"]
        .iter()
        .map(|k| {
            v[k].as_str()
                .map(PathBuf::from)
                .ok_or_else(|| format!("{cmd:?}: no \"{k}\" in {v}"))
        })
        .collect()
}

/// The FMI versions every FMU is written for, from the same library.
struct FmiVersion {
    /// Folder of the FMU under the output directory (FMI 2.0 stays at the top, as before).
    subdir: &'static str,
    /// FMI 3.0: its folders under `binaries/` are the platform tuples, FMI 2.0 its own names.
    fmi3: bool,
    /// The library's functions that return the description and the ABI header.
    description_symbol: &'static [u8],
    header_symbol: &'static [u8],
    /// `target/fmi2-abi/<id><suffix>.h`.
    header_suffix: &'static str,
    /// The committed descriptions: `modelDescription/<subdir>`.
    committed: &'static str,
}

const FMI_VERSIONS: &[FmiVersion] = &[
    FmiVersion {
        subdir: "",
        fmi3: false,
        description_symbol: b"fmi2_layer_model_description",
        header_symbol: b"fmi2_layer_abi_header",
        header_suffix: "",
        committed: "modelDescription",
    },
    FmiVersion {
        subdir: "fmi3",
        fmi3: true,
        description_symbol: b"fmi3_layer_model_description",
        header_symbol: b"fmi3_layer_abi_header",
        header_suffix: ".fmi3",
        committed: "modelDescription/fmi3",
    },
];

impl FmiVersion {
    /// The folder under `binaries/` for a target, None where this version names none.
    fn platform(&self, t: &cross::Target) -> Option<&'static str> {
        if self.fmi3 {
            Some(t.fmi3)
        } else {
            t.fmi2
        }
    }
}

/// The model description and ABI header of one FMI version, asked from the built library.
fn generated_texts(so: &Path, v: &FmiVersion) -> Result<(String, String), String> {
    type Text = unsafe extern "C" fn() -> *const std::ffi::c_char;
    // SAFETY: our own library; the two functions take nothing and return static C strings.
    unsafe {
        let lib = libloading::Library::new(so)
            .map_err(|e| format!("cannot load {}: {e}", so.display()))?;
        let get = |name: &[u8]| -> Result<String, String> {
            let f: libloading::Symbol<Text> = lib
                .get(name)
                .map_err(|e| format!("{}: {e}", so.display()))?;
            Ok(std::ffi::CStr::from_ptr(f()).to_string_lossy().into_owned())
        };
        Ok((get(v.description_symbol)?, get(v.header_symbol)?))
    }
}

/// Writes the FMU: description, the binaries (path in the FMU, file), the files of the
/// crate's `resources/` folder and the generated `extra` files (resources too).
fn write_fmu(
    path: &Path,
    f: &Fmu,
    binaries: &[(String, PathBuf)],
    xml: &str,
    extra: &[PathBuf],
) -> Result<(), String> {
    use zip::write::SimpleFileOptions;
    let file = std::fs::File::create(path)
        .map_err(|e| format!("cannot create {}: {e}", path.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let opts = SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::default());
    // The coupling tables (~34 MB of doubles) deflate by only 10 %, for ~2 s of CPU per write
    // and ~0.3 s per extraction (every run of every master extracts): stored instead.
    let stored = SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Stored)
        .last_modified_time(zip::DateTime::default());
    let err = |e: &dyn std::fmt::Display| format!("writing {}: {e}", path.display());
    zip.start_file("modelDescription.xml", opts)
        .map_err(|e| err(&e))?;
    zip.write_all(xml.as_bytes()).map_err(|e| err(&e))?;
    for (name, lib) in binaries {
        let binary =
            std::fs::read(lib).map_err(|e| format!("cannot read {}: {e}", lib.display()))?;
        zip.start_file(name, opts).map_err(|e| err(&e))?;
        zip.write_all(&binary).map_err(|e| err(&e))?;
    }
    zip.add_directory("resources/", opts).map_err(|e| err(&e))?;
    let res = root().join(f.resources);
    let mut entries: Vec<PathBuf> = vec![];
    if res.is_dir() {
        entries = std::fs::read_dir(&res)
            .map_err(|e| err(&e))?
            .filter_map(|e| e.ok())
            .map(|e| e.path())
            .collect();
        entries.sort();
    }
    entries.extend(extra.iter().cloned());
    {
        for p in entries.into_iter().filter(|p| p.is_file()) {
            let name = p
                .file_name()
                .and_then(|n| n.to_str())
                .ok_or_else(|| format!("bad resource file name {}", p.display()))?;
            let o = if name.ends_with(".bin") { stored } else { opts };
            zip.start_file(format!("resources/{name}"), o)
                .map_err(|e| err(&e))?;
            zip.write_all(&std::fs::read(&p).map_err(|e| err(&e))?)
                .map_err(|e| err(&e))?;
        }
    }
    zip.finish().map_err(|e| err(&e))?;
    Ok(())
}

fn model_descriptions() -> Result<(), String> {
    let fmu_dir = target_dir().join("fmu-test");
    let o = DistOpts {
        ship_tables: false,
        assemble: false,
        ..DistOpts::HOST
    };
    dist(false, &fmu_dir, &o)?;
    let lib_dir = target_dir().join("debug");
    for v in FMI_VERSIONS {
        let dir = root().join(v.committed);
        std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
        for f in FMUS.iter().filter(|f| f.product) {
            let p = dir.join(format!("{}.xml", f.id));
            let so = lib_dir.join(format!("lib{}.so", f.package.replace('-', "_")));
            let (xml, _) = generated_texts(&so, v)?;
            std::fs::write(&p, xml).map_err(|e| format!("cannot write {}: {e}", p.display()))?;
            eprintln!("xtask: wrote {}", p.display());
        }
    }
    Ok(())
}

/// `.venv` with the pinned requirements and `python/` (the `dlpm_cosim` package) installed
/// editable, so that `import dlpm_cosim` works in that Python from any directory; reinstalled
/// only when the requirements or `python/pyproject.toml` change.
fn venv() -> Result<PathBuf, String> {
    // `test` sets it up on a thread while `dist` may ask for it too: one at a time, so the
    // second caller finds it installed.
    static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let venv = root().join(".venv");
    let py = venv.join("bin/python");
    if !py.exists() {
        run(Command::new("python3").args(["-m", "venv"]).arg(&venv))?;
    }
    let req = root().join("tests/requirements.txt");
    let project = root().join("python/pyproject.toml");
    let read = |p: &Path| {
        std::fs::read_to_string(p).map_err(|e| format!("cannot read {}: {e}", p.display()))
    };
    let want = format!(
        "{}\n# python/pyproject.toml, installed editable:\n{}",
        read(&req)?,
        read(&project)?
    );
    let stamp = venv.join(".requirements-installed");
    if std::fs::read_to_string(&stamp).ok().as_deref() != Some(want.as_str()) {
        let pip = || {
            let mut c = Command::new(&py);
            c.args([
                "-m",
                "pip",
                "install",
                "--quiet",
                "--disable-pip-version-check",
            ]);
            c
        };
        run(pip().arg("-r").arg(&req))?;
        // Without build isolation the pinned setuptools of the requirements builds it, so
        // nothing unpinned is downloaded; without dependencies, since the requirements are them.
        run(pip()
            .args(["--no-build-isolation", "--no-deps", "--editable"])
            .arg(root().join("python")))?;
        std::fs::write(&stamp, want).map_err(|e| e.to_string())?;
    }
    Ok(py)
}

/// Whether the dev profile has built the `dlpm` crate in this target directory.
fn dlpm_built_before() -> bool {
    std::fs::read_dir(target_dir().join("debug/.fingerprint")).is_ok_and(|dir| {
        dir.flatten()
            .any(|e| e.file_name().to_string_lossy().starts_with("dlpm-"))
    })
}

fn test() -> Result<(), String> {
    if !dlpm_built_before() {
        eprintln!("xtask: a fresh target directory: building without incremental compilation");
        NOT_INCREMENTAL.store(true, std::sync::atomic::Ordering::Relaxed);
    }
    run(cargo().args(["fmt", "--all", "--check"]))?;
    // The pinned .venv (pip: downloads, mostly waiting) while the Rust side builds and tests.
    let venv_job = std::thread::spawn(venv);
    // Lints in check mode over every target, benches included; the build below leaves the
    // benches out (nothing runs them here).
    run(cargo().args([
        "clippy",
        "--workspace",
        "--all-targets",
        "--quiet",
        "--",
        "-D",
        "warnings",
    ]))?;
    // The default coupling tables first (built once, ~90 s, then cached), so that the Rust
    // tests that need them load instead of each building their own.
    // (the same selection as `cargo test --workspace` and `dist --dev`: nothing is built twice)
    run(cargo().arg("build").args(DEV_SELECTION).arg("--quiet"))?;
    default_tables(&target_dir().join("debug"))?;
    run(cargo().args(["test", "--workspace", "--quiet"]))?;
    // Fuzz smoke: regressions, seeds and a few seconds per target (docs/fuzzing.md); it reuses
    // the dependencies just built and needs the tables above.
    fuzz(&["--smoke".to_string()])?;
    // The optimised dev profile: the same code as a release, without a second full build. This
    // also builds the `dlpm` CLI the Python tests call.
    let fmu_dir = target_dir().join("fmu-test");
    let o = DistOpts {
        with_test_model: true,
        ..DistOpts::HOST
    };
    dist(false, &fmu_dir, &o)?;
    let cross_dir = root().join("target/fmu-cross");
    let cross_skipped = cross_fmus(&cross_dir)?;
    let py = venv_job
        .join()
        .map_err(|_| "the .venv set-up thread panicked".to_string())??;
    let st = Command::new(&py)
        .args(["-m", "pytest", "-q", "-n", &pytest_workers(), "tests"])
        .current_dir(root())
        .env("DLPM_BIN", target_dir().join("debug/dlpm"))
        .env("DLPM_DIST", &fmu_dir)
        .env("DLPM_CROSS_DIST", &cross_dir)
        .env("DLPM_CROSS_SKIPPED", cross_skipped.unwrap_or_default())
        .env("DLPM_CROSS_SCRIPTS", root().join("xtask/cross"))
        .env("DLPM_ABI_DIR", target_dir().join("fmi2-abi"))
        .env(
            TRACE_CSV_ENV,
            target_dir().join("debug").join(TRACE_CSV_LIB),
        )
        .env(
            MASTER_LOOP_ENV,
            target_dir().join("debug").join(MASTER_LOOP_LIB),
        )
        // `dlpm modes --shapes` draws with this Python's matplotlib.
        .env("DLPM_PYTHON", &py)
        // tests/test_xtask_help.py compares `reproduce --help` with the script's options. Not
        // current_exe(): the build above (`--bins`) replaced this running binary's file.
        .env("DLPM_XTASK", target_dir().join("debug/xtask"))
        .status()
        .map_err(|e| format!("cannot run pytest: {e}"))?;
    if !st.success() {
        return Err(format!("pytest failed ({st})"));
    }
    Ok(())
}

/// pytest-xdist workers: one per core, at most 4 (each loads its own FMUs and tables).
fn pytest_workers() -> String {
    std::thread::available_parallelism()
        .map_or(1, |n| n.get().min(4))
        .to_string()
}

/// Release FMUs into dist/, the pinned .venv, then the sweep (`python -m dlpm_cosim.sweep`)
/// with the arguments, checked against [`SWEEP_OPTS`], in the caller's working directory (so
/// that a relative `--controller` or `--out` is the user's); the default `--out` is the
/// repository's `out/sweep`.
fn sweep(extra: &[String]) -> Result<(), String> {
    let dist_dir = root().join("dist");
    dist(true, &dist_dir, &DistOpts::HOST)?;
    let py = venv()?;
    let mut c = Command::new(&py);
    c.args(["-m", "dlpm_cosim.sweep", "--dist"])
        .arg(&dist_dir)
        .arg("--dlpm")
        .arg(target_dir().join("release/dlpm"));
    if !extra.iter().any(|a| a == "--out") {
        c.arg("--out").arg(root().join("out/sweep"));
    }
    let st = c
        .args(extra)
        .status()
        .map_err(|e| format!("cannot run python -m dlpm_cosim.sweep: {e}"))?;
    if !st.success() {
        return Err(format!(
            "the sweep failed or a requirement was not met ({st})"
        ));
    }
    Ok(())
}

/// Release FMUs into dist/, the pinned .venv, then the experiments through fmpy
/// (`python -m dlpm_cosim.reproduce`: progress, the tables, out/tables.json, figures, traces)
/// in the caller's working directory (a relative `--out` is the user's; the default is the
/// repository's `out/`). The arguments, checked against [`REPRODUCE_OPTS`], go to the module.
fn reproduce(extra: &[String]) -> Result<(), String> {
    experiments("reproduce", "out", extra)
}

/// As [`reproduce`], the fit of `python -m dlpm_cosim.calibrate` (arguments checked against
/// [`CALIBRATE_OPTS`]; the default `--out` is the repository's `out/calibration`).
fn calibrate(extra: &[String]) -> Result<(), String> {
    experiments("calibrate", "out/calibration", extra)
}

/// Release FMUs, the pinned .venv, then `python -m dlpm_cosim.MODULE` with the fresh build.
fn experiments(module: &str, default_out: &str, extra: &[String]) -> Result<(), String> {
    let dist_dir = root().join("dist");
    dist(true, &dist_dir, &DistOpts::HOST)?;
    let py = venv()?;
    let t0 = std::time::Instant::now();
    let mut c = Command::new(&py);
    c.args(["-m", &format!("dlpm_cosim.{module}"), "--dist"])
        .arg(&dist_dir)
        .arg("--dlpm")
        .arg(target_dir().join("release/dlpm"));
    if !extra.iter().any(|a| a == "--out") {
        c.arg("--out").arg(root().join(default_out));
    }
    let st = c
        .args(extra)
        .env(
            TRACE_CSV_ENV,
            target_dir().join("release").join(TRACE_CSV_LIB),
        )
        .env(
            MASTER_LOOP_ENV,
            target_dir().join("release").join(MASTER_LOOP_LIB),
        )
        .status()
        .map_err(|e| format!("cannot run python -m dlpm_cosim.{module}: {e}"))?;
    eprintln!(
        "xtask: {module}: experiments took {:.1} s after the build",
        t0.elapsed().as_secs_f64()
    );
    if !st.success() {
        return Err(format!("python -m dlpm_cosim.{module} failed ({st})"));
    }
    Ok(())
}

/// What PyPI takes by default, and what a user's pip cache should have to hold.
const WHEEL_MAX_BYTES: u64 = 100_000_000;

/// Release FMUs into dist/ (as `dist`), the pinned .venv, then `python/build_wheel.py`: the
/// platform wheel of dlpm-cosim in dist/, with both FMUs, the `dlpm` tool and the trace
/// formatter's library inside (the container FMU and the SSP file are assembled from those on
/// first use). Fails when the wheel exceeds [`WHEEL_MAX_BYTES`].
fn wheel() -> Result<(), String> {
    let dist_dir = root().join("dist");
    dist(true, &dist_dir, &DistOpts::HOST)?;
    let py = venv()?;
    let release = target_dir().join("release");
    let out = Command::new(&py)
        .arg(root().join("python/build_wheel.py"))
        .arg("--fmus")
        .arg(&dist_dir)
        .arg("--dlpm")
        .arg(release.join("dlpm"))
        .arg("--trace-csv")
        .arg(release.join(TRACE_CSV_LIB))
        .arg("--master-loop")
        .arg(release.join(MASTER_LOOP_LIB))
        .arg("--out")
        .arg(&dist_dir)
        .stderr(std::process::Stdio::inherit())
        .output()
        .map_err(|e| format!("cannot run python/build_wheel.py: {e}"))?;
    if !out.status.success() {
        return Err(format!("python/build_wheel.py failed ({})", out.status));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let wheel = PathBuf::from(text.trim().lines().last().unwrap_or_default());
    let size = std::fs::metadata(&wheel)
        .map_err(|e| {
            format!(
                "python/build_wheel.py: no wheel at {}: {e}",
                wheel.display()
            )
        })?
        .len();
    if size > WHEEL_MAX_BYTES {
        return Err(format!(
            "{} is {:.1} MB, more than the {:.0} MB a wheel may have",
            wheel.display(),
            size as f64 / 1e6,
            WHEEL_MAX_BYTES as f64 / 1e6
        ));
    }
    eprintln!(
        "xtask: wrote {} ({:.1} MB); install it with `pip install {}`",
        wheel.display(),
        size as f64 / 1e6,
        wheel.display()
    );
    Ok(())
}

/// Release FMUs into dist/ (as `dist`), the pinned .venv, then `python -m dlpm_cosim.reference`,
/// which runs the reference scenario through the pair, writes each FMU's input file, start
/// values and reference outputs, and fails unless each FMU alone on its input file gives back
/// its closed-loop outputs bit for bit. From the release build because that is what users get;
/// `cargo xtask test` checks its dev-profile FMUs against these files.
fn reference_results() -> Result<(), String> {
    let dist_dir = root().join("dist");
    dist(true, &dist_dir, &DistOpts::HOST)?;
    let py = venv()?;
    run(Command::new(&py)
        .args(["-m", "dlpm_cosim.reference"])
        .arg(&dist_dir)
        .arg(target_dir().join("release/dlpm"))
        .arg(root())
        .current_dir(root().join("python")))
}

/// `fuzz [--seconds N] [--target NAME] [--smoke]`: builds the libFuzzer targets of `fuzz/`
/// (stable toolchain; `fuzz/rustc-sancov` instruments this repository's crates only, and the
/// dependencies are the workspace's own from target/debug), replays `fuzz/regressions/<t>/*`,
/// then fuzzes each target N seconds (default 10) from `fuzz/seeds/<t>/` into the corpus
/// `target/fuzz/corpus/<t>`; prints executions, coverage and crashes; fails on any crash.
/// `--smoke` (what `cargo xtask test` runs): 5 s per target unless `--seconds` says otherwise,
/// on a corpus emptied first (`target/fuzz/smoke-corpus/<t>`), because libFuzzer first runs
/// every input of its corpus whatever the time limit, and a corpus kept from long runs would
/// make the smoke last minutes.
fn fuzz(args: &[String]) -> Result<(), String> {
    const TARGETS: &[&str] = &[
        "abi_dahlquist",
        "abi_controller",
        "abi_plant",
        "abi3_dahlquist",
        "abi3_controller",
        "abi3_plant",
        "config_plant",
    ];
    let t_start = std::time::Instant::now();
    let mut seconds: Option<u64> = None;
    let mut only: Option<String> = None;
    let mut smoke = false;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--seconds" => {
                let v = it.next().ok_or("--seconds: expected a number")?;
                seconds = Some(
                    v.parse()
                        .map_err(|_| format!("--seconds: expected a whole number, got {v}"))?,
                );
            }
            "--target" => only = Some(it.next().ok_or("--target: expected a name")?.clone()),
            "--smoke" => smoke = true,
            other => return Err(format!("fuzz: unknown argument {other}")),
        }
    }
    let seconds = seconds.unwrap_or(if smoke { 5 } else { 10 });
    if let Some(t) = &only {
        if !TARGETS.contains(&t.as_str()) {
            return Err(format!("--target: expected one of {TARGETS:?}, got {t}"));
        }
    }
    let fuzz_dir = root().join("fuzz");
    let target_dir = target_dir();
    let out = target_dir.join("fuzz");
    // fuzz/.cargo/config.toml: target-dir ../target (shared with the workspace's dev build)
    // and the rustc wrapper that adds the sanitizer-coverage passes to our crates only.
    let mut build = cargo();
    build
        .current_dir(&fuzz_dir)
        .args(["build", "--locked", "--quiet"]);
    for t in TARGETS
        .iter()
        .filter(|t| only.as_deref().is_none_or(|o| o == **t))
    {
        build.args(["--bin", t]);
    }
    let t0 = std::time::Instant::now();
    run(&mut build)?;
    eprintln!("xtask: fuzz build took {:.0} s", t0.elapsed().as_secs_f64());
    let mut crashed = vec![];
    let mut table = vec![];
    for t in TARGETS
        .iter()
        .filter(|t| only.as_deref().is_none_or(|o| o == **t))
    {
        let bin = target_dir.join("debug").join(t);
        let artifacts = out.join("artifacts").join(t);
        let corpus = out
            .join(if smoke { "smoke-corpus" } else { "corpus" })
            .join(t);
        if smoke && corpus.exists() {
            std::fs::remove_dir_all(&corpus)
                .map_err(|e| format!("cannot empty {}: {e}", corpus.display()))?;
        }
        let logs = out.join("logs");
        for d in [&artifacts, &corpus, &logs] {
            std::fs::create_dir_all(d)
                .map_err(|e| format!("cannot create {}: {e}", d.display()))?;
        }
        let fuzz_cmd = |extra: &mut dyn FnMut(&mut Command)| -> Result<(bool, String), String> {
            let mut c = Command::new(&bin);
            c.arg(format!("-artifact_prefix={}/", artifacts.display()))
                .arg("-timeout=120")
                .arg("-print_final_stats=1");
            extra(&mut c);
            let o = c
                .output()
                .map_err(|e| format!("cannot run {}: {e}", bin.display()))?;
            Ok((
                o.status.success(),
                String::from_utf8_lossy(&o.stderr).into_owned(),
            ))
        };
        // Every input that once crashed, run once each.
        let reg_dir = fuzz_dir.join("regressions").join(t);
        let mut regs: Vec<PathBuf> = std::fs::read_dir(&reg_dir)
            .map(|d| {
                d.filter_map(|e| e.ok().map(|e| e.path()))
                    .filter(|p| p.is_file())
                    .collect()
            })
            .unwrap_or_default();
        regs.sort();
        if !regs.is_empty() {
            let (ok, log) = fuzz_cmd(&mut |c| {
                c.args(&regs);
            })?;
            let _ = std::fs::write(logs.join(format!("{t}-regressions.log")), &log);
            if !ok {
                crashed.push(format!(
                    "{t}: a regression input crashes again (see {}/{t}-regressions.log)",
                    logs.display()
                ));
            }
        }
        let seeds = fuzz_dir.join("seeds").join(t);
        // The committed corpus (minimised long runs, docs/fuzzing.md): read only, after the
        // writable corpus, which is the only directory libFuzzer writes new inputs to.
        let committed = fuzz_dir.join("corpus").join(t);
        let (ok, log) = fuzz_cmd(&mut |c| {
            // Long call sequences from the start: the default length control takes minutes
            // to let inputs grow past a few bytes (a prologue and one call).
            c.arg(format!("-max_total_time={seconds}"))
                .arg("-len_control=0")
                .arg("-max_len=1024")
                .arg(&corpus);
            for d in [&seeds, &committed] {
                if d.is_dir() {
                    c.arg(d);
                }
            }
        })?;
        let log_path = logs.join(format!("{t}.log"));
        let _ = std::fs::write(&log_path, &log);
        // Without the wrapper's instrumentation libFuzzer still runs, blind; refuse that.
        if !log.contains("inline 8-bit counters") {
            return Err(format!(
                "{t}: the binary has no coverage counters (was fuzz/rustc-sancov bypassed, e.g. \
                 by RUSTC_WRAPPER?); log {}",
                log_path.display()
            ));
        }
        let stat = |k: &str| {
            log.lines()
                .find_map(|l| l.strip_prefix(&format!("stat::{k}:")))
                .map(|v| v.trim().to_string())
                .unwrap_or_else(|| "?".into())
        };
        // The last status line carries the coverage: "#N ... cov: C ft: F corp: K/..".
        let field = |k: &str| {
            log.lines()
                .rev()
                .filter(|l| l.starts_with('#'))
                .find_map(|l| {
                    let mut w = l.split_whitespace();
                    w.by_ref().find(|x| *x == k)?;
                    w.next().map(str::to_string)
                })
                .unwrap_or_else(|| "?".into())
        };
        let row = format!(
            "{t:<16} execs {:>9}  exec/s {:>6}  cov {:>6}  ft {:>6}  corpus {:>5}  crash {}",
            stat("number_of_executed_units"),
            stat("average_exec_per_sec"),
            field("cov:"),
            field("ft:"),
            field("corp:"),
            if ok { "none" } else { "YES" }
        );
        eprintln!("xtask: {row}");
        table.push(row);
        if !ok {
            crashed.push(format!(
                "{t}: crash, input in {} (log {})",
                artifacts.display(),
                log_path.display()
            ));
        }
    }
    println!(
        "fuzz summary ({seconds} s per target{}; build and runs took {:.0} s):",
        if smoke { ", smoke" } else { "" },
        t_start.elapsed().as_secs_f64()
    );
    for r in &table {
        println!("  {r}");
    }
    if crashed.is_empty() {
        Ok(())
    } else {
        Err(crashed.join("; "))
    }
}

/// An option of a command: its name, the placeholder of its value (none for a flag) and one
/// line of help. The placeholder says how the value is checked before any work: `N` a whole
/// number, `S` seconds (a number ≥ 0), `a|b` one of the words, anything else free text.
struct Opt {
    name: &'static str,
    value: Option<&'static str>,
    help: &'static str,
}

/// A command of `cargo xtask`, as `--help` shows it.
struct Cmd {
    name: &'static str,
    about: &'static str,
    opts: &'static [Opt],
}

const fn flag(name: &'static str, help: &'static str) -> Opt {
    Opt {
        name,
        value: None,
        help,
    }
}

const fn valued(name: &'static str, value: &'static str, help: &'static str) -> Opt {
    Opt {
        name,
        value: Some(value),
        help,
    }
}

/// Run length options shared by `reproduce` and `sweep` (both run the experiments the same way).
const SETTLE: Opt = valued(
    "--settle",
    "S",
    "seconds each run settles before its recording (default 2.5)",
);
const RESETTLE: Opt = valued(
    "--resettle",
    "S",
    "the runs at one position share their first SETTLE - S seconds (one FMU state, Exp. 1's settings), then each settles S with its own (default 0.5; 0: each from rest)",
);
const CAPTURE: Opt = valued(
    "--capture",
    "S",
    "seconds recorded per run at 10 kHz (default 6, as in the paper)",
);

/// What a user passes to `reproduce` (`python -m dlpm_cosim.reproduce`, also `dlpm-cosim
/// reproduce`; xtask adds `--dist`, `--dlpm` and the default `--out`).
/// `tests/test_xtask_help.py` checks that the module takes exactly these.
const REPRODUCE_OPTS: &[Opt] = &[
    valued(
        "--learn-trials",
        "N",
        "trials of the learned feedforward for the motion runs (default 1; 0: the paper's controller alone)",
    ),
    SETTLE,
    CAPTURE,
    RESETTLE,
    valued(
        "--realism",
        "calibrated|typical|nominal",
        "the plant's model errors (default calibrated: the typical ones with the magnitudes fitted on Table II)",
    ),
    valued(
        "--calibration",
        "FILE",
        "calibration.json of `calibrate` for --realism calibrated (default the package's own)",
    ),
    flag(
        "--nominal",
        "realism off: the plant is exactly the controller's model (--realism nominal)",
    ),
    valued(
        "--drive",
        "model|identified",
        "where Exp. 2-4 drive: model (default, the paper's: Table I's frequency) or the plant's identified resonance",
    ),
    valued(
        "--only",
        "standstill|motion",
        "one kind of experiment (default both)",
    ),
    flag(
        "--beyond",
        "also Exp. 4, beyond the paper: the disturbance damped by modal feedback",
    ),
    flag(
        "--no-offset-reading",
        "leave the plant's offset reading unconnected: the controller commutates at its estimate in the metrology frame",
    ),
    flag(
        "--no-traces",
        "no out/traces/ (24 runs, 365 MB): the tables and figures only",
    ),
    flag(
        "--shared-scale",
        "Exp. 3's deformation maps on Exp. 2's colour scale (default: each its own)",
    ),
    valued(
        "--workers",
        "N",
        "processes running the experiments (default 2)",
    ),
    valued(
        "--controller",
        "PATH.fmu",
        "a controller FMU of your own instead of ours; refused, naming all it lacks, unless it declares what the experiments set",
    ),
    valued(
        "--out",
        "DIR",
        "output folder: tables.json, figures, traces/ (default the repository's out/)",
    ),
];

/// What a user passes to `sweep` (`python -m dlpm_cosim.sweep`; xtask adds `--dist`, `--dlpm`
/// and the default `--out`). `tests/test_xtask_help.py` checks that the module takes exactly these.
const SWEEP_OPTS: &[Opt] = &[
    valued(
        "--seeds",
        "N",
        "seeds per scale, kind and mode (default 16): the draw of the magnets and the noise",
    ),
    valued("--first-seed", "N", "the first seed (default 1)"),
    valued(
        "--scales",
        "LIST",
        "model-error scales k, comma-separated (default 1): every realism magnitude x k, 0 = nominal",
    ),
    valued(
        "--kinds",
        "LIST",
        "standstill and/or motion, comma-separated (default standstill)",
    ),
    valued(
        "--modes",
        "LIST",
        "flexible modes, comma-separated (default 1,2; standstill also 3,4)",
    ),
    valued(
        "--controller",
        "PATH.fmu",
        "a controller FMU that keeps the interface (default dist/DLPMController.fmu)",
    ),
    valued(
        "--exps",
        "LIST",
        "which of Exp. 1-3 each task runs, comma-separated (default 1,2,3; a controller without ff_oa: 1,2)",
    ),
    valued(
        "--realism",
        "calibrated|typical",
        "the plant's model errors the scales multiply (default calibrated, as reproduce; scales above 1.05 refused there)",
    ),
    valued(
        "--calibration",
        "FILE",
        "calibration.json of `calibrate` for --realism calibrated (default the package's own)",
    ),
    valued(
        "--scheduler",
        "tcp://HOST:PORT",
        "a running Dask scheduler (default: a LocalCluster, one worker per core)",
    ),
    valued(
        "--workers",
        "N",
        "worker processes of the LocalCluster (default one per core)",
    ),
    valued(
        "--out",
        "DIR",
        "results.csv, summary.json, sweep.png (default out/sweep; a rerun resumes)",
    ),
    SETTLE,
    CAPTURE,
    RESETTLE,
    valued(
        "--require",
        "EXPR",
        "COLUMN OP NUMBER every row must meet, e.g. reduction_pct>=85 (repeatable; exit 1 naming the rows)",
    ),
];

/// What a user passes to `calibrate` (`python -m dlpm_cosim.calibrate`, also `dlpm-cosim
/// calibrate`; xtask adds `--dist`, `--dlpm` and the default `--out`).
/// `tests/test_xtask_help.py` checks that the module takes exactly these.
const CALIBRATE_OPTS: &[Opt] = &[
    valued(
        "--max-trials",
        "N",
        "at most this many evaluations of Table II (default 40)",
    ),
    valued(
        "--workers",
        "N",
        "processes running each evaluation's experiments (default 2)",
    ),
    SETTLE,
    CAPTURE,
    valued(
        "--start",
        "NAME=VALUE",
        "a start value of a fitted magnitude, repeatable (default the module's)",
    ),
    flag("--eval", "evaluate the start values once, no fit"),
    flag(
        "--finish",
        "write calibration.json from the trials of a fit stopped early (OUT/trials.json), no runs",
    ),
    valued(
        "--out",
        "DIR",
        "work folder and calibration.json (default the repository's out/calibration)",
    ),
];

const COMMANDS: &[Cmd] = &[
    Cmd {
        name: "test",
        about: "all tests: fmt, clippy, the Rust tests, fuzz smoke, the FMUs for every platform, pytest through fmpy, the win64 and aarch64 FMUs under wine and qemu (a fresh clone: about 35 min on 2 idle cores, estimated in docs/platforms.md)",
        opts: &[],
    },
    Cmd {
        name: "reproduce",
        about: "the paper's experiments (Tables II and III) through fmpy: prints the tables; writes out/ (tables.json, figures, traces)",
        opts: REPRODUCE_OPTS,
    },
    Cmd {
        name: "calibrate",
        about: "fit the plant's uncertain magnitudes (at most four) to the paper's Table II through fmpy: out/calibration/calibration.json (tens of minutes)",
        opts: CALIBRATE_OPTS,
    },
    Cmd {
        name: "sweep",
        about: "robustness sweep of Exp. 1-3 over seeds and scales of the plant's model error on Dask: out/sweep/ (results.csv, summary.json, sweep.png)",
        opts: SWEEP_OPTS,
    },
    Cmd {
        name: "dist",
        about: "dist/DLPMPlant.fmu, DLPMController.fmu, dlpm.ssp, DLPMSystem.fmu (and examples/dlpm.ssp); the FMI 3.0 FMUs in dist/fmi3/",
        opts: &[
            flag(
                "--dev",
                "the optimised dev profile instead of release (the build `test` already made)",
            ),
            valued(
                "--targets",
                "LIST",
                "platforms, comma-separated, of linux64 (always), win64, aarch64-linux; default: every one whose cross linker is installed (xtask/cross/toolchain.sh sets one up)",
            ),
            flag(
                "--with-test-model",
                "also dist/Dahlquist.fmu, the layer's test model (the anchor of python/bench_dostep.py)",
            ),
        ],
    },
    Cmd {
        name: "wheel",
        about: "dist/dlpm_cosim-*.whl: the Python package with both FMUs and the dlpm tool (`pip install` it; no Rust needed)",
        opts: &[],
    },
    Cmd {
        name: "model-descriptions",
        about: "rewrite modelDescription/*.xml and modelDescription/fmi3/*.xml from the code (after an intended change; a test diffs them)",
        opts: &[],
    },
    Cmd {
        name: "reference-results",
        about: "rewrite the reference results in fmu-plant/reference/ and fmu-controller/reference/ (after an intended change)",
        opts: &[],
    },
    Cmd {
        name: "fuzz",
        about: "libFuzzer on the three FMUs' C ABI and the config parser (docs/fuzzing.md)",
        opts: &[
            valued(
                "--seconds",
                "N",
                "seconds per target (default 10; 5 with --smoke)",
            ),
            valued(
                "--target",
                "NAME",
                "one target: abi_dahlquist, abi_controller, abi_plant or config_plant",
            ),
            flag(
                "--smoke",
                "what `test` runs: the regressions, then a few seconds per target on an emptied corpus",
            ),
        ],
    },
];

fn usage() -> String {
    let mut o = String::from("usage: cargo xtask <command> [options]\n\ncommands:\n");
    for c in COMMANDS {
        o += &format!("  {:<20}{}\n", c.name, c.about);
    }
    o += "\n`cargo xtask <command> --help` lists a command's options. The coupling tables are \
          cached in $DLPM_CACHE_DIR,\nelse $XDG_CACHE_HOME/dlpm, else ~/.cache/dlpm \
          (135 MB once, then 34 MB per table variant).\n";
    o
}

fn command_help(c: &Cmd) -> String {
    let mut o = format!(
        "usage: cargo xtask {}{}\n\n{}\n",
        c.name,
        if c.opts.is_empty() { "" } else { " [options]" },
        c.about
    );
    if !c.opts.is_empty() {
        o += "\noptions:\n";
        for opt in c.opts {
            let left = match opt.value {
                Some(v) => format!("{} {v}", opt.name),
                None => opt.name.to_string(),
            };
            // a name longer than the column starts its help on the next line
            if left.chars().count() >= 30 {
                o += &format!("  {left}\n  {:30}{}\n", "", opt.help);
            } else {
                o += &format!("  {left:<30}{}\n", opt.help);
            }
        }
    }
    o
}

/// Checks a command's arguments against its options (names, values) before any work.
fn check_args(c: &Cmd, args: &[String]) -> Result<(), String> {
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let opt = c.opts.iter().find(|o| o.name == a).ok_or_else(|| {
            format!(
                "{}: unknown argument {a} (`cargo xtask {} --help` lists the options)",
                c.name, c.name
            )
        })?;
        let Some(kind) = opt.value else { continue };
        let v = it
            .next()
            .ok_or_else(|| format!("{} {}: expected a value {kind}", c.name, a))?;
        let ok = match kind {
            "N" => v.parse::<u64>().is_ok(),
            "S" => v.parse::<f64>().is_ok_and(|x| x.is_finite() && x >= 0.0),
            k if k.contains('|') => k.split('|').any(|w| w == v),
            _ => true,
        };
        if !ok {
            let what = match kind {
                "N" => "a whole number".to_string(),
                "S" => "seconds, a number >= 0".to_string(),
                k => format!("one of {}", k.replace('|', ", ")),
            };
            return Err(format!("{} {a}: expected {what}, got {v}", c.name));
        }
    }
    Ok(())
}

/// What the command line asks for, decided before anything runs.
enum Request<'a> {
    /// Text for stdout, exit 0.
    Help(String),
    /// A command with its checked arguments.
    Run(&'static Cmd, &'a [String]),
}

fn parse(args: &[String]) -> Result<Request<'_>, String> {
    let is_help = |a: &String| a == "--help" || a == "-h";
    let Some(first) = args.first() else {
        return Err(format!("expected a command\n\n{}", usage()));
    };
    if is_help(first) || first == "help" {
        return Ok(Request::Help(match args.get(1) {
            Some(name) => command_help(find_command(name)?),
            None => usage(),
        }));
    }
    let c = find_command(first)?;
    let rest = &args[1..];
    if rest.iter().any(is_help) {
        return Ok(Request::Help(command_help(c)));
    }
    check_args(c, rest)?;
    Ok(Request::Run(c, rest))
}

fn find_command(name: &str) -> Result<&'static Cmd, String> {
    COMMANDS
        .iter()
        .find(|c| c.name == name)
        .ok_or_else(|| format!("unknown command {name}\n\n{}", usage()))
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match parse(&args) {
        Ok(Request::Help(text)) => {
            print!("{text}");
            return ExitCode::SUCCESS;
        }
        Ok(Request::Run(c, rest)) => match c.name {
            "dist" => dist_command(rest),
            "model-descriptions" => model_descriptions(),
            "wheel" => wheel(),
            "test" => test(),
            "reproduce" => reproduce(rest),
            "calibrate" => calibrate(rest),
            "sweep" => sweep(rest),
            "fuzz" => fuzz(rest),
            "reference-results" => reference_results(),
            other => Err(format!("command {other} has no implementation")),
        },
        Err(e) => Err(e),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: error: {e}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(a: &[&str]) -> Vec<String> {
        a.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn every_command_answers_help_and_lists_its_options() {
        for c in COMMANDS {
            for h in ["--help", "-h"] {
                let a = args(&[c.name, h]);
                let Ok(Request::Help(text)) = parse(&a) else {
                    panic!("{} {h}: expected help", c.name)
                };
                for o in c.opts {
                    assert!(text.contains(o.name) && text.contains(o.help), "{text}");
                }
            }
        }
    }

    #[test]
    fn bad_arguments_fail_before_any_work_naming_them() {
        for (a, needle) in [
            (&["reproduce", "--learn-trial", "2"][..], "--learn-trial"),
            (&["reproduce", "--settle"][..], "expected a value"),
            (&["reproduce", "--settle", "-1"][..], "seconds"),
            (&["reproduce", "--only", "both"][..], "standstill, motion"),
            (&["reproduce", "--workers", "two"][..], "whole number"),
            (&["sweep", "--seeds", "many"][..], "whole number"),
            (&["sweep", "--seed", "3"][..], "--seed"),
            (&["sweep", "--capture", "-0.1"][..], "seconds"),
            (&["dist", "--release"][..], "--release"),
            (&["tests"][..], "unknown command tests"),
        ] {
            match parse(&args(a)) {
                Err(e) => assert!(e.contains(needle), "{a:?}: {e}"),
                Ok(_) => panic!("{a:?}: accepted"),
            }
        }
        assert!(matches!(
            parse(&args(&["reproduce", "--only", "motion", "--learn-trials", "0", "--nominal"])),
            Ok(Request::Run(c, _)) if c.name == "reproduce"
        ));
    }
}
