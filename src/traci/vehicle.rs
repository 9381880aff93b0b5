//! The vehicle domain: typed variables, setters and the single-call client methods.

use super::batch::{Batch, Handle};
use super::codec::{Color, Position2D, Position3D, WireWrite};
use super::constants::{vehicle_set as set, vehicle_var as var, Domain, INVALID_DOUBLE};
use super::variable::{single_calls, Var};

const D: Domain = Domain::Vehicle;

/// Ids of the vehicles in the network.
pub const ID_LIST: Var<Vec<String>> = Var::new(D, var::ID_LIST);
/// Number of vehicles in the network.
pub const ID_COUNT: Var<i32> = Var::new(D, var::ID_COUNT);
/// Position of the front-bumper centre, m.
pub const POSITION: Var<Position2D> = Var::new(D, var::POSITION);
/// 3D position of the front-bumper centre, m.
pub const POSITION3D: Var<Position3D> = Var::new(D, var::POSITION3D);
/// Speed, m/s.
pub const SPEED: Var<f64> = Var::new(D, var::SPEED);
/// Lateral speed, m/s.
pub const LATERAL_SPEED: Var<f64> = Var::new(D, var::LATERAL_SPEED);
/// Heading in navigational degrees (0 = north, clockwise).
pub const ANGLE: Var<f64> = Var::new(D, var::ANGLE);
/// Edge id ("" while not on the road).
pub const ROAD_ID: Var<String> = Var::new(D, var::ROAD_ID);
/// Lane id.
pub const LANE_ID: Var<String> = Var::new(D, var::LANE_ID);
/// Lane index (0 = rightmost).
pub const LANE_INDEX: Var<i32> = Var::new(D, var::LANE_INDEX);
/// Front-bumper distance from the lane start, m.
pub const LANE_POSITION: Var<f64> = Var::new(D, var::LANE_POSITION);
/// Offset from the lane centre, m (+ = left).
pub const LATERAL_LANE_POSITION: Var<f64> = Var::new(D, var::LATERAL_LANE_POSITION);
/// Route id.
pub const ROUTE_ID: Var<String> = Var::new(D, var::ROUTE_ID);
/// Edges of the route.
pub const ROUTE_EDGES: Var<Vec<String>> = Var::new(D, var::ROUTE_EDGES);
/// Acceleration in the last step, m/s².
pub const ACCELERATION: Var<f64> = Var::new(D, var::ACCELERATION);
/// Length, m.
pub const LENGTH: Var<f64> = Var::new(D, var::LENGTH);
/// Width, m.
pub const WIDTH: Var<f64> = Var::new(D, var::WIDTH);
/// Maximum speed, m/s.
pub const MAX_SPEED: Var<f64> = Var::new(D, var::MAX_SPEED);
/// Speed mode bitset (31 = default, 32 = all checks off).
pub const SPEED_MODE: Var<i32> = Var::new(D, var::SPEED_MODE);
/// Lane change mode bitset (1621 = default, 0 = no own lane changes).
pub const LANE_CHANGE_MODE: Var<i32> = Var::new(D, var::LANE_CHANGE_MODE);
/// Colour.
pub const COLOR: Var<Color> = Var::new(D, var::COLOR);
/// Vehicle type id.
pub const TYPE_ID: Var<String> = Var::new(D, var::TYPE_ID);
/// Signals bitset.
pub const SIGNALS: Var<i32> = Var::new(D, var::SIGNALS);

/// Why a vehicle is removed ([`Batch::vehicle_remove`]).
#[repr(i8)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RemoveReason {
    Teleport = 0,
    Parking = 1,
    Arrived = 2,
    Vaporized = 3,
    TeleportArrived = 4,
}

/// Every parameter of vehicle add (ADD_FULL, 0x85). Strings are SUMO's attribute values
/// (e.g. `depart_lane: "best"`, `depart_pos: "random_free"`).
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleSpec {
    pub route_id: String,
    pub type_id: String,
    pub depart: String,
    pub depart_lane: String,
    pub depart_pos: String,
    pub depart_speed: String,
    pub arrival_lane: String,
    pub arrival_pos: String,
    pub arrival_speed: String,
    pub from_taz: String,
    pub to_taz: String,
    pub line: String,
    pub person_capacity: i32,
    pub person_number: i32,
}

impl VehicleSpec {
    /// SUMO's defaults (as in its Python client) on route `route_id` ("" = any one edge).
    pub fn on_route(route_id: &str) -> Self {
        VehicleSpec {
            route_id: route_id.into(),
            type_id: "DEFAULT_VEHTYPE".into(),
            depart: "now".into(),
            depart_lane: "first".into(),
            depart_pos: "base".into(),
            depart_speed: "0".into(),
            arrival_lane: "current".into(),
            arrival_pos: "max".into(),
            arrival_speed: "current".into(),
            from_taz: String::new(),
            to_taz: String::new(),
            line: String::new(),
            person_capacity: 0,
            person_number: 0,
        }
    }
}

/// Parameters of moveToXY.
#[derive(Debug, Clone, PartialEq)]
pub struct MoveToXY {
    /// Edge hint ("" = any).
    pub edge_id: String,
    /// Lane hint (-1 = any).
    pub lane_index: i32,
    pub x: f64,
    pub y: f64,
    /// Heading in navigational degrees; [`INVALID_DOUBLE`] keeps the lane's angle.
    pub angle: f64,
    /// keepRoute bits: 1 = stay on the route, 2 = exact position (may leave the road),
    /// 4 = ignore lane permissions.
    pub keep_route: i8,
}

impl MoveToXY {
    /// Moves to (x, y) with the given keepRoute bits and the lane's angle.
    pub fn to(x: f64, y: f64, keep_route: i8) -> Self {
        MoveToXY {
            edge_id: String::new(),
            lane_index: -1,
            x,
            y,
            angle: INVALID_DOUBLE,
            keep_route,
        }
    }
}

/// Batch methods of the vehicle domain.
impl Batch {
    /// Position (front-bumper centre).
    pub fn vehicle_position(&mut self, id: &str) -> Handle<Position2D> {
        self.get(POSITION, id)
    }
    /// Speed, m/s.
    pub fn vehicle_speed(&mut self, id: &str) -> Handle<f64> {
        self.get(SPEED, id)
    }
    /// Heading, navigational degrees.
    pub fn vehicle_angle(&mut self, id: &str) -> Handle<f64> {
        self.get(ANGLE, id)
    }
    /// Lane id.
    pub fn vehicle_lane_id(&mut self, id: &str) -> Handle<String> {
        self.get(LANE_ID, id)
    }
    /// Lane index.
    pub fn vehicle_lane_index(&mut self, id: &str) -> Handle<i32> {
        self.get(LANE_INDEX, id)
    }
    /// Position along the lane, m.
    pub fn vehicle_lane_position(&mut self, id: &str) -> Handle<f64> {
        self.get(LANE_POSITION, id)
    }
    /// Offset from the lane centre, m.
    pub fn vehicle_lateral_lane_position(&mut self, id: &str) -> Handle<f64> {
        self.get(LATERAL_LANE_POSITION, id)
    }
    /// Edge id.
    pub fn vehicle_road_id(&mut self, id: &str) -> Handle<String> {
        self.get(ROAD_ID, id)
    }
    /// Route id.
    pub fn vehicle_route_id(&mut self, id: &str) -> Handle<String> {
        self.get(ROUTE_ID, id)
    }
    /// Route edges.
    pub fn vehicle_route_edges(&mut self, id: &str) -> Handle<Vec<String>> {
        self.get(ROUTE_EDGES, id)
    }
    /// Acceleration of the last step, m/s².
    pub fn vehicle_acceleration(&mut self, id: &str) -> Handle<f64> {
        self.get(ACCELERATION, id)
    }
    /// Length, m.
    pub fn vehicle_length(&mut self, id: &str) -> Handle<f64> {
        self.get(LENGTH, id)
    }
    /// Width, m.
    pub fn vehicle_width(&mut self, id: &str) -> Handle<f64> {
        self.get(WIDTH, id)
    }
    /// Ids of all vehicles in the network.
    pub fn vehicle_ids(&mut self) -> Handle<Vec<String>> {
        self.get(ID_LIST, "")
    }

    /// Adds vehicle `id` (inserted at the next step, or later if blocked).
    pub fn vehicle_add(&mut self, id: &str, spec: &VehicleSpec) -> Handle<()> {
        self.set(D, set::ADD_FULL, id, |b| {
            b.put_compound(14);
            for s in [
                &spec.route_id,
                &spec.type_id,
                &spec.depart,
                &spec.depart_lane,
                &spec.depart_pos,
                &spec.depart_speed,
                &spec.arrival_lane,
                &spec.arrival_pos,
                &spec.arrival_speed,
                &spec.from_taz,
                &spec.to_taz,
                &spec.line,
            ] {
                b.put_typed_str(s);
            }
            b.put_typed_i32(spec.person_capacity);
            b.put_typed_i32(spec.person_number);
        })
    }
    /// Removes a vehicle.
    pub fn vehicle_remove(&mut self, id: &str, reason: RemoveReason) -> Handle<()> {
        self.set(D, set::REMOVE, id, |b| b.put_typed_i8(reason as i8))
    }
    /// Accelerates at `accel` m/s² for `duration` s (SUMO spreads it over duration + dt).
    pub fn vehicle_set_acceleration(&mut self, id: &str, accel: f64, duration: f64) -> Handle<()> {
        self.set(D, set::ACCELERATION, id, |b| {
            b.put_compound(2);
            b.put_typed_f64(accel);
            b.put_typed_f64(duration);
        })
    }
    /// Holds the speed at `speed` m/s until -1 gives control back to SUMO.
    pub fn vehicle_set_speed(&mut self, id: &str, speed: f64) -> Handle<()> {
        self.set(D, set::SPEED, id, |b| b.put_typed_f64(speed))
    }
    /// Changes the speed to `speed` linearly over `duration` s.
    pub fn vehicle_slow_down(&mut self, id: &str, speed: f64, duration: f64) -> Handle<()> {
        self.set(D, set::SLOW_DOWN, id, |b| {
            b.put_compound(2);
            b.put_typed_f64(speed);
            b.put_typed_f64(duration);
        })
    }
    /// Moves `lateral` metres sideways (+ = left), gradually (sub-lane model).
    pub fn vehicle_change_sublane(&mut self, id: &str, lateral: f64) -> Handle<()> {
        self.set(D, set::CHANGE_SUBLANE, id, |b| b.put_typed_f64(lateral))
    }
    /// Places the vehicle at (x, y).
    pub fn vehicle_move_to_xy(&mut self, id: &str, m: &MoveToXY) -> Handle<()> {
        self.set(D, set::MOVE_TO_XY, id, |b| {
            b.put_compound(6);
            b.put_typed_str(&m.edge_id);
            b.put_typed_i32(m.lane_index);
            b.put_typed_f64(m.x);
            b.put_typed_f64(m.y);
            b.put_typed_f64(m.angle);
            b.put_typed_i8(m.keep_route);
        })
    }
    /// Sets the speed mode bitset.
    pub fn vehicle_set_speed_mode(&mut self, id: &str, mode: i32) -> Handle<()> {
        self.set(D, set::SPEED_MODE, id, |b| b.put_typed_i32(mode))
    }
    /// Sets the lane change mode bitset.
    pub fn vehicle_set_lane_change_mode(&mut self, id: &str, mode: i32) -> Handle<()> {
        self.set(D, set::LANE_CHANGE_MODE, id, |b| b.put_typed_i32(mode))
    }
    /// Sets the colour.
    pub fn vehicle_set_color(&mut self, id: &str, color: Color) -> Handle<()> {
        self.set(D, set::COLOR, id, |b| b.put_typed_color(color))
    }
    /// Replaces the route by `edges` (the first must be the current edge).
    pub fn vehicle_set_route<S: AsRef<str>>(&mut self, id: &str, edges: &[S]) -> Handle<()> {
        self.set(D, set::ROUTE, id, |b| b.put_typed_string_list(edges))
    }
    /// Replaces the route by the known route `route_id`.
    pub fn vehicle_set_route_id(&mut self, id: &str, route_id: &str) -> Handle<()> {
        self.set(D, set::ROUTE_ID, id, |b| b.put_typed_str(route_id))
    }
    /// Sets the maximum speed, m/s.
    pub fn vehicle_set_max_speed(&mut self, id: &str, speed: f64) -> Handle<()> {
        self.set(D, set::MAX_SPEED, id, |b| b.put_typed_f64(speed))
    }
}

single_calls! {
    /// Position (front-bumper centre).
    fn vehicle_position(id: &str) -> Position2D;
    /// Speed, m/s.
    fn vehicle_speed(id: &str) -> f64;
    /// Heading, navigational degrees.
    fn vehicle_angle(id: &str) -> f64;
    /// Lane id.
    fn vehicle_lane_id(id: &str) -> String;
    /// Lane index.
    fn vehicle_lane_index(id: &str) -> i32;
    /// Position along the lane, m.
    fn vehicle_lane_position(id: &str) -> f64;
    /// Offset from the lane centre, m.
    fn vehicle_lateral_lane_position(id: &str) -> f64;
    /// Edge id.
    fn vehicle_road_id(id: &str) -> String;
    /// Route id.
    fn vehicle_route_id(id: &str) -> String;
    /// Route edges.
    fn vehicle_route_edges(id: &str) -> Vec<String>;
    /// Acceleration of the last step, m/s².
    fn vehicle_acceleration(id: &str) -> f64;
    /// Length, m.
    fn vehicle_length(id: &str) -> f64;
    /// Width, m.
    fn vehicle_width(id: &str) -> f64;
    /// Ids of all vehicles in the network.
    fn vehicle_ids() -> Vec<String>;
    /// Adds a vehicle.
    fn vehicle_add(id: &str, spec: &VehicleSpec) -> ();
    /// Removes a vehicle.
    fn vehicle_remove(id: &str, reason: RemoveReason) -> ();
    /// Accelerates at `accel` for `duration`.
    fn vehicle_set_acceleration(id: &str, accel: f64, duration: f64) -> ();
    /// Holds a speed.
    fn vehicle_set_speed(id: &str, speed: f64) -> ();
    /// Changes speed linearly.
    fn vehicle_slow_down(id: &str, speed: f64, duration: f64) -> ();
    /// Moves sideways.
    fn vehicle_change_sublane(id: &str, lateral: f64) -> ();
    /// Places the vehicle at (x, y).
    fn vehicle_move_to_xy(id: &str, m: &MoveToXY) -> ();
    /// Sets the speed mode.
    fn vehicle_set_speed_mode(id: &str, mode: i32) -> ();
    /// Sets the lane change mode.
    fn vehicle_set_lane_change_mode(id: &str, mode: i32) -> ();
    /// Sets the colour.
    fn vehicle_set_color(id: &str, color: Color) -> ();
    /// Replaces the route by a list of edges.
    fn vehicle_set_route(id: &str, edges: &[&str]) -> ();
    /// Replaces the route by a known route.
    fn vehicle_set_route_id(id: &str, route_id: &str) -> ();
    /// Sets the maximum speed.
    fn vehicle_set_max_speed(id: &str, speed: f64) -> ();
}
