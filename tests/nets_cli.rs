//! Scenarios by name from any folder: `nets list`, `--net tollgate` / `tollgate.net.xml` /
//! `sumo_nets/tollgate.net.xml` selecting the bundled toll plaza outside the checkout, a
//! user's own file of the same name winning, and the unknown-name message.

use std::path::Path;
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_traco-sumo");
const UNKNOWN: &str = "no such net; bundled: bottleneck, tollgate, parking, intersection";

/// Runs the binary in `cwd` with its cache folder under `cache`.
fn run_in(cwd: &Path, cache: &Path, args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .current_dir(cwd)
        .env("XDG_CACHE_HOME", cache)
        .output()
        .expect("binary runs")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

#[test]
fn nets_list_shows_the_four_with_agents_and_a_description() {
    let tmp = tempfile::tempdir().unwrap();
    let out = run_in(tmp.path(), &tmp.path().join("cache"), &["nets", "list"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let stdout = text(&out.stdout);
    for (name, agents) in [
        ("bottleneck", 20),
        ("tollgate", 40),
        ("parking", 10),
        ("intersection", 30),
    ] {
        let line = stdout
            .lines()
            .find(|l| l.split_whitespace().next() == Some(name))
            .unwrap_or_else(|| panic!("no {name} line in\n{stdout}"));
        let words: Vec<&str> = line.split_whitespace().collect();
        assert_eq!(words[1], agents.to_string(), "{line}");
        assert!(words.len() > 4, "a description follows: {line}");
    }
}

#[test]
fn bundled_names_work_outside_the_checkout_and_say_so() {
    let tmp = tempfile::tempdir().unwrap();
    let cache = tmp.path().join("cache");
    for given in ["tollgate", "tollgate.net.xml", "sumo_nets/tollgate.net.xml"] {
        let out = run_in(tmp.path(), &cache, &["nets", "info", given]);
        let stderr = text(&out.stderr);
        assert!(out.status.success(), "{given}: {stderr}");
        assert!(
            text(&out.stdout).starts_with("tollgate: 40 agents"),
            "{given}: {}",
            text(&out.stdout)
        );
        assert!(
            stderr.contains("net: tollgate (bundled; files in ")
                && stderr.contains(&*cache.to_string_lossy()),
            "{given}: {stderr}"
        );
    }
    // The materialised files are the checked-in ones, all three side by side.
    let dir = std::fs::read_dir(cache.join("traco-sumo"))
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    for file in ["tollgate.net.xml", "tollgate.add.xml", "tollgate.sumocfg"] {
        assert_eq!(
            std::fs::read(dir.join(file)).unwrap(),
            std::fs::read(manifest.join("sumo_nets").join(file)).unwrap(),
            "{file}"
        );
    }
}

#[test]
fn a_users_own_file_of_the_same_name_wins() {
    let tmp = tempfile::tempdir().unwrap();
    let cache = tmp.path().join("cache");
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    // A different net under the bundled name: the file must be the one loaded.
    std::fs::copy(
        manifest.join("sumo_nets/intersection.net.xml"),
        tmp.path().join("bottleneck.net.xml"),
    )
    .unwrap();
    let config = tmp.path().join("generic.toml");
    std::fs::write(&config, "scenario = \"generic\"\nagents = 4\n").unwrap();
    let out = run_in(
        tmp.path(),
        &cache,
        &[
            "nets",
            "info",
            "bottleneck.net.xml",
            "--config",
            config.to_str().unwrap(),
        ],
    );
    let stderr = text(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("net: bottleneck.net.xml (your file)"),
        "{stderr}"
    );
    // The intersection's arms, not the bottleneck's roads.
    let stdout = text(&out.stdout);
    assert!(stdout.starts_with("generic: 4 agents"), "{stdout}");
    assert!(!stdout.contains("eb_in"), "{stdout}");
    assert!(!cache.exists(), "no bundled net was materialised");
}

#[test]
fn an_unknown_name_lists_the_bundled_ones_once() {
    let tmp = tempfile::tempdir().unwrap();
    let cache = tmp.path().join("cache");
    for args in [
        &["train", "--net", "tollgat", "--steps", "10"][..],
        &["nets", "info", "tollgat"][..],
        &["bench", "env", "--net", "tollgat", "--steps", "1"][..],
    ] {
        let out = run_in(tmp.path(), &cache, args);
        assert!(!out.status.success(), "{args:?}");
        assert_eq!(
            text(&out.stderr),
            format!("error: tollgat: {UNKNOWN}\n"),
            "{args:?}"
        );
    }
    let out = run_in(tmp.path(), &cache, &["train", "--net", "mine/my.net.xml"]);
    assert_eq!(
        text(&out.stderr),
        format!("error: mine/my.net.xml: {UNKNOWN}\n")
    );
    assert!(!tmp.path().join("runs").exists(), "no run folder was made");
}

/// The `[env] net = ...` line of a run's config.toml.
fn recorded_net(run: &Path) -> String {
    let text = std::fs::read_to_string(run.join("config.toml")).unwrap();
    let config: toml::Value = toml::from_str(&text).unwrap();
    config["env"]["net"].as_str().unwrap().to_string()
}

#[test]
fn runs_record_their_net_so_eval_works_from_another_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let (here, elsewhere, cache) = (
        tmp.path().join("here"),
        tmp.path().join("elsewhere"),
        tmp.path().join("cache"),
    );
    std::fs::create_dir_all(&here).unwrap();
    std::fs::create_dir_all(&elsewhere).unwrap();
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("sumo_nets/intersection.net.xml"),
        here.join("mine.net.xml"),
    )
    .unwrap();
    let own = std::fs::canonicalize(here.join("mine.net.xml")).unwrap();
    for (k, (net, recorded, said)) in [
        (
            "sumo_nets/tollgate.net.xml",
            "tollgate".to_string(),
            "net: tollgate (bundled",
        ),
        (
            "mine.net.xml",
            own.display().to_string(),
            "net: mine.net.xml (your file)",
        ),
    ]
    .into_iter()
    .enumerate()
    {
        let run = here.join(format!("run-{k}"));
        let r = run.to_str().unwrap();
        let out = run_in(
            &here,
            &cache,
            &[
                "train", "--net", net, "--algo", "ippo", "--steps", "30", "--agents", "4", "--out",
                r,
            ],
        );
        let stderr = text(&out.stderr);
        assert!(out.status.success(), "{net}: {stderr}");
        assert!(stderr.contains(said), "{net}: {stderr}");
        assert_eq!(recorded_net(&run), recorded, "{net}");
        let out = run_in(&elsewhere, &cache, &["eval", "--run", r, "--episodes", "1"]);
        assert!(out.status.success(), "{net}: {}", text(&out.stderr));
        assert!(text(&out.stdout).contains("ippo"), "{}", text(&out.stdout));
    }
}
