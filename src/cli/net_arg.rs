//! The `--net` value shared by the subcommands: a user's file, or a bundled scenario by
//! name (`traco_sumo::scenario::bundled`), and the one line that says which was used.

use std::path::{Path, PathBuf};

use traco_sumo::env::factory::SYNTHETIC;
use traco_sumo::scenario::bundled::{resolve_net, NetOrigin, ResolvedNet};

/// Resolves `net`, says on stderr which net is used, and returns the resolution.
pub fn resolve_and_announce(net: &Path) -> anyhow::Result<ResolvedNet> {
    let resolved = resolve_net(net)?;
    eprintln!("net: {}", resolved.describe());
    Ok(resolved)
}

/// The file SUMO reads for `net` (see [`resolve_and_announce`]).
pub fn net_file(net: &Path) -> anyhow::Result<PathBuf> {
    Ok(resolve_and_announce(net)?.path)
}

/// What a run config records for a resolved net: a bundled scenario by its name (so the
/// run works from any folder), the user's file by its absolute path (so `eval`, `replay`
/// and `--resume` from another folder still find that file, not a bundled one).
pub fn recorded(resolved: &ResolvedNet) -> String {
    match &resolved.origin {
        NetOrigin::Bundled(kind) => kind.name().to_string(),
        NetOrigin::File => std::path::absolute(&resolved.path)
            .unwrap_or_else(|_| resolved.path.clone())
            .display()
            .to_string(),
    }
}

/// A `--net` value as a run config records it: the synthetic track as is, any other net
/// resolved (said on stderr, see [`resolve_and_announce`]) and [`recorded`].
pub fn record(net: &str) -> anyhow::Result<String> {
    if net == SYNTHETIC {
        return Ok(net.to_string());
    }
    Ok(recorded(&resolve_and_announce(Path::new(net))?))
}
