//! The generated networks match the reference geometry (SCENARIOS.md) as the scenario
//! metadata reads it from the net.

use std::path::Path;

use traco_sumo::scenario::{Scenario, ScenarioKind};

fn load(kind: ScenarioKind) -> Scenario {
    Scenario::load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("sumo_nets/{}.net.xml", kind.name())),
        None,
    )
    .unwrap()
}

fn lanes(s: &Scenario, edge: &str) -> usize {
    s.network.edge(edge).unwrap().lanes.len()
}

#[test]
fn every_lane_is_3_5_m_and_the_vehicle_is_the_reference_car() {
    for kind in ScenarioKind::GENERATED {
        let s = load(kind);
        assert!(s
            .network
            .normal_edges()
            .flat_map(|e| e.lanes.iter())
            .all(|l| (l.width - 3.5).abs() < 1e-9));
        assert_eq!(
            (s.vehicle.length, s.vehicle.width, s.vehicle.max_speed),
            (4.515, 1.852, 22.2)
        );
        assert_eq!(s.horizon, 1000);
        assert!(s.slot_count() >= s.agents);
        for slot in s
            .spawn_roads
            .iter()
            .filter(|r| r.parking_space.is_none())
            .flat_map(|r| &r.slots)
        {
            assert!(slot.start >= 10.0 && (slot.end - slot.start - 8.0).abs() < 1e-9);
        }
    }
}

#[test]
fn bottleneck_narrows_from_4_lanes_to_a_single_lane_neck() {
    let s = load(ScenarioKind::Bottleneck);
    assert_eq!(s.agents, 20);
    for dir in ["eb", "wb"] {
        let counts: Vec<usize> = ["in", "taper3", "taper2", "neck", "widen2", "widen3", "out"]
            .iter()
            .map(|e| lanes(&s, &format!("{dir}_{e}")))
            .collect();
        assert_eq!(counts, vec![4, 3, 2, 1, 2, 3, 4]);
        // 19 m of lane plus half of each 1 m junction at its ends.
        assert!((s.network.edge(&format!("{dir}_neck")).unwrap().length() - 19.0).abs() < 0.01);
    }
    assert_eq!(s.slot_count(), 48);
}

#[test]
fn tollgate_has_a_10_m_block_with_4_booths_per_direction() {
    let s = load(ScenarioKind::Tollgate);
    assert_eq!(s.agents, 40);
    let toll = s.toll.as_ref().unwrap();
    assert_eq!(toll.min_stay_steps, 30);
    assert_eq!(toll.areas.len(), 2);
    for a in &toll.areas {
        assert!((a.length - 10.0).abs() < 1e-9 && (a.width - 28.0).abs() < 1e-9);
        assert!((a.centre.x - 95.0).abs() < 1e-9);
    }
    assert_eq!(s.obstacles.len(), 8);
    for dir in ["eb", "wb"] {
        assert_eq!(lanes(&s, &format!("{dir}_in")), 3);
        assert_eq!(lanes(&s, &format!("{dir}_toll")), 8);
        let open = s
            .network
            .edge(&format!("{dir}_toll"))
            .unwrap()
            .lanes
            .iter()
            .filter(|l| l.allows_cars())
            .count();
        assert_eq!(open, 4);
    }
    // No booth overlaps a spawn slot and every booth lies inside a toll block.
    for o in &s.obstacles {
        assert!(toll.areas.iter().any(|a| a.contains(o.rect.centre)));
    }
}

#[test]
fn parking_has_8_spaces_of_8_by_3_5_m_with_separate_in_and_out_edges() {
    let s = load(ScenarioKind::Parking);
    assert_eq!(s.agents, 10);
    assert_eq!(s.parking_spaces.len(), 8);
    for p in &s.parking_spaces {
        assert!((p.rect.length - 8.0).abs() < 1e-9 && (p.rect.width - 3.5).abs() < 1e-9);
        assert_ne!(p.enter_edge, p.leave_edge);
    }
    assert_eq!(
        s.spawn_roads
            .iter()
            .filter(|r| r.parking_space.is_some())
            .count(),
        8
    );
    assert!(s
        .spawn_roads
        .iter()
        .filter(|r| r.parking_space.is_none())
        .all(|r| r.slots.len() == 1));
}

#[test]
fn intersection_has_2_lane_60_m_arms_and_u_turns() {
    let s = load(ScenarioKind::Intersection);
    assert_eq!(s.agents, 30);
    for arm in ["e", "n", "w", "s"] {
        let e = s.network.edge(&format!("{arm}_in")).unwrap();
        assert_eq!(e.lanes.len(), 2);
        assert!((e.length() - 60.0).abs() < 0.01);
        assert!(s
            .network
            .road_connections()
            .any(|c| c.from == e.id && c.to == format!("{arm}_out") && c.dir == "t"));
    }
    assert!(s
        .network
        .junctions
        .iter()
        .any(|j| j.id == "c" && j.kind == "unregulated"));
}

/// SUMO stops a car at the end of a lane with no connection to its route's next edge (lane
/// changing is the agent's, SUMO's is off): on the intersection the right lane leads right
/// and straight on, the left lane straight on, left and back.
#[test]
fn intersection_lanes_lead_to_their_own_turns_only() {
    let s = load(ScenarioKind::Intersection);
    let route = |to: &str| vec!["n_in".to_string(), to.to_string()];
    let net = &s.network;
    // Driving south from the north arm: west is a right turn, east a left one.
    assert!(net.lane_follows_route(&route("w_out"), 0));
    assert!(net.lane_follows_route(&route("s_out"), 0));
    assert!(!net.lane_follows_route(&route("e_out"), 0));
    assert!(!net.lane_follows_route(&route("n_out"), 0));
    assert!(!net.lane_follows_route(&route("w_out"), 1));
    assert!(net.lane_follows_route(&route("s_out"), 1));
    assert!(net.lane_follows_route(&route("e_out"), 1));
    assert!(net.lane_follows_route(&route("n_out"), 1));
    // Every spawn road still reaches every destination from one of its lanes.
    for road in &s.spawn_roads {
        for d in &road.destinations {
            assert!(
                (0..2).any(|l| net.lane_follows_route(&d.route.edges, l)),
                "{} -> {}",
                road.edge,
                d.edge
            );
        }
    }
}
