//! Generates the four scenario networks and their side files into a folder.

use std::path::{Path, PathBuf};

use super::error::ScenarioError;
use super::net::Network;
use super::plain_xml::PlainNet;
use super::spec::{ScenarioKind, ScenarioSpec};
use super::{bottleneck, intersection, netconvert, parking, sumo_files, tollgate, Scenario};

/// The plain network of a generated scenario.
pub fn plain(kind: ScenarioKind) -> Option<PlainNet> {
    match kind {
        ScenarioKind::Bottleneck => Some(bottleneck::plain()),
        ScenarioKind::Tollgate => Some(tollgate::plain()),
        ScenarioKind::Parking => Some(parking::plain()),
        ScenarioKind::Intersection => Some(intersection::plain()),
        ScenarioKind::Generic => None,
    }
}

/// Files written for one scenario, relative to the output folder.
pub fn file_names(kind: ScenarioKind) -> [String; 3] {
    let n = kind.name();
    [
        format!("{n}.net.xml"),
        format!("{n}.sumocfg"),
        format!("{n}.add.xml"),
    ]
}

/// Writes `<name>.net.xml`, `<name>.sumocfg` and `<name>.add.xml` for all four
/// scenarios into `out` and returns the paths written. The plain XML goes to a private
/// staging folder so netconvert's header names only relative files.
pub fn generate_all(out: &Path) -> Result<Vec<PathBuf>, ScenarioError> {
    std::fs::create_dir_all(out).map_err(|e| ScenarioError::io(out, e))?;
    let mut written = Vec::new();
    for kind in ScenarioKind::GENERATED {
        written.extend(generate(kind, out)?);
    }
    Ok(written)
}

/// Generates one scenario into `out`.
pub fn generate(kind: ScenarioKind, out: &Path) -> Result<Vec<PathBuf>, ScenarioError> {
    let name = kind.name();
    let plain = plain(kind).ok_or_else(|| ScenarioError::Config {
        path: out.to_owned(),
        message: format!("{name} is not a generated scenario"),
    })?;
    let staging =
        std::env::temp_dir().join(format!("traco-sumo-nets-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&staging).map_err(|e| ScenarioError::io(&staging, e))?;
    let result = (|| {
        let files = plain.write(&staging, name)?;
        let net_name = format!("{name}.net.xml");
        netconvert::build(&staging, &files, &plain.connections, &net_name)?;
        let target = out.join(&net_name);
        std::fs::copy(staging.join(&net_name), &target)
            .map_err(|e| ScenarioError::io(&target, e))?;
        // The side files come from the network as written, so they describe that file.
        let spec = ScenarioSpec::builtin(kind).ok_or_else(|| ScenarioError::Config {
            path: PathBuf::from(format!("configs/scenarios/{name}.toml")),
            message: "the built-in config does not parse".to_owned(),
        })?;
        let scenario = Scenario::from_spec(&spec, Network::read(&target)?)?;
        sumo_files::write_sumocfg(out, name)?;
        sumo_files::write_additional(out, name, &scenario)?;
        Ok(file_names(kind).iter().map(|f| out.join(f)).collect())
    })();
    let _ = std::fs::remove_dir_all(&staging);
    result
}
