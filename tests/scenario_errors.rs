//! Bad networks and configs give clear errors naming the file, and never a panic.

use std::path::Path;

use proptest::prelude::*;
use traco_sumo::scenario::{Network, Scenario, ScenarioError};

fn tollgate_text() -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("sumo_nets/tollgate.net.xml"),
    )
    .unwrap()
}

#[test]
fn a_file_that_is_not_a_net_is_named_in_the_error() {
    let tmp = tempfile::tempdir().unwrap();
    let routes = tmp.path().join("cars.rou.xml");
    std::fs::write(&routes, "<routes><vehicle id=\"a\" depart=\"0\"/></routes>").unwrap();
    let err = Scenario::load(&routes, None).unwrap_err();
    assert!(matches!(err, ScenarioError::NotANet { .. }), "{err}");
    assert!(
        err.to_string().contains("cars.rou.xml") && err.to_string().contains("<routes>"),
        "{err}"
    );

    let junk = tmp.path().join("junk.net.xml");
    std::fs::write(&junk, "this is < not xml at all <<<").unwrap();
    let err = Scenario::load(&junk, None).unwrap_err();
    assert!(err.to_string().contains("junk.net.xml"), "{err}");

    let missing = tmp.path().join("missing.net.xml");
    let err = Scenario::load(&missing, None).unwrap_err();
    assert!(
        matches!(err, ScenarioError::Io { .. }) && err.to_string().contains("missing.net.xml"),
        "{err}"
    );
}

#[test]
fn a_net_without_a_fringe_pair_is_a_clear_error() {
    // A ring: every edge is entered from another edge, so nothing leads in or out.
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    std::fs::write(
        dir.join("ring.nod.xml"),
        r#"<nodes><node id="a" x="0" y="0"/><node id="b" x="100" y="0"/><node id="c" x="50" y="80"/></nodes>"#,
    )
    .unwrap();
    std::fs::write(
        dir.join("ring.edg.xml"),
        r#"<edges><edge id="ab" from="a" to="b"/><edge id="bc" from="b" to="c"/><edge id="ca" from="c" to="a"/></edges>"#,
    )
    .unwrap();
    let ok = std::process::Command::new("netconvert")
        .current_dir(dir)
        .args([
            "-n",
            "ring.nod.xml",
            "-e",
            "ring.edg.xml",
            "-o",
            "ring.net.xml",
            "-X",
            "never",
        ])
        .output()
        .unwrap()
        .status
        .success();
    assert!(ok);
    let err = Scenario::load(&dir.join("ring.net.xml"), None).unwrap_err();
    assert!(
        matches!(err, ScenarioError::NoSpawnDestinationPair { .. }),
        "{err}"
    );
    assert!(err.to_string().contains("ring.net.xml"), "{err}");
}

#[test]
fn a_config_that_does_not_fit_the_net_is_a_clear_error() {
    let tmp = tempfile::tempdir().unwrap();
    let net = Path::new(env!("CARGO_MANIFEST_DIR")).join("sumo_nets/bottleneck.net.xml");
    let cfg = tmp.path().join("bad.toml");
    std::fs::write(&cfg, "scenario = \"bottleneck\"\nagents = 5\n[[spawn]]\nedge = \"nowhere\"\ndestinations = [\"eb_out\"]\n").unwrap();
    let err = Scenario::load(&net, Some(&cfg)).unwrap_err();
    assert!(err.to_string().contains("'nowhere' is not a road"), "{err}");
    // A route that does not exist: eastbound traffic cannot reach the westbound exit.
    std::fs::write(&cfg, "scenario = \"bottleneck\"\nagents = 5\n[[spawn]]\nedge = \"eb_in\"\ndestinations = [\"wb_out\"]\n").unwrap();
    let err = Scenario::load(&net, Some(&cfg)).unwrap_err();
    assert!(
        err.to_string()
            .contains("no route from spawn road 'eb_in' to destination 'wb_out'"),
        "{err}"
    );
    std::fs::write(&cfg, "scenario = \"bottleneck\"\nagents = 500\n[[spawn]]\nedge = \"eb_in\"\ndestinations = [\"eb_out\"]\n").unwrap();
    let err = Scenario::load(&net, Some(&cfg)).unwrap_err();
    assert!(
        err.to_string()
            .contains("500 agents, but the spawn roads hold 24 slots"),
        "{err}"
    );
    std::fs::write(&cfg, "scenario = \"bottleneck\"\nagentz = 5\n").unwrap();
    let err = Scenario::load(&net, Some(&cfg)).unwrap_err();
    assert!(
        matches!(err, ScenarioError::Config { .. }) && err.to_string().contains("bad.toml"),
        "{err}"
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// A net cut anywhere is an error (or, cut after the root closes, a net), never a panic.
    #[test]
    fn truncated_nets_never_panic(cut in 0usize..1_000_000) {
        let text = tollgate_text();
        let cut = cut % text.len();
        let result = Network::from_reader(&text.as_bytes()[..cut], Path::new("cut.net.xml"));
        if let Err(e) = result {
            prop_assert!(e.to_string().contains("cut.net.xml"));
        }
    }

    /// Random bytes flipped into a real net never panic the reader.
    #[test]
    fn corrupted_nets_never_panic(at in 0usize..1_000_000, byte in any::<u8>()) {
        let mut bytes = tollgate_text().into_bytes();
        let at = at % bytes.len();
        bytes[at] = byte;
        let _ = Network::from_reader(&bytes[..], Path::new("bad.net.xml"));
    }
}
