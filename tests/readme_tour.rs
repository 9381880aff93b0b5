//! The README's five-minute tour runs as written, on a tiny budget, from a folder outside the
//! checkout: the commands are read from the README itself (between the `tour` marks), so
//! the tour cannot drift from what works.
//!
//! The budget: `train` gets a small config (6 agents, 30-step episodes, tiny networks) and
//! 40 env steps, `eval` one episode; everything else runs as printed. `replay` runs sumo-gui
//! on a private Xvfb display (or the session's `DISPLAY`).

use std::path::Path;
use std::process::Command;

use traco_sumo::gui::GuiDisplay;

const BIN: &str = env!("CARGO_BIN_EXE_traco-sumo");

const TINY: &str = r#"
[run]
steps = 40
checkpoint_every = 1
plot_every = 1

[env]
agents = 6
horizon = 30
end_at_horizon = true

[learn]
seed = 0

[learn.ppo]
train_batch = 48
minibatch = 24
epochs = 1

[learn.network]
hidden = [8, 8]

[learn.copo]
meta_iterations = 1

[learn.traco]
order_dim = 4
heads = 2
attention_dim = 8
"#;

/// The tour's commands: the `traco-sumo` lines of the README between the tour marks.
fn tour() -> Vec<Vec<String>> {
    let readme =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md")).unwrap();
    let start = readme.find("<!-- tour:").expect("README has a tour mark");
    let end = readme[start..]
        .find("<!-- tour end -->")
        .expect("the tour ends")
        + start;
    readme[start..end]
        .lines()
        .filter_map(|l| l.trim().strip_prefix("traco-sumo "))
        .map(|l| {
            let l = l.split(" #").next().unwrap();
            l.split_whitespace().map(str::to_string).collect()
        })
        .collect()
}

/// Replaces the value after `flag` (which must be there: the tour shows it).
fn set(args: &mut [String], flag: &str, value: &str) {
    let i = args
        .iter()
        .position(|a| a == flag)
        .unwrap_or_else(|| panic!("the tour's {:?} has no {flag}", args));
    args[i + 1] = value.to_string();
}

#[test]
fn the_readme_tour_runs_on_a_tiny_budget() {
    let commands = tour();
    let names: Vec<&str> = commands.iter().map(|c| c[0].as_str()).collect();
    assert_eq!(
        names,
        [
            "nets",
            "train",
            "eval",
            "eval",
            "replay",
            "export-fcd",
            "fcd-summary"
        ],
        "the tour the README promises: train, eval with a baseline, replay, export, summary"
    );
    let tmp = tempfile::tempdir().unwrap();
    let cwd = tmp.path().join("somewhere");
    std::fs::create_dir_all(&cwd).unwrap();
    let tiny = tmp.path().join("tiny.toml");
    std::fs::write(&tiny, TINY).unwrap();
    let display = GuiDisplay::acquire().expect("an X display for sumo-gui (Xvfb)");

    for mut args in commands {
        match args[0].as_str() {
            "train" => {
                set(&mut args, "--steps", "40");
                args.extend(["--config".to_string(), tiny.display().to_string()]);
            }
            "eval" => set(&mut args, "--episodes", "1"),
            _ => {}
        }
        let out = Command::new(BIN)
            .args(&args)
            .current_dir(&cwd)
            .env("HOME", tmp.path())
            .env("XDG_CACHE_HOME", tmp.path().join("cache"))
            .env("DISPLAY", display.name())
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "traco-sumo {} failed:\n{stderr}",
            args.join(" ")
        );
        match args[0].as_str() {
            "nets" => assert!(stdout.contains("tollgate"), "{stdout}"),
            "train" => assert!(stderr.contains("net: tollgate (bundled"), "{stderr}"),
            "eval" => assert!(stdout.contains("success"), "{stdout}"),
            _ => {}
        }
    }

    // What the tour says each step leaves behind.
    for file in [
        "runs/tour/config.toml",
        "runs/tour/progress.csv",
        "runs/tour/learning_curve.png",
        "runs/tour/checkpoints/last.ckpt",
        "runs/tour/eval-last-s1000000.json",
        "runs/tour/eval-random-s1000000.json",
        "tour.fcd.xml",
        "tour.outcomes.csv",
        "tour-fcd/summary.csv",
        "tour-fcd/summary.json",
        "tour-fcd/trajectories.png",
        "tour-fcd/time_space.png",
    ] {
        let path = cwd.join(file);
        let len = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
        assert!(len > 0, "{file} is missing or empty");
    }
    let png = std::fs::read(cwd.join("tour-fcd/trajectories.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG"));
}
