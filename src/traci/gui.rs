//! The GUI domain (only `sumo-gui` implements it; `sumo` answers with an error status).

use super::batch::{Batch, Handle};
use super::codec::Position2D;
use super::codec::WireWrite;
use super::constants::{gui_var as var, Domain};
use super::variable::{single_calls, Var};

const D: Domain = Domain::Gui;

/// The id of sumo-gui's main view.
pub const DEFAULT_VIEW: &str = "View #0";
/// Zoom of a view, percent.
pub const ZOOM: Var<f64> = Var::new(D, var::ZOOM);
/// Centre of a view, network coordinates (follows a tracked vehicle).
pub const OFFSET: Var<Position2D> = Var::new(D, var::OFFSET);
/// The vehicle a view follows ("" if none).
pub const TRACKED_VEHICLE: Var<String> = Var::new(D, var::TRACK_VEHICLE);

/// Batch methods of the GUI domain.
impl Batch {
    /// Makes `view` follow vehicle `vehicle` ("" stops tracking).
    pub fn gui_track_vehicle(&mut self, view: &str, vehicle: &str) -> Handle<()> {
        self.set(D, var::TRACK_VEHICLE, view, |b| b.put_typed_str(vehicle))
    }
    /// Sets the zoom of `view`, percent.
    pub fn gui_set_zoom(&mut self, view: &str, zoom: f64) -> Handle<()> {
        self.set(D, var::ZOOM, view, |b| b.put_typed_f64(zoom))
    }
    /// Zoom of `view`, percent.
    pub fn gui_zoom(&mut self, view: &str) -> Handle<f64> {
        self.get(ZOOM, view)
    }
    /// Centre of `view`.
    pub fn gui_offset(&mut self, view: &str) -> Handle<Position2D> {
        self.get(OFFSET, view)
    }
    /// The vehicle `view` follows ("" if none).
    pub fn gui_tracked_vehicle(&mut self, view: &str) -> Handle<String> {
        self.get(TRACKED_VEHICLE, view)
    }
    /// Saves a screenshot of `view` to `file` (PNG by its extension) when sumo-gui next
    /// draws the view, i.e. during the next simulation step, not at once. `width`/`height`
    /// -1 mean the view's size; other values render off-screen at that size.
    pub fn gui_screenshot(
        &mut self,
        view: &str,
        file: &str,
        width: i32,
        height: i32,
    ) -> Handle<()> {
        self.set(D, var::SCREENSHOT, view, |b| {
            b.put_compound(3);
            b.put_typed_str(file);
            b.put_typed_i32(width);
            b.put_typed_i32(height);
        })
    }
}

single_calls! {
    /// Makes a view follow a vehicle.
    fn gui_track_vehicle(view: &str, vehicle: &str) -> ();
    /// Sets the zoom of a view.
    fn gui_set_zoom(view: &str, zoom: f64) -> ();
    /// Zoom of a view.
    fn gui_zoom(view: &str) -> f64;
    /// Centre of a view.
    fn gui_offset(view: &str) -> Position2D;
    /// The vehicle a view follows.
    fn gui_tracked_vehicle(view: &str) -> String;
    /// Saves a screenshot (written during the next simulation step).
    fn gui_screenshot(view: &str, file: &str, width: i32, height: i32) -> ();
}
