//! The committed networks in `sumo_nets/` are exactly what the generator writes: a
//! change to a scenario must come with its regenerated files (a reviewed diff).

use std::path::Path;

use traco_sumo::scenario::{generate, ScenarioKind};

#[test]
fn regenerated_nets_are_byte_identical_to_the_committed_ones() {
    let tmp = tempfile::tempdir().unwrap();
    generate::generate_all(tmp.path()).unwrap();
    let committed = Path::new(env!("CARGO_MANIFEST_DIR")).join("sumo_nets");
    for kind in ScenarioKind::GENERATED {
        for name in generate::file_names(kind) {
            let fresh = std::fs::read(tmp.path().join(&name)).unwrap();
            let old = std::fs::read(committed.join(&name)).unwrap_or_else(|e| {
                panic!("sumo_nets/{name}: {e} (run `traco-sumo nets generate`)")
            });
            assert!(
                fresh == old,
                "sumo_nets/{name} differs from a fresh generation: run `traco-sumo nets generate` and review the diff"
            );
        }
    }
}

#[test]
fn headers_record_the_netconvert_version_and_nothing_machine_specific() {
    let committed = Path::new(env!("CARGO_MANIFEST_DIR")).join("sumo_nets");
    for kind in ScenarioKind::GENERATED {
        let text =
            std::fs::read_to_string(committed.join(format!("{}.net.xml", kind.name()))).unwrap();
        let header = &text[..text.find("<net ").unwrap()];
        assert!(
            header.contains("by Eclipse SUMO netconvert Version"),
            "{header}"
        );
        assert!(
            !header.contains("generated on"),
            "a time stamp leaked: {header}"
        );
        // Inputs are named relative to netconvert's working folder, never by a path.
        assert!(!header.contains(env!("CARGO_MANIFEST_DIR")), "{header}");
        assert!(
            !header.contains("/tmp") && !header.contains("traco-sumo-nets-"),
            "{header}"
        );
        assert!(
            header.contains(&format!("<node-files value=\"{}.nod.xml\"/>", kind.name())),
            "{header}"
        );
    }
}
