//! sumo-gui for real, under a virtual X display (Xvfb): the GUI domain of the TraCI client
//! (track, zoom, offset, screenshot), and the four scenario configs opened in sumo-gui.
//!
//! Every test starts its own Xvfb and passes `DISPLAY` to sumo-gui alone, plus a `HOME` in a
//! tempdir so sumo-gui's window registry (`~/.foxrc`) is neither read nor written.
mod common;

use common::Scenario;
use image::RgbImage;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus};
use std::time::{Duration, Instant};
use traco_sumo::gui::{DisplayError, VirtualDisplay, XvfbOptions};
use traco_sumo::traci::gui::DEFAULT_VIEW;
use traco_sumo::traci::*;

/// sumo-gui's default window (600x400 without a registry) leaves a view of about 590x156;
/// this gives a usable one.
const WINDOW_SIZE: &str = "1000,700";
const RED: [u8; 3] = [255, 0, 0];
/// sumo-gui's default scheme: black lanes on a white background.
const LANE: [u8; 3] = [0, 0, 0];
const BACKGROUND: [u8; 3] = [255, 255, 255];
/// The tollgate's booth polygons (`sumo_nets/tollgate.add.xml`).
const BOOTH: [u8; 3] = [200, 30, 30];

fn alive(pid: u32) -> bool {
    // A zombie still has a /proc entry; only count processes that have not exited.
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Ok(stat) => !stat
            .rsplit(')')
            .next()
            .is_some_and(|rest| rest.trim_start().starts_with('Z')),
        Err(_) => false,
    }
}

/// Fraction of the picture's pixels with exactly this colour.
fn share(picture: &RgbImage, colour: [u8; 3]) -> f64 {
    let n = picture.pixels().filter(|p| p.0 == colour).count();
    n as f64 / (picture.width() * picture.height()) as f64
}

fn load_png(path: &Path) -> RgbImage {
    assert!(
        path.exists(),
        "sumo-gui wrote no screenshot {}",
        path.display()
    );
    image::open(path)
        .unwrap_or_else(|e| panic!("{} is not a PNG: {e}", path.display()))
        .to_rgb8()
}

fn describe(picture: &RgbImage) -> String {
    let mut counts = std::collections::BTreeMap::new();
    for p in picture.pixels() {
        *counts.entry(p.0).or_insert(0usize) += 1;
    }
    let mut top: Vec<_> = counts.into_iter().collect();
    top.sort_by_key(|&(_, n)| std::cmp::Reverse(n));
    top.truncate(6);
    format!(
        "{}x{}, most common colours {top:?}",
        picture.width(),
        picture.height()
    )
}

/// How long a test waits for sumo-gui or netedit to do what it was asked (repaint, write
/// a screenshot, load a net): generous, since a loaded machine slows them down many times;
/// the waits end as soon as the condition holds.
const GUI_DEADLINE: Duration = Duration::from_secs(120);

/// Steps the simulation until sumo-gui has written the screenshot `path` completely (it
/// decodes as an image), up to [`GUI_DEADLINE`].
async fn step_until_png(client: &mut TraciClient, path: &Path) {
    let deadline = Instant::now() + GUI_DEADLINE;
    while image::open(path).is_err() {
        assert!(
            Instant::now() < deadline,
            "sumo-gui wrote no screenshot {} in {GUI_DEADLINE:?}",
            path.display()
        );
        client.simulation_step().await.unwrap();
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

/// sumo-gui options for `scenario` with a red vehicle type "red".
fn gui_options(sc: &Scenario, display: &VirtualDisplay, home: &Path) -> LaunchOptions {
    let mut options = sc.options(&["--window-size", WINDOW_SIZE]);
    options.gui = true;
    options
        .env("DISPLAY", display.name())
        .env("HOME", home.as_os_str())
}

fn red_car_scenario() -> Scenario {
    Scenario::new(
        200.0,
        2,
        r#"  <vType id="red" length="4.5" width="1.8" maxSpeed="20" speedDev="0" color="1,0,0"/>"#,
    )
}

#[test]
fn virtual_displays_get_distinct_numbers_and_vanish_on_drop() {
    let a = VirtualDisplay::start().expect("Xvfb starts");
    let b = VirtualDisplay::start().expect("a second Xvfb starts");
    assert_ne!(a.number(), b.number());
    assert_eq!(a.name(), format!(":{}", a.number()));
    // With -displayfd Xvfb claims its number by its socket (no lock file); SIGTERM removes it.
    let (pid, socket) = (a.pid(), format!("/tmp/.X11-unix/X{}", a.number()));
    assert!(alive(pid));
    assert!(Path::new(&socket).exists(), "Xvfb listens on {socket}");
    drop(a);
    assert!(!alive(pid), "Xvfb {pid} survived the drop");
    assert!(!Path::new(&socket).exists(), "Xvfb left {socket} behind");
    assert!(alive(b.pid()), "dropping one display stopped the other");
}

#[test]
fn a_missing_xvfb_is_a_clear_error_naming_setup_sh() {
    let options = XvfbOptions {
        binary: PathBuf::from("/nonexistent/Xvfb"),
        ..XvfbOptions::default()
    };
    let err = VirtualDisplay::start_with(&options).unwrap_err();
    assert!(matches!(err, DisplayError::XvfbNotFound { .. }), "{err:?}");
    let message = err.to_string();
    assert!(message.contains("tools/setup.sh"), "{message}");
    assert!(message.contains("/nonexistent/Xvfb"), "{message}");
}

#[test]
fn a_failing_xvfb_reports_its_stderr() {
    let options = XvfbOptions {
        screen: "not-a-geometry".into(),
        ..XvfbOptions::default()
    };
    let err = VirtualDisplay::start_with(&options).unwrap_err();
    assert!(matches!(err, DisplayError::Start { .. }), "{err:?}");
    assert!(err.to_string().contains("stderr"), "{err}");
}

#[tokio::test]
async fn sumo_gui_tracks_zooms_and_screenshots_a_vehicle() {
    let display = VirtualDisplay::start().expect("Xvfb starts");
    let sc = red_car_scenario();
    let options = gui_options(&sc, &display, sc.dir.path());
    let mut client = TraciClient::launch(&options)
        .await
        .expect("sumo-gui launches");
    // sumo-gui speaks the API of its release (the same as the sumo under test in CI).
    assert!(
        traco_sumo::traci::constants::SUPPORTED_API_VERSIONS.contains(&client.version().api),
        "{:?}",
        client.version()
    );

    let mut batch = Batch::new();
    batch.vehicle_add(
        "v0",
        &VehicleSpec {
            type_id: "red".into(),
            depart_speed: "5".into(),
            ..VehicleSpec::on_route("r0")
        },
    );
    batch.simulation_step();
    client.execute(&mut batch).await.unwrap().check().unwrap();

    batch.clear();
    // The car stops and stands (at 5 m/s it would leave the 200 m road in 40 s of
    // simulation): the view and the car stay put however long sumo-gui takes to repaint.
    batch.vehicle_set_speed("v0", 0.0);
    batch.gui_track_vehicle(DEFAULT_VIEW, "v0");
    batch.gui_set_zoom(DEFAULT_VIEW, 1000.0);
    let zoom = batch.gui_zoom(DEFAULT_VIEW);
    let tracked = batch.gui_tracked_vehicle(DEFAULT_VIEW);
    batch.simulation_step();
    let reply = client.execute(&mut batch).await.unwrap();
    reply.check().unwrap();
    let zoom = reply.get(zoom).unwrap();
    assert!((zoom - 1000.0).abs() < 1e-6, "zoom {zoom}");
    assert_eq!(reply.get(tracked).unwrap(), "v0");

    // The view recentres on the tracked vehicle when sumo-gui next repaints it, which its GUI
    // thread does at its own pace (not at every step), slower on a loaded machine: step
    // until it has, up to a deadline.
    let mut batch = Batch::new();
    let deadline = Instant::now() + GUI_DEADLINE;
    loop {
        batch.clear();
        let centre = batch.gui_offset(DEFAULT_VIEW);
        let car = batch.get(vehicle::POSITION, "v0");
        batch.simulation_step();
        let reply = client.execute(&mut batch).await.unwrap();
        let (centre, car) = (reply.get(centre).unwrap(), reply.get(car).unwrap());
        if (centre.x - car.x).abs() < 1e-6 && (centre.y - car.y).abs() < 1e-6 {
            break;
        }
        assert!(
            Instant::now() < deadline,
            "the view did not follow v0 in {GUI_DEADLINE:?}: last (centre, vehicle) {:?}",
            (centre, car)
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }

    let shot = sc.dir.path().join("shot.png");
    let (width, height) = (800, 600);
    client
        .gui_screenshot(DEFAULT_VIEW, &shot.display().to_string(), width, height)
        .await
        .unwrap();
    // sumo-gui writes it when it next draws the view: step (the car stands) until it has.
    step_until_png(&mut client, &shot).await;
    let pid = client.process().unwrap().pid();
    client.close().await.unwrap();
    assert!(!alive(pid), "sumo-gui still running after close");

    let picture = load_png(&shot);
    assert_eq!((picture.width(), picture.height()), (800, 600));
    let what = describe(&picture);
    // At zoom 1000 the 4.5 m car centred in the view is a large red triangle, on black lanes.
    assert!(share(&picture, RED) > 0.005, "no red car: {what}");
    assert!(share(&picture, LANE) > 0.1, "no road: {what}");
    assert!(share(&picture, BACKGROUND) > 0.05, "no background: {what}");
}

#[tokio::test]
async fn dropping_the_gui_client_kills_sumo_gui_before_the_display_goes() {
    let display = VirtualDisplay::start().expect("Xvfb starts");
    let xvfb = display.pid();
    let sc = red_car_scenario();
    let client = TraciClient::launch(&gui_options(&sc, &display, sc.dir.path()))
        .await
        .expect("sumo-gui launches");
    let pid = client.process().unwrap().pid();
    assert!(alive(pid));
    drop(client);
    assert!(!alive(pid), "sumo-gui survived the drop of its client");
    drop(display);
    assert!(!alive(xvfb), "Xvfb survived the drop of its display");
}

#[tokio::test]
async fn a_gui_command_to_a_missing_view_is_a_command_error_not_a_lost_connection() {
    let display = VirtualDisplay::start().expect("Xvfb starts");
    let sc = red_car_scenario();
    let mut client = TraciClient::launch(&gui_options(&sc, &display, sc.dir.path()))
        .await
        .expect("sumo-gui launches");
    let err = client.gui_zoom("View #9").await.unwrap_err();
    assert!(err.is_command_failed(), "{err}");
    // The session goes on.
    client.simulation_step().await.unwrap();
    client.close().await.unwrap();
}

/// Kills the child if the test fails before it exits.
struct Reaped(Child);

impl Drop for Reaped {
    fn drop(&mut self) {
        if self.0.try_wait().ok().flatten().is_none() {
            let _ = self.0.kill();
            let _ = self.0.wait();
        }
    }
}

fn wait_for(child: &mut Reaped, limit: Duration) -> Option<ExitStatus> {
    let deadline = Instant::now() + limit;
    while Instant::now() < deadline {
        if let Some(status) = child.0.try_wait().expect("wait") {
            return Some(status);
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    None
}

fn scenario_config(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("sumo_nets/{name}.sumocfg"))
}

/// Opens `sumo_nets/<name>.sumocfg` in sumo-gui twice: as a user would (no TraCI, run to 1 s and
/// quit: exit status 0, no error), and as our TraCI server, taking a screenshot at the first step;
/// returns the screenshot.
fn open_scenario_in_sumo_gui(name: &str) -> RgbImage {
    let display = VirtualDisplay::start().expect("Xvfb starts");
    let dir = tempfile::tempdir().unwrap();
    let child = Command::new("sumo-gui")
        .arg("-c")
        .arg(scenario_config(name))
        .args(["-S", "-Q", "--end", "1", "--window-size", WINDOW_SIZE])
        .env("DISPLAY", display.name())
        .env("HOME", dir.path())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("sumo-gui starts");
    let mut child = Reaped(child);
    let status = wait_for(&mut child, Duration::from_secs(60))
        .unwrap_or_else(|| panic!("sumo-gui did not quit on {name}.sumocfg within 60 s"));
    let mut stderr = String::new();
    if let Some(mut pipe) = child.0.stderr.take() {
        let _ = std::io::Read::read_to_string(&mut pipe, &mut stderr);
    }
    assert!(status.success(), "sumo-gui on {name}: {status}\n{stderr}");
    assert!(!stderr.contains("Error"), "sumo-gui on {name}:\n{stderr}");

    // A gui-settings <snapshot time="0"/> would be simpler, but on a loaded machine sumo-gui
    // can take it before its window has a size (a 1x1 black PNG). A TraCI screenshot with an
    // explicit size does not depend on the window.
    let shot = dir.path().join(format!("{name}.png"));
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    rt.block_on(async {
        let mut options = LaunchOptions::new([
            "-c".to_owned(),
            scenario_config(name).display().to_string(),
            "--window-size".to_owned(),
            WINDOW_SIZE.to_owned(),
        ]);
        options.gui = true;
        let options = options
            .env("DISPLAY", display.name())
            .env("HOME", dir.path());
        let mut client = TraciClient::launch(&options)
            .await
            .expect("sumo-gui launches");
        client
            .gui_screenshot(DEFAULT_VIEW, &shot.display().to_string(), 800, 600)
            .await
            .unwrap();
        step_until_png(&mut client, &shot).await;
        let stderr = client.stderr_tail();
        assert!(!stderr.contains("Error"), "sumo-gui on {name}:\n{stderr}");
        client.close().await.unwrap();
    });
    let picture = load_png(&shot);
    // The whole net is in view at start: black roads on the white background.
    let what = describe(&picture);
    assert_eq!((picture.width(), picture.height()), (800, 600), "{name}");
    assert!(share(&picture, LANE) > 0.03, "{name}: no road: {what}");
    assert!(
        share(&picture, BACKGROUND) > 0.2,
        "{name}: no background: {what}"
    );
    picture
}

#[test]
fn bottleneck_opens_in_sumo_gui() {
    open_scenario_in_sumo_gui("bottleneck");
}

#[test]
fn tollgate_opens_in_sumo_gui_with_its_booths() {
    let picture = open_scenario_in_sumo_gui("tollgate");
    assert!(
        share(&picture, BOOTH) > 0.005,
        "no booth polygons: {}",
        describe(&picture)
    );
}

#[test]
fn parking_opens_in_sumo_gui() {
    open_scenario_in_sumo_gui("parking");
}

#[test]
fn intersection_opens_in_sumo_gui() {
    open_scenario_in_sumo_gui("intersection");
}

/// True when the X display shows a window whose title starts with `title` (`xwininfo`
/// lists every window with its name).
fn has_window(display: &VirtualDisplay, title: &str) -> bool {
    let out = Command::new("xwininfo")
        .args(["-display", display.name(), "-root", "-tree"])
        .output()
        .expect("xwininfo runs (x11-utils, installed by tools/setup.sh)");
    String::from_utf8_lossy(&out.stdout).contains(&format!("\"{title}"))
}

/// netedit 1.15 has no quit-after-load option and its `-c` takes a netedit configuration,
/// not a `.sumocfg`, so each net is opened as `netedit -v -s NET -a ADD`: the net is
/// loaded once netedit has said so (`-v`: "Parsing sumo-net ... done", then the
/// additionals) and its main window carries the net's name ("NAME.net.xml - NETEDIT"),
/// which is waited for up to a deadline; netedit must still be running then and must have
/// reported no error.
#[test]
fn every_scenario_net_opens_in_netedit() {
    let display = VirtualDisplay::start().expect("Xvfb starts");
    let nets = Path::new(env!("CARGO_MANIFEST_DIR")).join("sumo_nets");
    for name in ["bottleneck", "tollgate", "parking", "intersection"] {
        let dir = tempfile::tempdir().unwrap();
        let log = dir.path().join("netedit.log");
        let log_file = std::fs::File::create(&log).unwrap();
        let child = Command::new("netedit")
            .arg("-v")
            .arg("-s")
            .arg(nets.join(format!("{name}.net.xml")))
            .arg("-a")
            .arg(nets.join(format!("{name}.add.xml")))
            .args(["--window-size", WINDOW_SIZE])
            .env("DISPLAY", display.name())
            .env("HOME", dir.path())
            .env("SUMO_HOME", "/usr/share/sumo")
            .stdout(log_file.try_clone().unwrap())
            .stderr(log_file)
            .spawn()
            .expect("netedit starts");
        let mut child = Reaped(child);
        let title = format!("{name}.net.xml - NETEDIT");
        let deadline = Instant::now() + GUI_DEADLINE;
        loop {
            let text = std::fs::read_to_string(&log).unwrap_or_default();
            if let Some(status) = child.0.try_wait().expect("wait") {
                panic!("netedit quit on {name}: {status}\n{text}");
            }
            let loaded = text.contains("Parsing sumo-net from")
                && text.contains("done")
                && text.contains("loading additionals")
                && has_window(&display, &title);
            if loaded {
                break;
            }
            assert!(
                Instant::now() < deadline,
                "netedit did not show {title:?} in {GUI_DEADLINE:?}:\n{text}"
            );
            std::thread::sleep(Duration::from_millis(100));
        }
        let text = std::fs::read_to_string(&log).unwrap_or_default();
        assert!(!text.contains("Error"), "netedit on {name}:\n{text}");
        assert!(
            child.0.try_wait().expect("wait").is_none(),
            "netedit quit on {name}:\n{text}"
        );
    }
}
