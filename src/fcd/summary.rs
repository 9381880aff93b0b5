//! Per-vehicle and total statistics of a trace, computed while it streams past: one
//! accumulator per vehicle, nothing per timestep.
//!
//! Definitions (see also README, "FCD traces"):
//! - travel time: last time seen minus first time seen;
//! - distance: the odometer's last minus first value when both samples carry it, else the
//!   summed straight-line displacement between consecutive (x, y) samples;
//! - mean speed: the mean of the reported `speed` samples;
//! - stops: transitions into a stop, where a stop is a run of samples with speed below
//!   [`SummaryOptions::stop_speed`] lasting at least [`SummaryOptions::stop_duration`],
//!   measured from its first slow sample to the first sample at or above the threshold
//!   (or the vehicle's last sample).

use std::collections::BTreeMap;
use std::io::Write;

use serde::Serialize;

use super::parse::{FcdObject, ObjectKind, Timestep};

/// Thresholds of the statistics.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SummaryOptions {
    /// A sample below this speed (m/s) is "stopped".
    pub stop_speed: f64,
    /// A stop counts once it has lasted this long (s).
    pub stop_duration: f64,
}

impl Default for SummaryOptions {
    fn default() -> Self {
        SummaryOptions {
            stop_speed: 0.1,
            stop_duration: 1.0,
        }
    }
}

/// Where a vehicle's distance came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum DistanceSource {
    /// SUMO's `odometer` attribute.
    Odometer,
    /// Summed displacement between consecutive (x, y) samples.
    Positions,
}

/// The statistics of one vehicle (or person, or container).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VehicleSummary {
    pub id: String,
    pub kind: Option<ObjectKind>,
    pub vtype: Option<String>,
    pub first_seen: f64,
    pub last_seen: f64,
    /// `last_seen - first_seen`, seconds.
    pub travel_time: f64,
    /// Timesteps the vehicle appears in.
    pub observations: u64,
    /// Metres.
    pub distance: f64,
    pub distance_source: DistanceSource,
    /// m/s; `None` when the trace has no `speed` attribute.
    pub mean_speed: Option<f64>,
    pub stops: u32,
}

/// Totals over the trace.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct Totals {
    /// `<vehicle>` ids seen.
    pub vehicles: usize,
    /// `<person>` and `<container>` ids seen.
    pub persons_and_containers: usize,
    pub timesteps: u64,
    pub first_time: Option<f64>,
    pub last_time: Option<f64>,
    /// Vehicle records over all timesteps.
    pub observations: u64,
    /// Metres, vehicles only.
    pub total_distance: f64,
    /// Seconds, vehicles only; 0 without vehicles.
    pub mean_travel_time: f64,
    /// Mean of the vehicles' mean speeds, m/s.
    pub mean_speed: Option<f64>,
    pub total_stops: u64,
}

/// The summary of a trace.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FcdSummary {
    pub options: SummaryOptions,
    pub totals: Totals,
    /// Sorted by id.
    pub vehicles: Vec<VehicleSummary>,
    /// Vehicle records per edge (from `edge` or the lane id).
    pub edge_observations: BTreeMap<String, u64>,
    /// Set when the trace was cut short: the summary covers the complete timesteps only.
    pub warning: Option<String>,
}

impl FcdSummary {
    /// The road edge (not a junction-internal one, unless there is no other) with the
    /// most vehicle records.
    pub fn busiest_edge(&self) -> Option<&str> {
        let best = |internal: bool| {
            self.edge_observations
                .iter()
                .filter(|(e, _)| e.starts_with(':') == internal)
                .max_by(|a, b| a.1.cmp(b.1).then_with(|| b.0.cmp(a.0)))
                .map(|(e, _)| e.as_str())
        };
        best(false).or_else(|| best(true))
    }

    /// Writes the per-vehicle table as CSV (RFC 4180 quoting, a header row).
    pub fn write_csv(&self, out: &mut impl Write) -> std::io::Result<()> {
        writeln!(
            out,
            "id,kind,type,first_seen,last_seen,travel_time,observations,distance,distance_source,mean_speed,stops"
        )?;
        for v in &self.vehicles {
            writeln!(
                out,
                "{},{},{},{},{},{},{},{:.3},{},{},{}",
                csv_field(&v.id),
                v.kind.map(|k| k.tag()).unwrap_or(""),
                csv_field(v.vtype.as_deref().unwrap_or("")),
                v.first_seen,
                v.last_seen,
                round(v.travel_time),
                v.observations,
                v.distance,
                match v.distance_source {
                    DistanceSource::Odometer => "odometer",
                    DistanceSource::Positions => "positions",
                },
                v.mean_speed.map(|s| format!("{s:.3}")).unwrap_or_default(),
                v.stops
            )?;
        }
        Ok(())
    }

    /// Writes the whole summary as pretty JSON.
    pub fn write_json(&self, out: &mut impl Write) -> std::io::Result<()> {
        serde_json::to_writer_pretty(&mut *out, self)?;
        writeln!(out)
    }

    /// A human-readable table: totals, then up to `rows` vehicles (0 = all).
    pub fn table(&self, rows: usize) -> String {
        use std::fmt::Write as _;
        let t = &self.totals;
        let mut s = String::new();
        let span = match (t.first_time, t.last_time) {
            (Some(a), Some(b)) => format!("t = {a} .. {b} s"),
            _ => "no timesteps".into(),
        };
        let _ = writeln!(
            s,
            "{} vehicles, {} timesteps ({span}), {} vehicle records",
            t.vehicles, t.timesteps, t.observations
        );
        if t.persons_and_containers > 0 {
            let _ = writeln!(s, "{} persons/containers", t.persons_and_containers);
        }
        let _ = writeln!(
            s,
            "total distance {:.1} m, mean travel time {:.2} s, mean speed {}, {} stops",
            t.total_distance,
            t.mean_travel_time,
            t.mean_speed
                .map(|v| format!("{v:.2} m/s"))
                .unwrap_or_else(|| "n/a".into()),
            t.total_stops
        );
        let _ = writeln!(
            s,
            "\n{:<24} {:>9} {:>9} {:>9} {:>6} {:>10} {:>9} {:>5}",
            "id", "first [s]", "last [s]", "time [s]", "steps", "dist [m]", "v [m/s]", "stops"
        );
        let shown = if rows == 0 { self.vehicles.len() } else { rows };
        for v in self.vehicles.iter().take(shown) {
            let _ = writeln!(
                s,
                "{:<24} {:>9.2} {:>9.2} {:>9.2} {:>6} {:>10.1} {:>9} {:>5}",
                v.id,
                v.first_seen,
                v.last_seen,
                v.travel_time,
                v.observations,
                v.distance,
                v.mean_speed
                    .map(|x| format!("{x:.2}"))
                    .unwrap_or_else(|| "-".into()),
                v.stops
            );
        }
        if self.vehicles.len() > shown {
            let _ = writeln!(
                s,
                "... and {} more (all in the CSV)",
                self.vehicles.len() - shown
            );
        }
        s
    }
}

/// Rounds away float noise from time differences (SUMO writes times with 2 decimals).
fn round(x: f64) -> f64 {
    (x * 1e6).round() / 1e6
}

fn csv_field(s: &str) -> std::borrow::Cow<'_, str> {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\"")).into()
    } else {
        s.into()
    }
}

/// The running state of one vehicle.
#[derive(Debug, Clone)]
struct Accumulator {
    kind: Option<ObjectKind>,
    vtype: Option<String>,
    first_seen: f64,
    last_seen: f64,
    observations: u64,
    first_odometer: Option<f64>,
    last_odometer: Option<f64>,
    /// Whether the latest sample had an odometer (the distance needs it at both ends).
    odometer_at_end: bool,
    last_xy: Option<(f64, f64)>,
    xy_distance: f64,
    speed_sum: f64,
    speed_samples: u64,
    stops: u32,
    /// Since when the vehicle has been below the stop speed, and whether that run has
    /// been counted already.
    slow_since: Option<f64>,
    slow_counted: bool,
}

/// Feeds timesteps in, hands back an [`FcdSummary`].
#[derive(Debug, Clone, Default)]
pub struct SummaryBuilder {
    options: SummaryOptions,
    vehicles: BTreeMap<String, Accumulator>,
    edge_observations: BTreeMap<String, u64>,
    timesteps: u64,
    first_time: Option<f64>,
    last_time: Option<f64>,
    warning: Option<String>,
}

impl SummaryBuilder {
    pub fn new(options: SummaryOptions) -> Self {
        SummaryBuilder {
            options,
            ..SummaryBuilder::default()
        }
    }

    /// Adds one timestep.
    pub fn observe(&mut self, step: &Timestep) {
        self.timesteps += 1;
        self.first_time.get_or_insert(step.time);
        self.last_time = Some(step.time);
        for o in &step.objects {
            if o.is_vehicle() {
                if let Some(edge) = o.edge_id() {
                    match self.edge_observations.get_mut(edge) {
                        Some(n) => *n += 1,
                        None => {
                            self.edge_observations.insert(edge.to_owned(), 1);
                        }
                    }
                }
            }
            let options = self.options;
            match self.vehicles.get_mut(&o.id) {
                Some(acc) => acc.add(step.time, o, &options),
                None => {
                    let mut acc = Accumulator::new(step.time, o);
                    acc.add(step.time, o, &options);
                    self.vehicles.insert(o.id.clone(), acc);
                }
            }
        }
    }

    /// Notes that the trace was cut short (the summary then says so).
    pub fn set_warning(&mut self, warning: impl Into<String>) {
        self.warning = Some(warning.into());
    }

    /// The finished summary.
    pub fn finish(self) -> FcdSummary {
        let options = self.options;
        let vehicles: Vec<VehicleSummary> = self
            .vehicles
            .into_iter()
            .map(|(id, acc)| acc.finish(id, &options))
            .collect();
        let cars: Vec<&VehicleSummary> = vehicles
            .iter()
            .filter(|v| v.kind == Some(ObjectKind::Vehicle))
            .collect();
        let speeds: Vec<f64> = cars.iter().filter_map(|v| v.mean_speed).collect();
        let totals = Totals {
            vehicles: cars.len(),
            persons_and_containers: vehicles.len() - cars.len(),
            timesteps: self.timesteps,
            first_time: self.first_time,
            last_time: self.last_time,
            observations: cars.iter().map(|v| v.observations).sum(),
            total_distance: cars.iter().map(|v| v.distance).sum(),
            mean_travel_time: if cars.is_empty() {
                0.0
            } else {
                round(cars.iter().map(|v| v.travel_time).sum::<f64>() / cars.len() as f64)
            },
            mean_speed: (!speeds.is_empty())
                .then(|| speeds.iter().sum::<f64>() / speeds.len() as f64),
            total_stops: cars.iter().map(|v| v.stops as u64).sum(),
        };
        FcdSummary {
            options,
            totals,
            vehicles,
            edge_observations: self.edge_observations,
            warning: self.warning,
        }
    }
}

impl Accumulator {
    fn new(time: f64, o: &FcdObject) -> Self {
        Accumulator {
            kind: o.kind,
            vtype: o.vtype.clone(),
            first_seen: time,
            last_seen: time,
            observations: 0,
            first_odometer: None,
            last_odometer: None,
            odometer_at_end: false,
            last_xy: None,
            xy_distance: 0.0,
            speed_sum: 0.0,
            speed_samples: 0,
            stops: 0,
            slow_since: None,
            slow_counted: false,
        }
    }

    fn add(&mut self, time: f64, o: &FcdObject, options: &SummaryOptions) {
        self.observations += 1;
        self.first_seen = self.first_seen.min(time);
        self.last_seen = self.last_seen.max(time);
        if self.vtype.is_none() {
            self.vtype = o.vtype.clone();
        }
        if self.observations == 1 {
            self.first_odometer = o.odometer;
        }
        self.odometer_at_end = o.odometer.is_some();
        if o.odometer.is_some() {
            self.last_odometer = o.odometer;
        }
        if let (Some(x), Some(y)) = (o.x, o.y) {
            if let Some((px, py)) = self.last_xy {
                self.xy_distance += (x - px).hypot(y - py);
            }
            self.last_xy = Some((x, y));
        }
        if let Some(v) = o.speed {
            self.speed_sum += v;
            self.speed_samples += 1;
            // A small slack so 10 samples 0.1 s apart make the 1 s despite float noise.
            let long_enough = |since: f64| {
                time - since >= options.stop_duration - 1e-9 * options.stop_duration.max(1.0)
            };
            if v < options.stop_speed {
                let since = *self.slow_since.get_or_insert(time);
                if !self.slow_counted && long_enough(since) {
                    self.stops += 1;
                    self.slow_counted = true;
                }
            } else {
                if let Some(since) = self.slow_since.take() {
                    if !self.slow_counted && long_enough(since) {
                        self.stops += 1;
                    }
                }
                self.slow_counted = false;
            }
        }
    }

    fn finish(self, id: String, _options: &SummaryOptions) -> VehicleSummary {
        let (distance, distance_source) = match (self.first_odometer, self.last_odometer) {
            (Some(a), Some(b)) if self.odometer_at_end => (b - a, DistanceSource::Odometer),
            _ => (self.xy_distance, DistanceSource::Positions),
        };
        VehicleSummary {
            id,
            kind: self.kind,
            vtype: self.vtype,
            first_seen: self.first_seen,
            last_seen: self.last_seen,
            travel_time: round(self.last_seen - self.first_seen),
            observations: self.observations,
            distance,
            distance_source,
            mean_speed: (self.speed_samples > 0)
                .then(|| self.speed_sum / self.speed_samples as f64),
            stops: self.stops,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn car(id: &str, x: f64, speed: f64, odometer: Option<f64>) -> FcdObject {
        FcdObject {
            kind: Some(ObjectKind::Vehicle),
            id: id.into(),
            x: Some(x),
            y: Some(0.0),
            speed: Some(speed),
            odometer,
            lane: Some("a_0".into()),
            ..FcdObject::default()
        }
    }

    fn run(samples: &[(f64, Vec<FcdObject>)]) -> FcdSummary {
        let mut b = SummaryBuilder::default();
        for (t, objects) in samples {
            b.observe(&Timestep {
                time: *t,
                objects: objects.clone(),
            });
        }
        b.finish()
    }

    #[test]
    fn stops_need_a_full_second_below_the_threshold() {
        // Speeds at 0.1 s: slow 0.0..0.8 (0.9 s, not a stop), fast, then slow 1.0..2.0
        // (counted once), fast, then slow until the end for 1.0 s (counted).
        let speed = |i: u32| match i {
            0..=8 => 0.0,
            9 => 5.0,
            10..=20 => 0.05,
            21 => 5.0,
            _ => 0.0,
        };
        let samples: Vec<_> = (0..=32)
            .map(|i| {
                let t = i as f64 * 0.1;
                (t, vec![car("a", t, speed(i), None)])
            })
            .collect();
        let s = run(&samples);
        assert_eq!(s.vehicles[0].stops, 2);
        assert_eq!(s.totals.total_stops, 2);
    }

    #[test]
    fn travel_time_distance_and_speed() {
        let s = run(&[
            (1.0, vec![car("a", 0.0, 2.0, Some(10.0))]),
            (
                2.0,
                vec![car("a", 3.0, 4.0, Some(14.0)), car("b", 0.0, 1.0, None)],
            ),
            (3.5, vec![car("b", 3.0, 3.0, None)]),
            (4.5, vec![car("b", 3.0, 5.0, None)]),
        ]);
        let a = &s.vehicles[0];
        assert_eq!((a.first_seen, a.last_seen, a.travel_time), (1.0, 2.0, 1.0));
        assert_eq!(a.distance, 4.0);
        assert_eq!(a.distance_source, DistanceSource::Odometer);
        assert_eq!(a.mean_speed, Some(3.0));
        let b = &s.vehicles[1];
        assert_eq!((b.travel_time, b.observations), (2.5, 3));
        assert_eq!(
            (b.distance, b.distance_source),
            (3.0, DistanceSource::Positions)
        );
        assert_eq!(s.totals.vehicles, 2);
        assert_eq!(s.totals.timesteps, 4);
        assert_eq!(s.totals.total_distance, 7.0);
        assert_eq!(s.totals.mean_travel_time, 1.75);
        assert_eq!(s.busiest_edge(), Some("a"));
    }

    #[test]
    fn csv_quotes_awkward_ids() {
        let s = run(&[(0.0, vec![car("x,\"y\"", 0.0, 1.0, None)])]);
        let mut out = Vec::new();
        s.write_csv(&mut out).unwrap();
        let text = String::from_utf8(out).unwrap();
        assert!(
            text.lines()
                .nth(1)
                .unwrap()
                .starts_with("\"x,\"\"y\"\"\",vehicle,"),
            "{text}"
        );
    }

    #[test]
    fn busiest_edge_prefers_roads_over_junction_internals() {
        let mut s = run(&[]);
        s.edge_observations.insert(":c_0".into(), 50);
        s.edge_observations.insert("r".into(), 5);
        assert_eq!(s.busiest_edge(), Some("r"));
    }
}
