//! Every error of the CLI is said once and names its culprit: the cause of a failure
//! appears once in the message (not once per layer), the message is one `error:` line, and
//! it blames the right thing (the flag, not a config; the destination, not a temp file).

use std::path::Path;
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_traco-sumo");

fn run(args: &[&str], envs: &[(&str, &str)]) -> Output {
    Command::new(BIN)
        .args(args)
        .envs(envs.iter().copied())
        .output()
        .expect("binary runs")
}

/// The failing command's error message: its one `error: ` line, which ends stderr.
fn error_of(args: &[&str], envs: &[(&str, &str)]) -> String {
    let out = run(args, envs);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!out.status.success(), "{args:?} should fail:\n{stderr}");
    let errors: Vec<&str> = stderr.lines().filter(|l| l.starts_with("error:")).collect();
    assert_eq!(
        errors.len(),
        1,
        "{args:?}: one error line wanted:\n{stderr}"
    );
    let at = stderr.find("error:").unwrap();
    let rest = stderr[at..].trim_end();
    // clap adds its "For more information, try '--help'." after a blank line.
    let message = rest.split("\n\n").next().unwrap();
    assert_eq!(
        message.lines().count(),
        1,
        "{args:?}: one line wanted:\n{stderr}"
    );
    assert_said_once(message);
    message.to_string()
}

/// No part of the message (between `: ` and `; ` separators) is said twice.
fn assert_said_once(message: &str) {
    let parts: Vec<&str> = message
        .trim_start_matches("error: ")
        .split([':', ';'])
        .map(str::trim)
        .filter(|p| p.len() >= 12)
        .collect();
    for (i, p) in parts.iter().enumerate() {
        assert!(
            !parts[i + 1..].contains(p),
            "\"{p}\" is said twice in: {message}"
        );
    }
}

fn count(haystack: &str, needle: &str) -> usize {
    haystack.matches(needle).count()
}

fn tollgate() -> String {
    format!("{}/sumo_nets/tollgate.net.xml", env!("CARGO_MANIFEST_DIR"))
}

/// A tiny SUMO run config on the toll plaza (a few seconds of training).
fn tiny_sumo_config(dir: &Path) -> String {
    let cfg = dir.join("sumo.toml");
    std::fs::write(
        &cfg,
        format!(
            "[run]\nsteps = 16\ncheckpoint_every = 1\nplot_every = 100\n\n[env]\nnet = \"{}\"\n\
             agents = 4\nhorizon = 30\nend_at_horizon = true\n\n[learn]\nalgorithm = \"ippo\"\nseed = 5\n\n[learn.ppo]\n\
             train_batch = 32\nminibatch = 16\nepochs = 1\n\n[learn.network]\nhidden = [8, 8]\n",
            tollgate()
        ),
    )
    .unwrap();
    cfg.to_str().unwrap().to_string()
}

const TINY_SYNTHETIC: &str = "[run]\nsteps = 100\n\n[env]\nnet = \"synthetic\"\n\n[learn]\n\
    algorithm = \"copo\"\nseed = 3\n\n[learn.ppo]\ntrain_batch = 64\nminibatch = 32\nepochs = 1\n\n\
    [learn.network]\nhidden = [8, 8]\n";

#[test]
fn a_missing_file_is_said_once() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    let o = out.to_str().unwrap();
    // A --net that is no file is looked up among the bundled nets first.
    let e = error_of(
        &["train", "--net", "/nonexistent/x.net.xml", "--out", o],
        &[],
    );
    assert_eq!(count(&e, "no such net"), 1, "{e}");
    assert_eq!(count(&e, "/nonexistent/x.net.xml"), 1, "{e}");
    // A net file that cannot be read.
    let unreadable = tmp.path().join("dir.net.xml");
    std::fs::create_dir(&unreadable).unwrap();
    let u = unreadable.to_str().unwrap();
    let e = error_of(&["train", "--net", u, "--out", o], &[]);
    assert_eq!(count(&e, u), 1, "{e}");
    assert!(!out.exists(), "a failed start leaves no run folder");
    let e = error_of(&["fcd-summary", "/nonexistent/t.fcd.xml"], &[]);
    assert_eq!(count(&e, "No such file or directory"), 1, "{e}");
    assert_eq!(count(&e, "/nonexistent/t.fcd.xml"), 1, "{e}");
    let e = error_of(&["eval", "--run", "/nonexistent/run"], &[]);
    assert_eq!(count(&e, "/nonexistent/run"), 1, "{e}");
}

#[test]
fn sumo_launch_failures_are_said_once() {
    let tmp = tempfile::tempdir().unwrap();
    for (binary, cause) in [
        ("/nonexistent/sumo", "not found"),
        ("/bin/false", "SUMO exited (exit status: 1)"),
    ] {
        let out = tmp.path().join(binary.replace('/', "_"));
        let e = error_of(
            &[
                "train",
                "--net",
                &tollgate(),
                "--steps",
                "50",
                "--out",
                out.to_str().unwrap(),
            ],
            &[("SUMO_BINARY", binary)],
        );
        assert_eq!(count(&e, cause), 1, "{e}");
        assert_eq!(count(&e, binary), 1, "{e}");
    }
}

/// A full disk: `/dev/full` in place of the temporary file an atomic write starts with.
#[test]
fn a_full_disk_is_said_once_and_names_the_file() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("tiny.toml");
    std::fs::write(&cfg, TINY_SYNTHETIC).unwrap();
    let cfg = cfg.to_str().unwrap();
    let run = tmp.path().join("ckpt");
    std::fs::create_dir_all(run.join("checkpoints")).unwrap();
    std::os::unix::fs::symlink("/dev/full", run.join("checkpoints/.last.ckpt.tmp")).unwrap();
    let e = error_of(
        &["train", "--config", cfg, "--out", run.to_str().unwrap()],
        &[],
    );
    assert_eq!(count(&e, "No space left on device"), 1, "{e}");
    assert_eq!(count(&e, "checkpoints/last.ckpt"), 1, "{e}");
    assert!(e.contains("cannot write checkpoint"), "{e}");

    let run = tmp.path().join("progress");
    std::fs::create_dir_all(&run).unwrap();
    std::os::unix::fs::symlink("/dev/full", run.join(".progress.csv.tmp")).unwrap();
    let e = error_of(
        &["train", "--config", cfg, "--out", run.to_str().unwrap()],
        &[],
    );
    assert_eq!(count(&e, "No space left on device"), 1, "{e}");
    assert!(e.contains("progress.csv"), "{e}");
}

#[test]
fn text_that_is_not_xml_is_called_that_not_empty() {
    let tmp = tempfile::tempdir().unwrap();
    let text = tmp.path().join("notes.net.xml");
    std::fs::write(&text, "hello world\nthis is a README\n").unwrap();
    let t = text.to_str().unwrap();
    let out = tmp.path().join("run");
    let e = error_of(&["train", "--net", t, "--out", out.to_str().unwrap()], &[]);
    assert!(e.contains("is not XML") && e.contains("hello world"), "{e}");
    assert!(!e.contains("empty"), "{e}");
    let e = error_of(&["fcd-summary", t], &[]);
    assert!(e.contains("is not XML") && e.contains("hello world"), "{e}");
    assert!(!e.contains("empty"), "{e}");
    // A really empty file is called empty.
    let empty = tmp.path().join("empty.net.xml");
    std::fs::write(&empty, "").unwrap();
    let e = error_of(
        &[
            "train",
            "--net",
            empty.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        &[],
    );
    assert!(e.contains("is empty"), "{e}");
}

#[test]
fn flags_are_blamed_by_their_own_names() {
    let e = error_of(&["train", "--net", &tollgate(), "--steps", "0"], &[]);
    assert!(e.contains("--steps") && e.contains("at least 1"), "{e}");
    assert!(!e.contains("configs/"), "{e}");
    for flag in ["--agents", "--envs"] {
        let e = error_of(&["train", "--net", &tollgate(), flag, "0"], &[]);
        assert!(e.contains(flag) && e.contains("at least 1"), "{e}");
    }
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    let e = error_of(
        &[
            "train",
            "--net",
            &tollgate(),
            "--agents",
            "500",
            "--out",
            out.to_str().unwrap(),
        ],
        &[],
    );
    assert!(e.contains("--agents") && e.contains("env.agents"), "{e}");
    assert!(!e.contains("num_agents"), "{e}");
}

#[test]
fn export_fcd_checks_its_destination_before_the_export() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tiny_sumo_config(tmp.path());
    let run_dir = tmp.path().join("run");
    let r = run_dir.to_str().unwrap();
    let out = run(&["train", "--config", &cfg, "--out", r], &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let file = tmp.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    let under = file.join("trace.fcd.xml");
    let u = under.to_str().unwrap();
    let full = run(&["export-fcd", "--run", r, "--out", u], &[]);
    let stderr = String::from_utf8_lossy(&full.stderr);
    assert!(!full.status.success());
    // Nothing ran: no progress line, no "exported".
    assert!(
        !stderr.contains("steps/s") && !stderr.contains("exported "),
        "{stderr}"
    );
    let e = error_of(&["export-fcd", "--run", r, "--out", u], &[]);
    assert_eq!(count(&e, u), 1, "{e}");
    assert!(e.contains("is a file, not a folder"), "{e}");
    // No temporary file is named (this test's own folder is a `.tmp` one).
    let others = e.replace(tmp.path().to_str().unwrap(), "TMP");
    assert!(
        !others.contains("at path") && !others.contains(".tmp"),
        "names a temporary file: {e}"
    );
    for (dest, why) in [
        (tmp.path().to_str().unwrap(), "a folder"),
        ("/dev/full", "not a regular file"),
    ] {
        let e = error_of(&["export-fcd", "--run", r, "--out", dest], &[]);
        assert!(e.contains(dest) && e.contains(why), "{e}");
    }
    // And /dev/full is still the device (it used to be renamed over).
    use std::os::unix::fs::FileTypeExt as _;
    assert!(std::fs::metadata("/dev/full")
        .unwrap()
        .file_type()
        .is_char_device());
}

#[test]
fn an_empty_display_is_no_display() {
    let e = error_of(&["replay", "--run", "/nonexistent/run"], &[("DISPLAY", "")]);
    assert!(e.contains("DISPLAY is not set"), "{e}");
}

#[test]
fn a_log_that_is_not_a_terminal_has_no_colour_codes() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("copo.toml");
    std::fs::write(&cfg, TINY_SYNTHETIC).unwrap();
    let out = tmp.path().join("run");
    let o = run(
        &[
            "train",
            "--config",
            cfg.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        &[("RUST_LOG", "traco_sumo=debug")],
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert!(
        stderr.contains("CoPO LCF distribution"),
        "no log line to look at:\n{stderr}"
    );
    assert!(
        !stderr.contains('\u{1b}'),
        "colour codes in a pipe:\n{stderr}"
    );
}
