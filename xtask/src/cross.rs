//! The platforms the FMUs carry binaries for, and the cross builds of `dist --targets`.
//!
//! linux64 is the host build. The others are built by one cargo invocation per target for both
//! cdylibs: with the rustup target when it is installed, else with Debian's rustc-web (a rustc
//! with the standard library's source) extracted by `xtask/cross/toolchain.sh` and
//! `-Zbuild-std`, which compiles std for the target from that source. The C linker (and the
//! runner the tests use) come from apt through the same script, run when one is missing.

use std::path::{Path, PathBuf};
use std::process::Command;

/// One platform of the FMUs.
#[derive(Debug)]
pub struct Target {
    /// The name `--targets` takes.
    pub name: &'static str,
    pub triple: &'static str,
    /// `binaries/<this>/` of the FMI 2.0 FMU; None: FMI 2.0 defines no name for the platform.
    pub fmi2: Option<&'static str>,
    /// `binaries/<this>/` of the FMI 3.0 FMU (its platform tuple).
    pub fmi3: &'static str,
    /// The shared library's file name in FMUs: `<model identifier>.<ext>`.
    pub ext: &'static str,
    /// Cargo's file name of a cdylib: `<prefix><crate>.<ext>`.
    pub cargo_prefix: &'static str,
    /// Cross tools (None: the host build): the C linker and the binutils strip.
    pub linker: Option<&'static str>,
    pub strip: Option<&'static str>,
    /// What `toolchain.sh apt <name>` installs, for messages.
    pub apt: &'static str,
    /// The program the tests run its binaries under, and the target's sysroot it needs.
    pub runner: Option<(&'static str, Option<&'static str>)>,
}

pub const TARGETS: &[Target] = &[
    Target {
        name: "linux64",
        triple: "x86_64-unknown-linux-gnu",
        fmi2: Some("linux64"),
        fmi3: "x86_64-linux",
        ext: "so",
        cargo_prefix: "lib",
        linker: None,
        strip: None,
        apt: "",
        runner: None,
    },
    Target {
        name: "win64",
        triple: "x86_64-pc-windows-gnu",
        fmi2: Some("win64"),
        fmi3: "x86_64-windows",
        ext: "dll",
        cargo_prefix: "",
        linker: Some("x86_64-w64-mingw32-gcc"),
        strip: Some("x86_64-w64-mingw32-strip"),
        apt: "gcc-mingw-w64-x86-64 wine64",
        // Debian's wine64 package keeps it off PATH
        runner: Some(("/usr/lib/wine/wine64", None)),
    },
    Target {
        name: "aarch64-linux",
        triple: "aarch64-unknown-linux-gnu",
        fmi2: None,
        fmi3: "aarch64-linux",
        ext: "so",
        cargo_prefix: "lib",
        linker: Some("aarch64-linux-gnu-gcc"),
        strip: Some("aarch64-linux-gnu-strip"),
        apt: "gcc-aarch64-linux-gnu libc6-dev-arm64-cross qemu-user",
        runner: Some(("qemu-aarch64", Some("/usr/aarch64-linux-gnu/lib"))),
    },
];

/// The host build's entry of [`TARGETS`].
pub fn host() -> &'static Target {
    &TARGETS[0]
}

/// `--targets a,b,c` (the host's linux64 is always built: the XML and tables come from it).
pub fn parse(list: &str) -> Result<Vec<&'static Target>, String> {
    let mut out = vec![host()];
    for name in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let t = TARGETS.iter().find(|t| t.name == name).ok_or_else(|| {
            let names: Vec<_> = TARGETS.iter().map(|t| t.name).collect();
            format!(
                "--targets: unknown target {name:?}; known: {}",
                names.join(", ")
            )
        })?;
        if !out.iter().any(|o| o.name == t.name) {
            out.push(t);
        }
    }
    Ok(out)
}

fn on_path(tool: &str) -> bool {
    std::env::var_os("PATH")
        .is_some_and(|p| std::env::split_paths(&p).any(|d| d.join(tool).is_file()))
}

/// The default of `dist`: the host and every cross target whose linker is installed; for the
/// others a message naming what to install.
pub fn available() -> Vec<&'static Target> {
    let mut out = vec![host()];
    for t in &TARGETS[1..] {
        match t.linker {
            Some(l) if !on_path(l) => eprintln!(
                "xtask: dist: no {} binaries: {l} is not installed (apt-get install {}, or \
                 `bash xtask/cross/toolchain.sh apt {}`; `--targets {}` runs that itself as root)",
                t.name, t.apt, t.name, t.name
            ),
            _ => out.push(t),
        }
    }
    out
}

fn script(root: &Path) -> PathBuf {
    root.join("xtask/cross/toolchain.sh")
}

/// Why a cross toolchain is not there.
#[derive(Debug)]
pub enum Missing {
    /// This machine cannot install it: not root, no apt, or the archive unreachable
    /// (`toolchain.sh` exits with [`CANNOT_INSTALL`]).
    CannotInstall(String),
    /// Anything else: a broken set-up, an error.
    Failed(String),
}

impl Missing {
    pub fn message(self) -> String {
        match self {
            Missing::CannotInstall(m) | Missing::Failed(m) => m,
        }
    }
}

/// `toolchain.sh`'s exit status for "cannot install here".
const CANNOT_INSTALL: i32 = 3;

/// Runs `toolchain.sh ARGS`, its messages on stderr; returns its stdout.
fn toolchain(root: &Path, args: &[&str]) -> Result<String, Missing> {
    let mut c = Command::new("bash");
    c.arg(script(root)).args(args);
    eprintln!("xtask: running {c:?}");
    let out = c
        .stderr(std::process::Stdio::inherit())
        .output()
        .map_err(|e| Missing::Failed(format!("cannot run {}: {e}", script(root).display())))?;
    let what = || {
        format!(
            "{} {} failed ({})",
            script(root).display(),
            args.join(" "),
            out.status
        )
    };
    match out.status.code() {
        Some(0) => Ok(String::from_utf8_lossy(&out.stdout).trim().to_string()),
        Some(CANNOT_INSTALL) => Err(Missing::CannotInstall(what())),
        _ => Err(Missing::Failed(what())),
    }
}

/// Is the program that runs this target's binaries on this machine there (wine, qemu-user
/// with the target's libc)?
pub fn runner_present(t: &Target) -> bool {
    t.runner.is_none_or(|(program, sysroot)| {
        (Path::new(program).is_file() || on_path(program))
            && sysroot.is_none_or(|s| Path::new(s).is_dir())
    })
}

/// What a cross build of `t` compiles with.
pub struct Toolchain {
    /// Debian's rustc-web (a wrapper), when rustup has no standard library for the target.
    rustc: Option<String>,
}

/// Makes sure the cross toolchain of `t` is there, installing what is missing through
/// `toolchain.sh` (apt as root; the rustc-web sysroot, extracted once per version); with
/// `runner`, the program the tests run its binaries under too.
pub fn prepare(root: &Path, t: &Target, runner: bool) -> Result<Toolchain, Missing> {
    let Some(linker) = t.linker else {
        return Err(Missing::Failed(format!("{} is the host build", t.name)));
    };
    if !on_path(linker) || (runner && !runner_present(t)) {
        toolchain(root, &["apt", t.name])?;
    }
    let rustc = if rustup_has(root, t.triple) {
        None
    } else {
        Some(toolchain(root, &["rustc"])?)
    };
    Ok(Toolchain { rustc })
}

/// Is the rustup standard library for `triple` installed for the toolchain in use?
fn rustup_has(root: &Path, triple: &str) -> bool {
    Command::new("rustc")
        .current_dir(root)
        .args(["--print", "target-libdir", "--target", triple])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| PathBuf::from(String::from_utf8_lossy(&o.stdout).trim()))
        .and_then(|d| std::fs::read_dir(d).ok())
        .is_some_and(|mut d| {
            d.any(|e| e.is_ok_and(|e| e.file_name().to_string_lossy().starts_with("libstd-")))
        })
}

/// Builds the cdylibs of `packages` for `t` (a cross target, [`prepare`]d) in one cargo
/// invocation, so that their dependencies are compiled once, and returns, per package, the
/// stripped library. `cargo` is a cargo command of the repository (the caller's settings).
pub fn build(
    target_dir: &Path,
    mut cargo: Command,
    t: &Target,
    tc: &Toolchain,
    release: bool,
    packages: &[&str],
) -> Result<Vec<PathBuf>, String> {
    let (Some(linker), Some(strip)) = (t.linker, t.strip) else {
        return Err(format!("{} is the host build, not a cross target", t.name));
    };
    let env_triple = t.triple.to_uppercase().replace('-', "_");
    cargo
        .env(format!("CARGO_TARGET_{env_triple}_LINKER"), linker)
        .args(["build", "--lib", "--target", t.triple]);
    if release {
        cargo.arg("--release");
    }
    for p in packages {
        cargo.args(["-p", p]);
    }
    let dir = match &tc.rustc {
        None => target_dir.to_path_buf(),
        Some(rustc) => {
            // Debian's rustc with the std source; its own target directory (another compiler).
            let dir = target_dir.join("cross");
            cargo
                .env("RUSTC", rustc)
                .env("RUSTC_BOOTSTRAP", "1")
                .env("CARGO_TARGET_DIR", &dir)
                .arg("-Zbuild-std=std,panic_unwind");
            dir
        }
    };
    let t0 = std::time::Instant::now();
    super::run(&mut cargo)?;
    eprintln!(
        "xtask: the {} build took {:.0} s",
        t.name,
        t0.elapsed().as_secs_f64()
    );
    let lib_dir = dir
        .join(t.triple)
        .join(if release { "release" } else { "debug" });
    let stripped = lib_dir.join("stripped");
    std::fs::create_dir_all(&stripped)
        .map_err(|e| format!("cannot create {}: {e}", stripped.display()))?;
    let mut out = vec![];
    for p in packages {
        let file = format!("{}{}.{}", t.cargo_prefix, p.replace('-', "_"), t.ext);
        let dst = stripped.join(&file);
        // The debug line tables of the dev profile and the symbol table (11 → 8 MB for the
        // plant's DLL); the exported functions stay.
        super::run(
            Command::new(strip)
                .arg("--strip-unneeded")
                .arg("-o")
                .arg(&dst)
                .arg(lib_dir.join(&file)),
        )?;
        out.push(dst);
    }
    Ok(out)
}

/// Must `test` run the cross-platform check, or may it skip it where this machine cannot
/// install the toolchain? `DLPM_CROSS=require` or a CI (`CI` set, as CI services do): it
/// must; `DLPM_CROSS=skip`: it is skipped; otherwise it runs where it can.
#[derive(Debug, PartialEq)]
pub enum Need {
    Require,
    WhereInstallable,
    Skip,
}

pub fn need_from(cross: Option<&str>, ci: Option<&str>) -> Result<Need, String> {
    match cross.filter(|v| !v.is_empty()) {
        Some("require") => Ok(Need::Require),
        Some("skip") => Ok(Need::Skip),
        Some(v) => Err(format!("DLPM_CROSS={v:?}: expected require or skip")),
        None if ci.is_some_and(|v| !v.is_empty() && v != "false" && v != "0") => Ok(Need::Require),
        None => Ok(Need::WhereInstallable),
    }
}

pub fn need() -> Result<Need, String> {
    let var = |k| std::env::var(k).ok();
    need_from(var("DLPM_CROSS").as_deref(), var("CI").as_deref())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn targets_parse_with_the_host_always_first_and_unknown_names_refused() {
        let names = |l: &str| parse(l).map(|v| v.iter().map(|t| t.name).collect::<Vec<_>>());
        assert_eq!(
            names("win64,aarch64-linux").unwrap(),
            ["linux64", "win64", "aarch64-linux"]
        );
        assert_eq!(names("linux64").unwrap(), ["linux64"]);
        assert_eq!(
            names("aarch64-linux, win64,win64").unwrap(),
            ["linux64", "aarch64-linux", "win64"]
        );
        let e = parse("win32").unwrap_err();
        assert!(e.contains("\"win32\"") && e.contains("win64"), "{e}");
    }

    #[test]
    fn every_target_has_the_standard_platform_folders() {
        let fmi3: Vec<_> = TARGETS.iter().map(|t| t.fmi3).collect();
        assert_eq!(fmi3, ["x86_64-linux", "x86_64-windows", "aarch64-linux"]);
        let fmi2: Vec<_> = TARGETS.iter().map(|t| t.fmi2).collect();
        assert_eq!(fmi2, [Some("linux64"), Some("win64"), None]);
    }

    #[test]
    fn the_cross_check_is_required_in_ci_and_where_asked_for() {
        assert_eq!(need_from(None, None).unwrap(), Need::WhereInstallable);
        assert_eq!(need_from(None, Some("")).unwrap(), Need::WhereInstallable);
        assert_eq!(
            need_from(None, Some("false")).unwrap(),
            Need::WhereInstallable
        );
        assert_eq!(need_from(None, Some("true")).unwrap(), Need::Require);
        assert_eq!(need_from(Some("require"), None).unwrap(), Need::Require);
        assert_eq!(need_from(Some("skip"), Some("true")).unwrap(), Need::Skip);
        assert!(need_from(Some("yes"), None)
            .unwrap_err()
            .contains("require or skip"));
    }
}
