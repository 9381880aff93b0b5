//! TraCI identifiers: command ids, type tags, result codes, domains and variable ids.
//!
//! Values come from SUMO 1.15's `tools/traci/constants.py` (TraCI API 20) and were checked
//! against the wire (see `../shared/reference/TRACI.md`). Everything that arrives from SUMO is
//! converted with `TryFrom<u8>`, which names the unknown value instead of guessing.

use super::error::WireError;

/// TraCI API versions this client speaks. 20 is SUMO 1.15-1.18, 21 is 1.19-1.22, 22 is 1.24+;
/// the framing, type tags and every variable this client uses are unchanged between them.
pub const SUPPORTED_API_VERSIONS: &[i32] = &[20, 21, 22];

/// SUMO's "no value" double (`INVALID_DOUBLE_VALUE`): returned for a vehicle off the road and
/// accepted as "default" by several setters.
pub const INVALID_DOUBLE: f64 = -1073741824.0;
/// SUMO's "no value" integer (`INVALID_INT_VALUE`).
pub const INVALID_INT: i32 = -1073741824;

/// Commands that are not "get/set/subscribe variable of a domain".
pub mod cmd {
    /// getVersion: answered by a status and a `0x00` result carrying the API version.
    pub const GET_VERSION: u8 = 0x00;
    /// load: typed string list of SUMO arguments; restarts the simulation in place.
    pub const LOAD: u8 = 0x01;
    /// simulationStep: raw f64 target time; deferred to the end of the message by SUMO.
    pub const SIMULATION_STEP: u8 = 0x02;
    /// setOrder: raw i32 client order for multi-client runs.
    pub const SET_ORDER: u8 = 0x03;
    /// Adds a filter to the last context subscription.
    pub const ADD_SUBSCRIPTION_FILTER: u8 = 0x7e;
    /// close: SUMO ends once every client has closed.
    pub const CLOSE: u8 = 0x7f;
}

/// Data type tags that precede every typed value.
#[repr(u8)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TypeTag {
    LonLat = 0x00,
    Position2D = 0x01,
    LonLatAlt = 0x02,
    Position3D = 0x03,
    RoadMapPosition = 0x04,
    Polygon = 0x06,
    UByte = 0x07,
    Byte = 0x08,
    Int = 0x09,
    Double = 0x0b,
    String = 0x0c,
    StringList = 0x0e,
    Compound = 0x0f,
    DoubleList = 0x10,
    Color = 0x11,
}

impl TryFrom<u8> for TypeTag {
    type Error = WireError;
    fn try_from(value: u8) -> Result<Self, WireError> {
        Ok(match value {
            0x00 => TypeTag::LonLat,
            0x01 => TypeTag::Position2D,
            0x02 => TypeTag::LonLatAlt,
            0x03 => TypeTag::Position3D,
            0x04 => TypeTag::RoadMapPosition,
            0x06 => TypeTag::Polygon,
            0x07 => TypeTag::UByte,
            0x08 => TypeTag::Byte,
            0x09 => TypeTag::Int,
            0x0b => TypeTag::Double,
            0x0c => TypeTag::String,
            0x0e => TypeTag::StringList,
            0x0f => TypeTag::Compound,
            0x10 => TypeTag::DoubleList,
            0x11 => TypeTag::Color,
            _ => {
                return Err(WireError::Unknown {
                    what: "type tag",
                    value,
                })
            }
        })
    }
}

/// The result byte of a status response.
#[repr(u8)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ResultCode {
    Ok = 0x00,
    NotImplemented = 0x01,
    Error = 0xff,
}

impl TryFrom<u8> for ResultCode {
    type Error = WireError;
    fn try_from(value: u8) -> Result<Self, WireError> {
        match value {
            0x00 => Ok(ResultCode::Ok),
            0x01 => Ok(ResultCode::NotImplemented),
            0xff => Ok(ResultCode::Error),
            _ => Err(WireError::Unknown {
                what: "result code",
                value,
            }),
        }
    }
}

/// A TraCI domain (object class). Its low nibble picks the command ids:
/// get `0xa0+d`, set `0xc0+d`, subscribe `0xd0+d`, context subscribe `0x80+d`; every
/// response id is the request id plus `0x10`.
#[repr(u8)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Domain {
    Lane = 0x03,
    Vehicle = 0x04,
    Route = 0x06,
    Junction = 0x09,
    Edge = 0x0a,
    Simulation = 0x0b,
    Gui = 0x0c,
    Person = 0x0e,
}

impl Domain {
    /// Every domain, in id order.
    pub const ALL: [Domain; 8] = [
        Domain::Lane,
        Domain::Vehicle,
        Domain::Route,
        Domain::Junction,
        Domain::Edge,
        Domain::Simulation,
        Domain::Gui,
        Domain::Person,
    ];

    /// The domain's nibble.
    pub const fn code(self) -> u8 {
        self as u8
    }
    /// "get variable" command id.
    pub const fn get_cmd(self) -> u8 {
        0xa0 | self as u8
    }
    /// "set variable" command id.
    pub const fn set_cmd(self) -> u8 {
        0xc0 | self as u8
    }
    /// "subscribe variables" command id.
    pub const fn subscribe_cmd(self) -> u8 {
        0xd0 | self as u8
    }
    /// "context subscription around an object of this domain" command id.
    pub const fn context_cmd(self) -> u8 {
        0x80 | self as u8
    }
    /// Response id of a getter of this domain.
    pub const fn get_response(self) -> u8 {
        0xb0 | self as u8
    }
    /// Id of a variable-subscription block of this domain.
    pub const fn subscribe_response(self) -> u8 {
        0xe0 | self as u8
    }
    /// Id of a context-subscription block around an object of this domain.
    pub const fn context_response(self) -> u8 {
        0x90 | self as u8
    }
    /// Lower-case name for messages.
    pub const fn name(self) -> &'static str {
        match self {
            Domain::Lane => "lane",
            Domain::Vehicle => "vehicle",
            Domain::Route => "route",
            Domain::Junction => "junction",
            Domain::Edge => "edge",
            Domain::Simulation => "simulation",
            Domain::Gui => "gui",
            Domain::Person => "person",
        }
    }
    /// The domain of a domain nibble.
    pub fn from_code(value: u8) -> Result<Domain, WireError> {
        Domain::ALL
            .iter()
            .copied()
            .find(|d| d.code() == value)
            .ok_or(WireError::Unknown {
                what: "domain",
                value,
            })
    }
    /// The domain a command or response id belongs to (`0xa4`, `0xe4`, `0x94`, ... -> vehicle).
    pub fn from_command_id(id: u8) -> Result<Domain, WireError> {
        match id & 0xf0 {
            0x80 | 0x90 | 0xa0 | 0xb0 | 0xc0 | 0xd0 | 0xe0 => Domain::from_code(id & 0x0f),
            _ => Err(WireError::Unknown {
                what: "domain command id",
                value: id,
            }),
        }
    }
}

impl std::fmt::Display for Domain {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Declares a module of variable ids plus a `name(id)` lookup used in error messages.
macro_rules! variable_ids {
    ($(#[$doc:meta])* $module:ident { $($(#[$vdoc:meta])* $name:ident = $value:expr,)* }) => {
        $(#[$doc])*
        pub mod $module {
            $($(#[$vdoc])* pub const $name: u8 = $value;)*
            /// The constant's name for a variable id, if this client knows it.
            pub fn name(id: u8) -> Option<&'static str> {
                match id {
                    $($value => Some(stringify!($name)),)*
                    _ => None,
                }
            }
        }
    };
}

variable_ids! {
    /// Vehicle variables read by get (0xa4) and subscriptions (0xd4, 0x84).
    vehicle_var {
        ID_LIST = 0x00,
        ID_COUNT = 0x01,
        LATERAL_SPEED = 0x32,
        POSITION3D = 0x39,
        SPEED = 0x40,
        MAX_SPEED = 0x41,
        POSITION = 0x42,
        ANGLE = 0x43,
        LENGTH = 0x44,
        COLOR = 0x45,
        MIN_GAP = 0x4c,
        WIDTH = 0x4d,
        TYPE_ID = 0x4f,
        ROAD_ID = 0x50,
        LANE_ID = 0x51,
        LANE_INDEX = 0x52,
        ROUTE_ID = 0x53,
        ROUTE_EDGES = 0x54,
        LANE_POSITION = 0x56,
        SIGNALS = 0x5b,
        ACCELERATION = 0x72,
        SPEED_MODE = 0xb3,
        LANE_CHANGE_MODE = 0xb6,
        ALLOWED_SPEED = 0xb7,
        LATERAL_LANE_POSITION = 0xb8,
        LAT_ALIGNMENT = 0xb9,
        MAX_SPEED_LAT = 0xba,
    }
}

variable_ids! {
    /// Vehicle set commands (0xc4).
    vehicle_set {
        CHANGE_LANE = 0x13,
        SLOW_DOWN = 0x14,
        CHANGE_SUBLANE = 0x15,
        SPEED = 0x40,
        MAX_SPEED = 0x41,
        COLOR = 0x45,
        ROUTE_ID = 0x53,
        ROUTE = 0x57,
        ACCELERATION = 0x72,
        REMOVE = 0x81,
        ADD_FULL = 0x85,
        SPEED_MODE = 0xb3,
        MOVE_TO_XY = 0xb4,
        LANE_CHANGE_MODE = 0xb6,
    }
}

variable_ids! {
    /// Simulation variables (0xab, object id "").
    simulation_var {
        TIME = 0x66,
        LOADED_IDS = 0x72,
        DEPARTED_IDS = 0x74,
        TELEPORT_STARTING_IDS = 0x76,
        TELEPORT_ENDING_IDS = 0x78,
        ARRIVED_IDS = 0x7a,
        DELTA_T = 0x7b,
        MIN_EXPECTED_NUMBER = 0x7d,
        COLLIDING_COUNT = 0x80,
        COLLIDING_IDS = 0x81,
        PENDING_IDS = 0x94,
    }
}

variable_ids! {
    /// Route variables (get 0xa6, set 0xc6).
    route_var {
        ID_LIST = 0x00,
        EDGES = 0x54,
        ADD = 0x80,
    }
}

variable_ids! {
    /// Lane variables (get 0xa3).
    lane_var {
        ID_LIST = 0x00,
        LENGTH = 0x44,
        WIDTH = 0x4d,
        SHAPE = 0x4e,
        EDGE_ID = 0x31,
    }
}

variable_ids! {
    /// Edge variables (get 0xaa).
    edge_var {
        ID_LIST = 0x00,
        LANE_NUMBER = 0x52,
    }
}

variable_ids! {
    /// GUI variables (get 0xac, set 0xcc); the object id is a view id such as "View #0".
    gui_var {
        ZOOM = 0xa0,
        OFFSET = 0xa1,
        SCREENSHOT = 0xa5,
        TRACK_VEHICLE = 0xa6,
        HAS_VIEW = 0xa7,
    }
}

/// A readable name for a command, e.g. "set vehicle CHANGE_SUBLANE (0x15)", for error messages.
pub fn command_name(cmd_id: u8, var: Option<u8>) -> String {
    let fixed = match cmd_id {
        cmd::GET_VERSION => Some("getVersion"),
        cmd::LOAD => Some("load"),
        cmd::SIMULATION_STEP => Some("simulationStep"),
        cmd::SET_ORDER => Some("setOrder"),
        cmd::ADD_SUBSCRIPTION_FILTER => Some("addSubscriptionFilter"),
        cmd::CLOSE => Some("close"),
        _ => None,
    };
    if let Some(name) = fixed {
        return name.to_string();
    }
    let Ok(domain) = Domain::from_command_id(cmd_id) else {
        return format!("command 0x{cmd_id:02x}");
    };
    let kind = match cmd_id & 0xf0 {
        0xa0 => "get",
        0xc0 => "set",
        0xd0 => "subscribe",
        0x80 => "context-subscribe",
        _ => "command",
    };
    let Some(var) = var else {
        return format!("{kind} {domain} (0x{cmd_id:02x})");
    };
    let var_name = match (domain, kind) {
        (Domain::Vehicle, "set") => vehicle_set::name(var),
        (Domain::Vehicle, _) => vehicle_var::name(var),
        (Domain::Simulation, _) => simulation_var::name(var),
        (Domain::Route, _) => route_var::name(var),
        (Domain::Lane, _) => lane_var::name(var),
        (Domain::Edge, _) => edge_var::name(var),
        (Domain::Gui, _) => gui_var::name(var),
        _ => None,
    };
    match var_name {
        Some(n) => format!("{kind} {domain} {n} (0x{var:02x})"),
        None => format!("{kind} {domain} variable 0x{var:02x}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_values_are_named_errors() {
        assert_eq!(
            TypeTag::try_from(0x05),
            Err(WireError::Unknown {
                what: "type tag",
                value: 0x05
            })
        );
        assert!(ResultCode::try_from(0x02).is_err());
        assert!(Domain::from_code(0x01).is_err());
        assert_eq!(TypeTag::try_from(0x0b), Ok(TypeTag::Double));
    }

    #[test]
    fn domain_command_ids_follow_the_nibble_rule() {
        assert_eq!(Domain::Vehicle.get_cmd(), 0xa4);
        assert_eq!(Domain::Vehicle.get_response(), 0xb4);
        assert_eq!(Domain::Simulation.subscribe_response(), 0xeb);
        assert_eq!(Domain::Vehicle.context_response(), 0x94);
        assert_eq!(Domain::from_command_id(0xe4), Ok(Domain::Vehicle));
        assert!(Domain::from_command_id(0x02).is_err());
    }

    #[test]
    fn command_names_are_readable() {
        assert_eq!(
            command_name(0xc4, Some(0x15)),
            "set vehicle CHANGE_SUBLANE (0x15)"
        );
        assert_eq!(command_name(0xa4, Some(0x40)), "get vehicle SPEED (0x40)");
        assert_eq!(command_name(0x02, None), "simulationStep");
    }
}
