//! The four scenario networks built into the binary, so `--net tollgate` works from any
//! folder, also after `cargo install`.
//!
//! Each bundled scenario is its `.net.xml`, `.add.xml` and `.sumocfg` from `sumo_nets/`
//! (`include_bytes!`). SUMO reads files, so [`BundledNet::materialise`] writes the three
//! into a cache folder named after their content (`~/.cache/traco-sumo/nets-<hash>/`), once;
//! later calls find them there. A new binary with changed nets gets a new folder, so a
//! stale copy is never used.
//!
//! [`resolve_net`] is the rule every `--net` follows: a path that exists as a file is the
//! user's own net; otherwise a bundled name (`tollgate`, `tollgate.net.xml`, or any path
//! whose file name is `tollgate.net.xml`, such as `sumo_nets/tollgate.net.xml` from another
//! folder) is the bundled net; anything else is [`NetLookupError::NoSuchNet`].
//!
//! ```no_run
//! use traco_sumo::scenario::bundled::{resolve_net, NetOrigin};
//! let net = resolve_net("tollgate".as_ref()).unwrap();
//! assert!(matches!(net.origin, NetOrigin::Bundled(_)));
//! println!("SUMO reads {}", net.path.display());
//! ```

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::OnceLock;

use super::spec::{ScenarioKind, ScenarioSpec};

/// One scenario's files as built into the binary.
#[derive(Debug)]
pub struct BundledNet {
    pub kind: ScenarioKind,
    /// One line for `nets list`.
    pub description: &'static str,
    /// `(file name, content)`: the `.net.xml` first, then the `.add.xml` and `.sumocfg`
    /// (which name the other two by relative file name, so the three stay together).
    pub files: [(&'static str, &'static [u8]); 3],
}

macro_rules! bundled {
    ($kind:expr, $name:literal, $description:literal) => {
        BundledNet {
            kind: $kind,
            description: $description,
            files: [
                (
                    concat!($name, ".net.xml"),
                    include_bytes!(concat!("../../sumo_nets/", $name, ".net.xml")),
                ),
                (
                    concat!($name, ".add.xml"),
                    include_bytes!(concat!("../../sumo_nets/", $name, ".add.xml")),
                ),
                (
                    concat!($name, ".sumocfg"),
                    include_bytes!(concat!("../../sumo_nets/", $name, ".sumocfg")),
                ),
            ],
        }
    };
}

/// The bundled scenarios, in [`ScenarioKind::GENERATED`] order.
pub static BUNDLED: [BundledNet; 4] = [
    bundled!(
        ScenarioKind::Bottleneck,
        "bottleneck",
        "4 lanes per direction narrowing to a 20 m single-lane neck and back"
    ),
    bundled!(
        ScenarioKind::Tollgate,
        "tollgate",
        "3 lanes widening to 8 toll lanes with booths; stay 30 steps in the toll block"
    ),
    bundled!(
        ScenarioKind::Parking,
        "parking",
        "an aisle with 8 parking spaces and a T-junction; park, or leave a space for an exit"
    ),
    bundled!(
        ScenarioKind::Intersection,
        "intersection",
        "an unsignalised 4-way junction, 2 lanes per direction, U-turns included"
    ),
];

/// The bundled names, as the unknown-name error lists them.
pub const BUNDLED_NAMES: &str = "bottleneck, tollgate, parking, intersection";

/// Why a `--net` value selects no network.
#[derive(Debug, thiserror::Error)]
pub enum NetLookupError {
    /// Not an existing file, and not the name of a bundled scenario.
    #[error("{given}: no such net; bundled: bottleneck, tollgate, parking, intersection")]
    NoSuchNet { given: String },
    /// The bundled files could not be written to the cache folder.
    #[error("cannot write {path} (a copy of the bundled nets)")]
    Materialise {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// Which network a `--net` value selected.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum NetOrigin {
    /// The user's own file (the path existed).
    File,
    /// A bundled scenario, materialised in the cache folder.
    Bundled(ScenarioKind),
}

/// A `--net` value resolved to a file SUMO can read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ResolvedNet {
    /// The `.net.xml` to use (the given path, or the bundled copy in the cache folder).
    pub path: PathBuf,
    pub origin: NetOrigin,
}

impl ResolvedNet {
    /// One line saying which net is used, for the CLI's messages.
    pub fn describe(&self) -> String {
        match &self.origin {
            NetOrigin::File => format!("{} (your file)", self.path.display()),
            NetOrigin::Bundled(kind) => format!(
                "{} (bundled; files in {})",
                kind.name(),
                self.path.parent().unwrap_or(Path::new(".")).display()
            ),
        }
    }
}

impl BundledNet {
    /// The bundled scenario a `--net` value names: `tollgate`, `tollgate.net.xml`, or any
    /// path whose file name is `tollgate.net.xml`.
    pub fn named(net: &str) -> Option<&'static BundledNet> {
        let file = Path::new(net).file_name()?.to_str()?;
        let stem = file.strip_suffix(".net.xml").unwrap_or(file);
        if stem == file && file != net {
            // `dir/tollgate` is a path, not a name: only `tollgate.net.xml` counts there.
            return None;
        }
        BUNDLED.iter().find(|b| b.kind.name() == stem)
    }

    /// The bundled net of a scenario kind (`None` for [`ScenarioKind::Generic`]).
    pub fn of(kind: ScenarioKind) -> Option<&'static BundledNet> {
        BUNDLED.iter().find(|b| b.kind == kind)
    }

    /// The scenario's agent count (its built-in spec).
    pub fn agents(&self) -> Option<usize> {
        ScenarioSpec::builtin(self.kind).and_then(|s| s.agents)
    }

    /// Writes the three files into the cache folder unless they are there already, and
    /// returns the path of the `.net.xml`. Safe to call from several processes and threads
    /// at once: each file is written to a private temporary name and renamed into place.
    pub fn materialise(&self) -> Result<PathBuf, NetLookupError> {
        self.materialise_in(&cache_dir())
    }

    /// [`BundledNet::materialise`] into `dir` instead of the cache folder.
    pub fn materialise_in(&self, dir: &Path) -> Result<PathBuf, NetLookupError> {
        let err = |path: &Path| {
            let path = path.to_path_buf();
            move |source| NetLookupError::Materialise { path, source }
        };
        std::fs::create_dir_all(dir).map_err(err(dir))?;
        for (name, content) in self.files {
            let path = dir.join(name);
            if std::fs::read(&path).is_ok_and(|c| c == content) {
                continue;
            }
            static COUNTER: AtomicU64 = AtomicU64::new(0);
            let tmp = dir.join(format!(
                ".{name}.tmp-{}-{}",
                std::process::id(),
                COUNTER.fetch_add(1, Ordering::Relaxed)
            ));
            let written = std::fs::File::create(&tmp)
                .and_then(|mut f| f.write_all(content).and_then(|_| f.sync_all()))
                .and_then(|_| std::fs::rename(&tmp, &path));
            if written.is_err() {
                let _ = std::fs::remove_file(&tmp);
            }
            written.map_err(err(&path))?;
        }
        Ok(dir.join(self.files[0].0))
    }
}

/// Where bundled nets are materialised: `$XDG_CACHE_HOME/traco-sumo/nets-<hash>`, else
/// `$HOME/.cache/traco-sumo/nets-<hash>`, else the same under the system's temp folder.
/// The hash covers every bundled file, so each build's nets have their own folder.
pub fn cache_dir() -> PathBuf {
    let absolute = |var: &str| {
        std::env::var_os(var)
            .map(PathBuf::from)
            .filter(|p| p.is_absolute())
    };
    let root = absolute("XDG_CACHE_HOME")
        .or_else(|| absolute("HOME").map(|h| h.join(".cache")))
        .unwrap_or_else(std::env::temp_dir);
    root.join("traco-sumo")
        .join(format!("nets-{:016x}", content_hash()))
}

/// FNV-1a over every bundled file's name and content.
fn content_hash() -> u64 {
    static HASH: OnceLock<u64> = OnceLock::new();
    *HASH.get_or_init(|| {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for net in &BUNDLED {
            for (name, content) in net.files {
                for &b in name.as_bytes().iter().chain([0u8].iter()).chain(content) {
                    h ^= u64::from(b);
                    h = h.wrapping_mul(0x0000_0100_0000_01b3);
                }
            }
        }
        h
    })
}

/// Resolves a `--net` value (see the module docs): the user's file when `net` exists as a
/// file, else the bundled scenario it names, materialised in the cache folder.
pub fn resolve_net(net: &Path) -> Result<ResolvedNet, NetLookupError> {
    if net.is_file() {
        return Ok(ResolvedNet {
            path: net.to_path_buf(),
            origin: NetOrigin::File,
        });
    }
    let given = net.to_string_lossy();
    let bundled = BundledNet::named(&given).ok_or_else(|| NetLookupError::NoSuchNet {
        given: given.into_owned(),
    })?;
    Ok(ResolvedNet {
        path: bundled.materialise()?,
        origin: NetOrigin::Bundled(bundled.kind),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_paths_select_the_bundled_scenario() {
        for (given, kind) in [
            ("tollgate", Some(ScenarioKind::Tollgate)),
            ("tollgate.net.xml", Some(ScenarioKind::Tollgate)),
            ("sumo_nets/tollgate.net.xml", Some(ScenarioKind::Tollgate)),
            ("/elsewhere/parking.net.xml", Some(ScenarioKind::Parking)),
            ("bottleneck", Some(ScenarioKind::Bottleneck)),
            ("intersection", Some(ScenarioKind::Intersection)),
            ("dir/tollgate", None),
            ("tollgat", None),
            ("tollgate.sumocfg", None),
            ("generic", None),
            ("", None),
        ] {
            assert_eq!(BundledNet::named(given).map(|b| b.kind), kind, "{given}");
        }
    }

    #[test]
    fn the_bundle_is_the_four_scenarios_in_order_and_names_match_the_error() {
        let kinds: Vec<_> = BUNDLED.iter().map(|b| b.kind).collect();
        assert_eq!(kinds, ScenarioKind::GENERATED);
        let names: Vec<_> = BUNDLED.iter().map(|b| b.kind.name()).collect();
        assert_eq!(names.join(", "), BUNDLED_NAMES);
        let err = NetLookupError::NoSuchNet {
            given: "tollgat".into(),
        };
        assert_eq!(
            err.to_string(),
            format!("tollgat: no such net; bundled: {BUNDLED_NAMES}")
        );
    }

    #[test]
    fn materialised_files_are_the_checked_in_ones_and_a_damaged_copy_is_rewritten() {
        let dir = tempfile::tempdir().unwrap();
        let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
        for net in &BUNDLED {
            let path = net.materialise_in(dir.path()).unwrap();
            assert_eq!(
                path,
                dir.path().join(format!("{}.net.xml", net.kind.name()))
            );
            for (name, content) in net.files {
                let on_disk = std::fs::read(manifest.join("sumo_nets").join(name)).unwrap();
                assert_eq!(std::fs::read(dir.path().join(name)).unwrap(), on_disk);
                assert_eq!(content, on_disk.as_slice(), "{name}");
            }
        }
        let toll = BundledNet::of(ScenarioKind::Tollgate).unwrap();
        let add = dir.path().join("tollgate.add.xml");
        std::fs::write(&add, b"<additional/>").unwrap();
        toll.materialise_in(dir.path()).unwrap();
        assert_eq!(std::fs::read(&add).unwrap(), toll.files[1].1);
        let leftovers: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().contains(".tmp-"))
            .collect();
        assert!(leftovers.is_empty(), "{leftovers:?}");
    }

    #[test]
    fn an_existing_file_wins_and_an_unwritable_cache_is_a_clear_error() {
        let dir = tempfile::tempdir().unwrap();
        let own = dir.path().join("tollgate.net.xml");
        std::fs::write(&own, b"<net/>").unwrap();
        let r = resolve_net(&own).unwrap();
        assert_eq!(
            (r.path.as_path(), &r.origin),
            (own.as_path(), &NetOrigin::File)
        );
        assert!(r.describe().contains("your file"), "{}", r.describe());

        let err = resolve_net(&dir.path().join("mine.net.xml")).unwrap_err();
        assert!(matches!(err, NetLookupError::NoSuchNet { .. }), "{err}");

        // A cache "folder" under a regular file cannot be created.
        let blocked = own.join("cache");
        let toll = BundledNet::of(ScenarioKind::Tollgate).unwrap();
        let err = toll.materialise_in(&blocked).unwrap_err();
        assert!(
            err.to_string().contains(&*blocked.to_string_lossy()),
            "{err}"
        );
    }

    #[test]
    fn agent_counts_are_copos() {
        let agents: Vec<_> = BUNDLED.iter().map(|b| b.agents()).collect();
        assert_eq!(agents, [Some(20), Some(40), Some(10), Some(30)]);
    }
}
