//! FCD traces (SUMO's floating car data, `--fcd-output`): a streaming reader
//! ([`parse`]), per-vehicle and total statistics ([`summary`]) and pictures
//! ([`plot`]: trajectories fading with age, and a time-space diagram of one road).
//!
//! Everything streams: memory holds one timestep, one accumulator per vehicle, a bounded
//! ring of recent points per vehicle for the trajectory picture, and a decimated point
//! set of one road for the time-space diagram.
//!
//! ```no_run
//! use traco_sumo::fcd::{FcdReader, SummaryBuilder};
//! let mut trace = FcdReader::open("out.fcd.xml".as_ref()).unwrap();
//! let mut summary = SummaryBuilder::default();
//! for step in &mut trace {
//!     summary.observe(&step.unwrap());
//! }
//! let s = summary.finish();
//! println!("{} vehicles, mean travel time {:.1} s", s.totals.vehicles, s.totals.mean_travel_time);
//! ```

pub mod error;
pub mod parse;
pub mod plot;
pub mod summary;

pub use error::{FcdError, Location};
pub use parse::{FcdHeader, FcdObject, FcdReader, ObjectKind, Timestep};
pub use summary::{FcdSummary, SummaryBuilder, SummaryOptions, Totals, VehicleSummary};
