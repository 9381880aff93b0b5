//! Published numbers printed beside ours (`../shared/reference/SCENARIOS.md`, the TraCo
//! paper). None of them is an evaluation protocol like ours: say what kind each is.

use crate::scenario::ScenarioKind;

/// A published number for one scenario and algorithm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reference {
    pub success: f64,
    pub success_std: Option<f64>,
    pub safety: Option<f64>,
    pub efficiency: Option<f64>,
    /// Where it comes from and what kind of number it is.
    pub source: &'static str,
}

const METADRIVE: &str =
    "MetaDrive 0.2.5 benchmark: max training success per seed over 1 M steps, mean of 8 seeds";
const TRACO_TABLE1: &str = "TraCo paper Table 1 (TraCo/1): mean ± std over 8 seeds";

/// The reference of `algorithm` (`ippo`, `mfpo`, `copo`, `traco`) on a scenario.
pub fn reference(kind: ScenarioKind, algorithm: &str) -> Option<Reference> {
    use ScenarioKind::*;
    // (bottleneck, tollgate, intersection, parking) in % (SCENARIOS.md).
    let metadrive = |v: [f64; 4]| {
        let i = match kind {
            Bottleneck => 0,
            Tollgate => 1,
            Intersection => 2,
            Parking => 3,
            Generic => return None,
        };
        Some(Reference {
            success: v[i] / 100.0,
            success_std: None,
            safety: None,
            efficiency: None,
            source: METADRIVE,
        })
    };
    match algorithm {
        "ippo" => metadrive([24.0, 4.4, 71.9, 17.0]),
        "mfpo" => metadrive([14.6, 14.9, 70.8, 20.7]),
        "copo" => metadrive([47.4, 27.2, 79.5, 19.5]),
        "traco" => interval_reference(kind, 1),
        _ => None,
    }
}

/// TraCo paper Table 1 for an order interval k in {1, 2, 4, 6, 8}: success ± std,
/// efficiency, safety.
pub fn interval_reference(kind: ScenarioKind, k: usize) -> Option<Reference> {
    use ScenarioKind::*;
    /// (success, std, efficiency, safety)
    type Entry = (f64, f64, f64, f64);
    // Rows k = 1, 2, 4, 6, 8; columns bottleneck, tollgate, parking lot, intersection.
    const TABLE: [(usize, [Entry; 4]); 5] = [
        (
            1,
            [
                (0.36, 0.13, 0.26, 0.36),
                (0.36, 0.19, 0.22, 0.38),
                (0.27, 0.04, 0.21, 0.27),
                (0.73, 0.05, 0.51, 0.73),
            ],
        ),
        (
            2,
            [
                (0.37, 0.09, 0.27, 0.37),
                (0.32, 0.15, 0.18, 0.34),
                (0.15, 0.07, 0.11, 0.16),
                (0.72, 0.01, 0.51, 0.72),
            ],
        ),
        (
            4,
            [
                (0.38, 0.07, 0.28, 0.38),
                (0.17, 0.16, 0.09, 0.20),
                (0.14, 0.06, 0.11, 0.15),
                (0.72, 0.03, 0.51, 0.72),
            ],
        ),
        (
            6,
            [
                (0.42, 0.09, 0.30, 0.42),
                (0.25, 0.19, 0.14, 0.28),
                (0.17, 0.04, 0.13, 0.17),
                (0.73, 0.04, 0.51, 0.73),
            ],
        ),
        (
            8,
            [
                (0.34, 0.12, 0.25, 0.34),
                (0.29, 0.18, 0.16, 0.31),
                (0.21, 0.04, 0.16, 0.21),
                (0.74, 0.02, 0.53, 0.74),
            ],
        ),
    ];
    let col = match kind {
        Bottleneck => 0,
        Tollgate => 1,
        Parking => 2,
        Intersection => 3,
        Generic => return None,
    };
    let (_, row) = TABLE.iter().find(|(kk, _)| *kk == k)?;
    let (success, std, efficiency, safety) = row[col];
    Some(Reference {
        success,
        success_std: Some(std),
        safety: Some(safety),
        efficiency: Some(efficiency),
        source: TRACO_TABLE1,
    })
}

/// The scripted fixed-speed baseline measured on our SUMO scenarios (SCENARIOS.md):
/// success, as text (a range over speeds).
pub fn cruise_reference(kind: ScenarioKind) -> Option<&'static str> {
    Some(match kind {
        ScenarioKind::Intersection => "0.12-0.17 (cruise 3-8 m/s, 3 episodes; SCENARIOS.md)",
        ScenarioKind::Tollgate => "0.14 (cruise 2.5 m/s, 3 episodes; SCENARIOS.md)",
        ScenarioKind::Bottleneck => "0.08 (cruise 4 m/s, 3 episodes; SCENARIOS.md)",
        ScenarioKind::Parking => "0.10 (cruise 3 m/s, 3 episodes; SCENARIOS.md)",
        ScenarioKind::Generic => return None,
    })
}

/// One cell of the report's reference column.
pub fn reference_text(kind: Option<ScenarioKind>, algorithm: &str) -> String {
    let Some(kind) = kind else {
        return "-".into();
    };
    if algorithm.starts_with("cruise") {
        return cruise_reference(kind).unwrap_or("-").to_string();
    }
    match reference(kind, algorithm) {
        None => "-".into(),
        Some(r) => {
            let mut s = format!("{:.3}", r.success);
            if let Some(sd) = r.success_std {
                s = format!("{:.2} ± {sd:.2}", r.success);
            }
            if let (Some(sa), Some(ef)) = (r.safety, r.efficiency) {
                s.push_str(&format!(" (safety {sa:.2}, efficiency {ef:.2})"));
            }
            let short = if r.source == METADRIVE {
                "MetaDrive training max [1]"
            } else {
                "paper Table 1 [2]"
            };
            format!("{s}, {short}")
        }
    }
}

/// The footnotes the reference column points to.
pub const FOOTNOTES: &str = "[1] MetaDrive 0.2.5 benchmark (CoPO's published results): the \
maximum training success rate per seed over a 1 M-step run, averaged over 8 seeds; a training \
number, compare it with the `training max` column, not with an evaluation.\n\
[2] TraCo paper, Table 1 (orders re-issued every step): success rate mean ± std over 8 seeds, \
efficiency and safety; after 1 M steps on MetaDrive.\n";
