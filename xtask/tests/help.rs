//! `cargo xtask --help` and `cargo xtask <command> --help` answer before any work: run with a
//! `CARGO` that does not exist and no `.venv` to be made, any build or install would fail.

use std::process::Command;

fn xtask(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(args)
        .env("CARGO", "/nonexistent/cargo")
        .env("PATH", "/nonexistent")
        .output()
        .expect("run xtask")
}

#[test]
fn help_lists_the_commands_and_exits_0_without_building() {
    for a in [&["--help"][..], &["-h"], &["help"]] {
        let o = xtask(a);
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(o.status.success(), "{a:?}: {o:?}");
        for c in [
            "test",
            "reproduce",
            "calibrate",
            "dist",
            "model-descriptions",
            "reference-results",
            "fuzz",
            "wheel",
        ] {
            assert!(out.contains(&format!("  {c} ")), "{a:?}: {out}");
        }
        assert!(!String::from_utf8_lossy(&o.stderr).contains("running"));
    }
}

#[test]
fn reproduce_help_lists_the_users_options_only_and_exits_0_without_building() {
    let o = xtask(&["reproduce", "--help"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{o:?}");
    assert!(
        o.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let options: Vec<&str> = out
        .lines()
        .filter_map(|l| l.trim_start().strip_prefix("--"))
        .collect();
    assert_eq!(options.len(), 16, "{out}");
    for name in [
        "realism calibrated|typical|nominal",
        "calibration FILE",
        "drive model|identified",
        "controller PATH.fmu",
        "learn-trials N",
        "settle S",
        "capture S",
        "resettle S",
        "nominal",
        "only",
        "beyond",
        "no-offset-reading",
        "no-traces",
        "shared-scale",
        "workers N",
        "out DIR",
    ] {
        assert!(options.iter().any(|l| l.starts_with(name)), "{name}: {out}");
    }
    // each with its help, on its line or (a long option) on the next; the folders and the dlpm
    // binary xtask passes are not options
    let lines: Vec<&str> = out.lines().collect();
    for (k, l) in lines.iter().enumerate() {
        if l.trim_start().starts_with("--") && l.split_whitespace().count() <= 3 {
            let next = lines.get(k + 1).map_or("", |n| n.trim_start());
            assert!(
                !next.is_empty() && !next.starts_with("--"),
                "{l}: no help\n{out}"
            );
        }
    }
    assert!(!out.contains("dlpm_bin") && !out.contains("DIST"), "{out}");
}

#[test]
fn no_command_or_a_typo_is_an_error_with_the_usage() {
    for a in [&[][..], &["reproduc"], &["reproduce", "--capture", "six"]] {
        let o = xtask(a);
        assert!(!o.status.success(), "{a:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("xtask: error:"), "{a:?}: {err}");
        assert!(!err.contains("running"), "{a:?}: {err}");
    }
}
