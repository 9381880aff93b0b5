//! The TraCI client against real SUMO processes (each test starts its own): Debian's 1.15,
//! or the one `$SUMO_BINARY` names (CI's second pass: 1.28 from PyPI).
mod common;

use common::Scenario;
use std::time::{Duration, Instant};
use traco_sumo::traci::constants::vehicle_var as vv;
use traco_sumo::traci::*;

fn car(route: &str, lane: &str, pos: &str, speed: &str) -> VehicleSpec {
    VehicleSpec {
        type_id: "car".into(),
        depart_lane: lane.into(),
        depart_pos: pos.into(),
        depart_speed: speed.into(),
        ..VehicleSpec::on_route(route)
    }
}

async fn step(client: &mut TraciClient) {
    client.simulation_step().await.expect("step");
}

#[tokio::test]
async fn launch_checks_the_api_version_and_close_ends_sumo() {
    let sc = Scenario::new(200.0, 3, "");
    let client = sc.launch(&[]).await;
    // The API version and the server string of the SUMO under test, as its --version says.
    let version = common::sumo_version();
    if let Some(api) = common::expected_api_version(version) {
        assert_eq!(client.version().api, api, "{:?}", client.version());
    }
    let (major, minor, patch) = version;
    assert!(
        client
            .version()
            .server
            .contains(&format!("SUMO {major}.{minor}.{patch}")),
        "{:?}",
        client.version()
    );
    let pid = client.process().unwrap().pid();
    client.close().await.unwrap();
    assert!(
        !std::path::Path::new(&format!("/proc/{pid}")).exists(),
        "SUMO still running after close"
    );
}

#[tokio::test]
async fn dropping_the_client_kills_sumo() {
    let sc = Scenario::new(200.0, 3, "");
    let client = sc.launch(&[]).await;
    let pid = client.process().unwrap().pid();
    assert!(std::path::Path::new(&format!("/proc/{pid}")).exists());
    drop(client);
    assert!(
        !std::path::Path::new(&format!("/proc/{pid}")).exists(),
        "SUMO survived the drop"
    );
}

#[tokio::test]
async fn n_commands_in_one_message_give_n_results_in_order() {
    let sc = Scenario::new(300.0, 3, "");
    let mut c = sc.launch(&[]).await;
    let mut batch = Batch::new();
    for i in 0..8 {
        batch.vehicle_add(
            &format!("v{i}"),
            &car("r0", &(i % 3).to_string(), &(10 + 25 * i).to_string(), "0"),
        );
    }
    batch.simulation_step();
    c.execute(&mut batch).await.unwrap().check().unwrap();

    batch.clear();
    for i in 0..8 {
        batch.vehicle_set_max_speed(&format!("v{i}"), 1.0 + i as f64);
    }
    let mut handles = Vec::new();
    for i in 0..8 {
        let id = format!("v{i}");
        let max = batch.get(vehicle::MAX_SPEED, &id);
        let lane = batch.vehicle_lane_index(&id);
        let pos = batch.vehicle_lane_position(&id);
        handles.push((max, lane, pos));
    }
    let time = batch.simulation_time();
    let reply = c.execute(&mut batch).await.unwrap();
    assert_eq!(reply.len(), 8 + 3 * 8 + 1);
    reply.check().unwrap();
    for (i, (max, lane, pos)) in handles.into_iter().enumerate() {
        assert_eq!(reply.get(max).unwrap(), 1.0 + i as f64);
        assert_eq!(reply.get(lane).unwrap(), (i % 3) as i32);
        let p = reply.get(pos).unwrap();
        assert!((p - (10.0 + 25.0 * i as f64)).abs() < 1e-6, "v{i} at {p}");
    }
    assert!((reply.get(time).unwrap() - 0.1).abs() < 1e-9);
}

#[tokio::test]
async fn vehicle_getters_and_setters() {
    let sc = Scenario::new(300.0, 3, "");
    let mut c = sc.launch(&[]).await;
    c.vehicle_add("v0", &car("r0", "1", "20", "10"))
        .await
        .unwrap();
    step(&mut c).await;
    let pos = c.vehicle_position("v0").await.unwrap();
    assert!(pos.x >= 20.0 && pos.x < 30.0, "{pos:?}");
    assert!((c.vehicle_speed("v0").await.unwrap() - 10.0).abs() < 1.0);
    assert!(
        (c.vehicle_angle("v0").await.unwrap() - 90.0).abs() < 1e-6,
        "A0B0 points east"
    );
    assert_eq!(c.vehicle_lane_id("v0").await.unwrap(), "A0B0_1");
    assert_eq!(c.vehicle_lane_index("v0").await.unwrap(), 1);
    assert!(c.vehicle_lane_position("v0").await.unwrap() >= 20.0);
    assert!(c.vehicle_lateral_lane_position("v0").await.unwrap().abs() < 1e-6);
    assert_eq!(c.vehicle_road_id("v0").await.unwrap(), "A0B0");
    assert_eq!(c.vehicle_route_id("v0").await.unwrap(), "r0");
    assert_eq!(
        c.vehicle_route_edges("v0").await.unwrap(),
        vec!["A0B0".to_string()]
    );
    assert_eq!(c.vehicle_length("v0").await.unwrap(), 4.5);
    assert_eq!(c.vehicle_width("v0").await.unwrap(), 1.8);
    assert_eq!(c.vehicle_ids().await.unwrap(), vec!["v0".to_string()]);

    // Speed mode / lane change mode round trip through the getters.
    c.vehicle_set_speed_mode("v0", 32).await.unwrap();
    c.vehicle_set_lane_change_mode("v0", 0).await.unwrap();
    assert_eq!(c.get(vehicle::SPEED_MODE, "v0").await.unwrap(), 32);
    assert_eq!(c.get(vehicle::LANE_CHANGE_MODE, "v0").await.unwrap(), 0);

    // setSpeed with all checks off is exact in the next step.
    c.vehicle_set_speed("v0", 5.0).await.unwrap();
    step(&mut c).await;
    assert!((c.vehicle_speed("v0").await.unwrap() - 5.0).abs() < 1e-9);
    c.vehicle_set_speed("v0", -1.0).await.unwrap();

    // setAcceleration: positive acceleration next step.
    c.vehicle_set_acceleration("v0", 2.0, 1.0).await.unwrap();
    step(&mut c).await;
    let a = c.vehicle_acceleration("v0").await.unwrap();
    assert!(a > 1.0, "acceleration {a}");

    // slowDown to 0 within 1 s: slower after 5 steps.
    let before = c.vehicle_speed("v0").await.unwrap();
    c.vehicle_slow_down("v0", 0.0, 1.0).await.unwrap();
    for _ in 0..5 {
        step(&mut c).await;
    }
    let after = c.vehicle_speed("v0").await.unwrap();
    assert!(after < before - 1.0, "slowDown: {before} -> {after}");

    // changeSublane: moves left over a few steps and stays (LC mode 0).
    c.vehicle_change_sublane("v0", 0.6).await.unwrap();
    for _ in 0..20 {
        step(&mut c).await;
    }
    let lat = c.vehicle_lateral_lane_position("v0").await.unwrap();
    assert!((lat - 0.6).abs() < 0.05, "lateral {lat}");

    // moveToXY onto lane 0 further down the road.
    let y0 = c.lane_shape("A0B0_0").await.unwrap().0[0].y;
    c.vehicle_move_to_xy("v0", &MoveToXY::to(150.0, y0, 2))
        .await
        .unwrap();
    step(&mut c).await;
    let p = c.vehicle_position("v0").await.unwrap();
    assert!(
        (p.x - 150.0).abs() < 1e-6 && (p.y - y0).abs() < 1e-6,
        "{p:?}"
    );
    assert_eq!(c.vehicle_lane_index("v0").await.unwrap(), 0);

    // Colour and max speed.
    c.vehicle_set_color("v0", Color::rgb(10, 20, 30))
        .await
        .unwrap();
    assert_eq!(
        c.get(vehicle::COLOR, "v0").await.unwrap(),
        Color::rgb(10, 20, 30)
    );
    c.vehicle_set_max_speed("v0", 7.5).await.unwrap();
    assert_eq!(c.get(vehicle::MAX_SPEED, "v0").await.unwrap(), 7.5);

    // Routes: by id and by edges.
    c.route_add("r1", &["A0B0"]).await.unwrap();
    c.vehicle_set_route_id("v0", "r1").await.unwrap();
    assert_eq!(c.vehicle_route_id("v0").await.unwrap(), "r1");
    c.vehicle_set_route("v0", &["A0B0"]).await.unwrap();
    assert_eq!(
        c.vehicle_route_edges("v0").await.unwrap(),
        vec!["A0B0".to_string()]
    );

    // remove: gone after the next step, and then an error, not a panic.
    c.vehicle_remove("v0", RemoveReason::Vaporized)
        .await
        .unwrap();
    step(&mut c).await;
    assert!(c.vehicle_ids().await.unwrap().is_empty());
    assert!(c.vehicle_speed("v0").await.unwrap_err().is_command_failed());
}

#[tokio::test]
async fn vehicle_add_with_a_bad_route_and_a_bad_id_are_errors_not_panics() {
    let sc = Scenario::new(200.0, 3, "");
    let mut c = sc.launch(&[]).await;
    let err = c
        .vehicle_add("x", &car("no-such-route", "0", "0", "0"))
        .await
        .unwrap_err();
    assert!(
        matches!(err, TraciError::CommandFailed { index: 0, .. }),
        "{err}"
    );

    c.vehicle_add("v0", &car("r0", "0", "10", "5"))
        .await
        .unwrap();
    step(&mut c).await;
    let mut batch = Batch::new();
    let good = batch.vehicle_speed("v0");
    let bad = batch.vehicle_speed("nope");
    let good_again = batch.vehicle_road_id("v0");
    let bad_set = batch.vehicle_set_speed("nope", 3.0);
    let time_before = batch.simulation_time();
    batch.simulation_step();
    let reply = c.execute(&mut batch).await.unwrap();
    assert!(reply.get(good).unwrap() > 0.0);
    match reply.get(bad).unwrap_err() {
        TraciError::CommandFailed {
            index,
            command,
            message,
        } => {
            assert_eq!(index, 1);
            assert!(
                command.contains("SPEED") && command.contains("nope"),
                "{command}"
            );
            assert!(message.contains("'nope' is not known"), "{message}");
        }
        other => panic!("expected CommandFailed, got {other}"),
    }
    assert_eq!(reply.get(good_again).unwrap(), "A0B0");
    assert!(matches!(
        reply.get(bad_set),
        Err(TraciError::CommandFailed { index: 3, .. })
    ));
    let t0 = reply.get(time_before).unwrap();
    let first = reply.check().unwrap_err();
    assert!(matches!(first, TraciError::CommandFailed { index: 1, .. }));
    assert_eq!(reply.errors().count(), 2);
    // The failures did not stop the step.
    let t1 = c.simulation_time().await.unwrap();
    assert!((t1 - t0 - 0.1).abs() < 1e-9, "{t0} -> {t1}");
}

#[tokio::test]
async fn step_must_be_last_in_a_batch() {
    let sc = Scenario::new(200.0, 3, "");
    let mut c = sc.launch(&[]).await;
    let mut batch = Batch::new();
    batch.simulation_step();
    batch.simulation_time();
    let err = c.execute(&mut batch).await.unwrap_err();
    assert!(
        matches!(err, TraciError::InvalidBatch(ref m) if m.contains("last")),
        "{err}"
    );
    // Nothing was sent: the connection still works.
    assert_eq!(c.simulation_time().await.unwrap(), 0.0);
}

#[tokio::test]
async fn simulation_variables() {
    let sc = Scenario::new(60.0, 1, "");
    let mut c = sc.launch(&[]).await;
    assert_eq!(c.simulation_delta_t().await.unwrap(), 0.1);
    assert_eq!(c.simulation_time().await.unwrap(), 0.0);
    c.vehicle_add("v0", &car("r0", "0", "0", "20"))
        .await
        .unwrap();
    assert_eq!(c.simulation_min_expected_number().await.unwrap(), 1);
    step(&mut c).await;
    assert_eq!(
        c.simulation_departed_ids().await.unwrap(),
        vec!["v0".to_string()]
    );
    assert!(c.simulation_colliding_ids().await.unwrap().is_empty());
    assert!(c
        .simulation_teleport_starting_ids()
        .await
        .unwrap()
        .is_empty());
    let mut arrived_at = None;
    for k in 0..100 {
        step(&mut c).await;
        if c.simulation_arrived_ids().await.unwrap() == vec!["v0".to_string()] {
            arrived_at = Some(k);
            break;
        }
    }
    assert!(arrived_at.is_some(), "v0 never arrived");
    assert_eq!(c.simulation_min_expected_number().await.unwrap(), 0);
    let t = c.simulation_time().await.unwrap();
    assert!(
        (t - 0.1 * (arrived_at.unwrap() + 2) as f64).abs() < 1e-9,
        "time {t}"
    );
}

#[tokio::test]
async fn route_lane_and_edge_geometry() {
    let sc = Scenario::new(200.0, 3, "");
    let mut c = sc.launch(&[]).await;
    c.route_add("back", &["B0A0"]).await.unwrap();
    assert_eq!(
        c.route_edges("back").await.unwrap(),
        vec!["B0A0".to_string()]
    );
    let mut ids = c.route_ids().await.unwrap();
    ids.sort();
    assert_eq!(ids, vec!["back".to_string(), "r0".to_string()]);
    assert_eq!(c.edge_lane_count("A0B0").await.unwrap(), 3);
    let mut edges = c.edge_ids().await.unwrap();
    edges.retain(|e| !e.starts_with(':'));
    edges.sort();
    assert_eq!(edges, vec!["A0B0".to_string(), "B0A0".to_string()]);
    assert_eq!(c.lane_width("A0B0_0").await.unwrap(), 3.2);
    let len = c.lane_length("A0B0_0").await.unwrap();
    assert!(len > 150.0 && len <= 200.0, "length {len}");
    let shape = c.lane_shape("A0B0_0").await.unwrap();
    assert_eq!(shape.0.len(), 2);
    assert!(
        (shape.0[1].x - shape.0[0].x - len).abs() < 1e-6,
        "{shape:?}"
    );
    assert!(c
        .lane_width("no_lane")
        .await
        .unwrap_err()
        .is_command_failed());
}

#[tokio::test]
async fn gui_commands_on_plain_sumo_are_command_errors() {
    let sc = Scenario::new(200.0, 1, "");
    let mut c = sc.launch(&[]).await;
    let mut batch = Batch::new();
    let zoom = batch.gui_set_zoom(gui::DEFAULT_VIEW, 500.0);
    let track = batch.gui_track_vehicle(gui::DEFAULT_VIEW, "v0");
    let shot = batch.gui_screenshot(gui::DEFAULT_VIEW, "x.png", -1, -1);
    let time = batch.simulation_time();
    let reply = c.execute(&mut batch).await.unwrap();
    for e in [reply.get(zoom), reply.get(track), reply.get(shot)] {
        assert!(e.unwrap_err().is_command_failed());
    }
    assert_eq!(reply.get(time).unwrap(), 0.0);
}

#[tokio::test]
async fn subscriptions_refresh_every_step_and_end_when_the_vehicle_leaves() {
    let sc = Scenario::new(80.0, 1, "");
    let mut c = sc.launch(&[]).await;
    let mut batch = Batch::new();
    batch.vehicle_add("v0", &car("r0", "0", "0", "15"));
    batch.vehicle_add("v1", &car("r0", "0", "50", "0"));
    batch.simulation_subscribe(&[simulation::DEPARTED_IDS.id, simulation::ARRIVED_IDS.id]);
    batch.simulation_step();
    c.execute(&mut batch).await.unwrap().check().unwrap();
    // Insertion may take SUMO more than one step; collect the departures.
    let mut departed = c
        .subscriptions()
        .get(simulation::DEPARTED_IDS, "")
        .unwrap()
        .unwrap();
    for _ in 0..5 {
        if departed.len() == 2 {
            break;
        }
        step(&mut c).await;
        departed.extend(
            c.subscriptions()
                .get(simulation::DEPARTED_IDS, "")
                .unwrap()
                .unwrap(),
        );
    }
    departed.sort();
    assert_eq!(departed, vec!["v0".to_string(), "v1".to_string()]);

    batch.clear();
    for id in ["v0", "v1"] {
        batch.subscribe(
            Domain::Vehicle,
            id,
            &[vv::LANE_POSITION, vv::SPEED, vv::POSITION],
        );
    }
    batch.simulation_step();
    c.execute(&mut batch).await.unwrap().check().unwrap();

    // v1 is removed by TraCI: one more block with per-variable errors, then nothing.
    batch.clear();
    batch.vehicle_remove("v1", RemoveReason::Vaporized);
    batch.simulation_step();
    c.execute(&mut batch).await.unwrap().check().unwrap();
    let err = c.subscriptions().get(vehicle::SPEED, "v1").unwrap_err();
    assert!(
        matches!(err, TraciError::SubscriptionVariable { ref message, .. } if message.contains("not known")),
        "{err}"
    );
    step(&mut c).await;
    assert_eq!(c.subscriptions().get(vehicle::SPEED, "v1").unwrap(), None);
    assert!(!c.subscriptions().contains(Domain::Vehicle, "v1"));

    let mut last = c
        .subscriptions()
        .get(vehicle::LANE_POSITION, "v0")
        .unwrap()
        .unwrap();
    let mut steps = 0;
    loop {
        let before = c.subscriptions().steps();
        step(&mut c).await;
        assert_eq!(c.subscriptions().steps(), before + 1);
        steps += 1;
        let store = c.subscriptions();
        let arrived = store.get(simulation::ARRIVED_IDS, "").unwrap().unwrap();
        if arrived.contains(&"v0".to_string()) {
            assert_eq!(store.get(vehicle::LANE_POSITION, "v0").unwrap(), None);
            assert_eq!(store.ids(Domain::Vehicle).count(), 0);
            break;
        }
        let v0 = store.object(Domain::Vehicle, "v0").expect("v0 subscribed");
        let now = v0.require(vehicle::LANE_POSITION).unwrap();
        assert!(now > last, "lane position did not advance: {last} -> {now}");
        assert!(v0.require(vehicle::SPEED).unwrap() > 0.0);
        assert!(
            v0.get(vehicle::ANGLE).unwrap().is_none(),
            "ANGLE was not subscribed"
        );
        last = now;
        assert!(steps < 200, "v0 never arrived");
    }
}

#[tokio::test]
async fn a_failed_subscribe_is_parsed_and_the_rest_of_the_message_still_runs() {
    let sc = Scenario::new(200.0, 1, "");
    let mut c = sc.launch(&[]).await;
    let mut batch = Batch::new();
    let sub = batch.subscribe(Domain::Vehicle, "ghost", &[vv::SPEED, vv::POSITION]);
    let time = batch.simulation_time();
    let reply = c.execute(&mut batch).await.unwrap();
    assert!(matches!(
        reply.get(sub),
        Err(TraciError::CommandFailed { index: 0, .. })
    ));
    assert_eq!(reply.get(time).unwrap(), 0.0);
}

#[tokio::test]
async fn context_subscription_returns_vehicles_inside_the_radius_only() {
    let sc = Scenario::new(300.0, 2, "");
    let mut c = sc.launch(&[]).await;
    let mut batch = Batch::new();
    // ego at 100 m on lane 0; "near" 15 m behind on lane 1; "far" 60 m ahead; "farther" 150 m.
    for (id, lane, pos) in [
        ("ego", "0", "100"),
        ("near", "1", "85"),
        ("far", "0", "160"),
        ("farther", "1", "250"),
    ] {
        batch.vehicle_add(id, &car("r0", lane, pos, "0"));
    }
    batch.simulation_step();
    c.execute(&mut batch).await.unwrap().check().unwrap();
    batch.clear();
    for id in ["ego", "near", "far", "farther"] {
        batch.vehicle_set_speed_mode(id, 32);
        batch.vehicle_set_speed(id, 0.0);
    }
    batch.subscribe_context(&ContextSubscription::vehicles_around(
        "ego",
        30.0,
        &[vv::POSITION, vv::SPEED],
    ));
    batch.simulation_step();
    c.execute(&mut batch).await.unwrap().check().unwrap();
    for _ in 0..2 {
        let ctx = c
            .subscriptions()
            .context(Domain::Vehicle, "ego")
            .expect("context result");
        let mut ids: Vec<&str> = ctx.object_ids().collect();
        ids.sort();
        assert_eq!(ids, vec!["ego", "near"]);
        let p = ctx.get(vehicle::POSITION, "near").unwrap().unwrap();
        assert!((p.x - 85.0).abs() < 1.0, "{p:?}");
        assert_eq!(ctx.get(vehicle::SPEED, "far").unwrap(), None);
        step(&mut c).await;
    }
}

#[tokio::test]
async fn a_forced_collision_appears_in_the_colliding_ids() {
    let sc = Scenario::new(300.0, 1, "");
    let mut c = sc
        .launch(&[
            "--collision.action",
            "warn",
            "--collision.mingap-factor",
            "0",
        ])
        .await;
    let mut batch = Batch::new();
    batch.vehicle_add("lead", &car("r0", "0", "60", "0"));
    batch.vehicle_add("rear", &car("r0", "0", "5", "0"));
    batch.simulation_subscribe(&[simulation::COLLIDING_IDS.id]);
    batch.simulation_step();
    c.execute(&mut batch).await.unwrap().check().unwrap();
    let mut collided = None;
    for k in 0..80 {
        batch.clear();
        for id in ["lead", "rear"] {
            batch.vehicle_set_speed_mode(id, 32);
            batch.vehicle_set_lane_change_mode(id, 0);
        }
        batch.vehicle_set_speed("lead", 0.0);
        batch.vehicle_set_speed("rear", 15.0);
        batch.simulation_step();
        c.execute(&mut batch).await.unwrap().check().unwrap();
        let mut ids = c
            .subscriptions()
            .get(simulation::COLLIDING_IDS, "")
            .unwrap()
            .unwrap();
        if !ids.is_empty() {
            ids.sort();
            collided = Some((k, ids));
            break;
        }
    }
    let (k, ids) = collided.expect("no collision reported");
    assert_eq!(ids, vec!["lead".to_string(), "rear".to_string()]);
    // 55 m minus a 4.5 m car at 1.5 m per step: contact after about 34 steps, not earlier.
    assert!((30..=40).contains(&k), "collision at step {k}");
}

#[tokio::test]
async fn sumo_killed_mid_run_is_a_connection_lost_error_quickly() {
    let sc = Scenario::new(200.0, 1, "");
    let mut c = sc.launch(&[]).await;
    step(&mut c).await;
    let pid = c.process().unwrap().pid();
    std::process::Command::new("kill")
        .args(["-9", &pid.to_string()])
        .status()
        .unwrap();
    let start = Instant::now();
    let err = c.simulation_step().await.unwrap_err();
    assert!(err.is_connection_lost(), "{err}");
    assert!(start.elapsed() < Duration::from_secs(5));
    // And it stays a clear error.
    assert!(c.simulation_time().await.unwrap_err().is_connection_lost());
}

/// SUMO echoes every rejected command on its stderr ("Answered with error to command ...");
/// after a kill -9 that is noise, not the cause: the error names the signal, in one line.
#[tokio::test]
async fn a_sumo_killed_by_a_signal_is_named_so_without_its_stderr() {
    let sc = Scenario::new(200.0, 1, "");
    let mut c = sc.launch(&[]).await;
    for i in 0..20 {
        let err = c
            .get(vehicle::SPEED, &format!("ghost{i}"))
            .await
            .unwrap_err();
        assert!(err.is_command_failed(), "{err}");
    }
    let pid = c.process().unwrap().pid();
    std::process::Command::new("kill")
        .args(["-9", &pid.to_string()])
        .status()
        .unwrap();
    let err = c.simulation_step().await.unwrap_err();
    let text = err.to_string();
    assert!(err.is_connection_lost(), "{text}");
    assert!(
        text.contains("SUMO was killed by signal 9 (SIGKILL)"),
        "{text}"
    );
    assert_eq!(text.lines().count(), 1, "{text}");
    // The next call says it failed earlier, once, without SUMO's stderr again.
    let again = c.simulation_time().await.unwrap_err().to_string();
    assert!(
        again.contains("failed earlier") && again.contains("SIGKILL"),
        "{again}"
    );
    assert_eq!(again.lines().count(), 1, "{again}");
}

#[tokio::test]
async fn a_hung_sumo_times_out() {
    let sc = Scenario::new(200.0, 1, "");
    let mut options = sc.options(&[]);
    options.read_timeout = Duration::from_millis(500);
    let mut c = TraciClient::launch(&options).await.unwrap();
    let pid = c.process().unwrap().pid().to_string();
    std::process::Command::new("kill")
        .args(["-STOP", &pid])
        .status()
        .unwrap();
    let start = Instant::now();
    let err = c.simulation_step().await.unwrap_err();
    std::process::Command::new("kill")
        .args(["-CONT", &pid])
        .status()
        .unwrap();
    assert!(matches!(err, TraciError::Timeout { .. }), "{err}");
    assert!(err.is_connection_lost());
    assert!(start.elapsed() < Duration::from_secs(3));
}

#[tokio::test]
async fn a_missing_sumo_binary_is_a_clear_error() {
    let options = LaunchOptions {
        binary: Some("/nonexistent/sumo-xyz".into()),
        ..LaunchOptions::default()
    };
    let err = TraciClient::launch(&options).await.unwrap_err();
    let text = err.to_string();
    assert!(matches!(err, TraciError::SumoNotFound { .. }));
    assert!(
        text.contains("/nonexistent/sumo-xyz") && text.contains("tools/setup.sh"),
        "{text}"
    );
}

#[tokio::test]
async fn a_bad_net_file_reports_sumos_stderr() {
    let sc = Scenario::new(200.0, 1, "");
    // A net cut in the middle of a tag (SUMO 1.28 crashes on "<net><broken", a start tag
    // cut at end of input; both 1.15 and 1.28 report this cut).
    let net = std::fs::read_to_string(sc.path("net.net.xml")).unwrap();
    let cut = net.find("<edge ").expect("an edge") + "<edge id".len();
    std::fs::write(sc.path("net.net.xml"), format!("{}=x y", &net[..cut])).unwrap();
    let err = TraciClient::launch(&sc.options(&[])).await.unwrap_err();
    assert!(matches!(err, TraciError::Launch { .. }), "{err}");
    assert!(err.stderr_tail().unwrap().contains("Error"), "{err}");
}

#[tokio::test]
async fn several_clients_step_concurrently() {
    let sc = Scenario::new(200.0, 1, "");
    let (mut a, mut b) = tokio::join!(sc.launch(&[]), sc.launch(&[]));
    // Two SUMOs (each in a network namespace of its own, so their ports may even be equal).
    assert_ne!(a.process().unwrap().pid(), b.process().unwrap().pid());
    let (ta, tb) = tokio::join!(twenty_steps(&mut a), twenty_steps(&mut b));
    assert!((ta - 2.0).abs() < 1e-9 && (tb - 2.0).abs() < 1e-9);
}

async fn twenty_steps(c: &mut TraciClient) -> f64 {
    let mut batch = Batch::new();
    for _ in 0..20 {
        batch.clear();
        batch.simulation_step();
        c.execute(&mut batch).await.unwrap().check().unwrap();
    }
    c.simulation_time().await.unwrap()
}

#[test]
fn the_blocking_client_works_without_a_runtime() {
    let sc = Scenario::new(200.0, 1, "");
    let mut c = BlockingClient::launch(&sc.options(&[])).unwrap();
    let mut batch = Batch::new();
    batch.simulation_step();
    c.execute(&mut batch).unwrap().check().unwrap();
    assert!((c.get(simulation::TIME, "").unwrap() - 0.1).abs() < 1e-9);
    assert_eq!(c.run(|c| c.simulation_delta_t()).unwrap(), 0.1);
    c.close().unwrap();
}
