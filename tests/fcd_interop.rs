//! FCD traces written by real SUMO: our reader agrees with SUMO's own `sumolib`, SUMO's
//! `traceExporter.py` converts the same trace, and `fcd-summary` writes the table, CSV,
//! JSON and two pictures whose numbers agree with sumolib-computed ones. Cut and broken
//! traces give a warning or a clear error, never a panic.
mod common;

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use traco_sumo::fcd::FcdReader;

const ATTRIBUTES: &str =
    "x,y,angle,speed,pos,lane,posLat,acceleration,accelerationLat,signals,odometer";

const ROUTES: &str = r#"<routes>
    <route id="we" edges="w_in e_out"/>
    <route id="sn" edges="s_in n_out"/>
    <route id="nw" edges="n_in w_out"/>
    <flow id="east" route="we" type="agent" begin="0" end="12" period="3" departSpeed="max"/>
    <flow id="north" route="sn" type="agent" begin="1" end="12" period="4"/>
    <flow id="west" route="nw" type="agent" begin="2" end="12" period="5"/>
    <vehicle id="stopper" route="we" type="agent" depart="4">
        <stop lane="w_in_0" endPos="40" duration="3"/>
    </vehicle>
</routes>
"#;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Runs plain `sumo` on the intersection scenario with SUMO-driven cars; returns the trace.
fn sumo_trace(dir: &Path) -> PathBuf {
    let routes = dir.join("cars.rou.xml");
    std::fs::write(&routes, ROUTES).unwrap();
    let trace = dir.join("run.fcd.xml");
    let out = Command::new(common::sumo_binary())
        .arg("-c")
        .arg(root().join("sumo_nets/intersection.sumocfg"))
        .arg("-r")
        .arg(&routes)
        .arg("--fcd-output")
        .arg(&trace)
        .args(["--fcd-output.attributes", ATTRIBUTES])
        .args([
            "--lateral-resolution",
            "0.8",
            "--end",
            "40",
            "--no-step-log",
        ])
        .env("SUMO_HOME", "/usr/share/sumo")
        .output()
        .expect("sumo runs");
    assert!(
        out.status.success(),
        "sumo failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    trace
}

fn python(script: &str, args: &[&Path]) -> String {
    let out = Command::new("python3")
        .arg("-c")
        .arg(script)
        .args(args)
        .env("SUMO_HOME", "/usr/share/sumo")
        .env("PYTHONPATH", "/usr/share/sumo/tools")
        .output()
        .expect("python3 runs");
    assert!(
        out.status.success(),
        "python failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// What sumolib sees: timesteps, and per vehicle: records, first, last, stops (the same
/// rule as ours, written independently: below 0.1 m/s from first slow sample to the
/// first fast one or the last sample, at least 1 s).
const SUMOLIB: &str = r#"
import sys, json, sumolib
path = sys.argv[1]
times = [float(t.time) for t in sumolib.xml.parse_fast(path, 'timestep', ['time'])]
cars = {}
for step, v in sumolib.xml.parse_fast_nested(path, 'timestep', ['time'], 'vehicle', ['id', 'speed']):
    t = float(step.time)
    c = cars.setdefault(v.id, {'n': 0, 'first': t, 'last': t, 'stops': 0, 'slow': None, 'done': False})
    c['n'] += 1
    c['last'] = t
    if float(v.speed) < 0.1:
        if c['slow'] is None:
            c['slow'] = t
        if not c['done'] and t - c['slow'] >= 1.0 - 1e-9:
            c['stops'] += 1
            c['done'] = True
    else:
        if c['slow'] is not None and not c['done'] and t - c['slow'] >= 1.0 - 1e-9:
            c['stops'] += 1
        c['slow'] = None
        c['done'] = False
print(json.dumps({'times': times, 'cars': {k: [c['n'], c['first'], c['last'], c['stops']] for k, c in cars.items()}}))
"#;

struct Sumolib {
    times: Vec<f64>,
    /// id -> (records, first, last, stops)
    cars: BTreeMap<String, (u64, f64, f64, u64)>,
}

fn sumolib_view(trace: &Path) -> Sumolib {
    let v: serde_json::Value = serde_json::from_str(&python(SUMOLIB, &[trace])).unwrap();
    let times = v["times"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t.as_f64().unwrap())
        .collect();
    let cars = v["cars"]
        .as_object()
        .unwrap()
        .iter()
        .map(|(id, c)| {
            let c = c.as_array().unwrap();
            (
                id.clone(),
                (
                    c[0].as_u64().unwrap(),
                    c[1].as_f64().unwrap(),
                    c[2].as_f64().unwrap(),
                    c[3].as_u64().unwrap(),
                ),
            )
        })
        .collect();
    Sumolib { times, cars }
}

fn summary_cmd(args: &[&std::ffi::OsStr]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_traco-sumo"))
        .arg("fcd-summary")
        .args(args)
        .output()
        .unwrap()
}

fn parse_csv(text: &str) -> BTreeMap<String, BTreeMap<String, String>> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    lines
        .map(|l| {
            let row: BTreeMap<String, String> = header
                .iter()
                .zip(l.split(','))
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect();
            (row["id"].clone(), row)
        })
        .collect()
}

#[test]
fn our_reader_and_sumolib_see_the_same_timesteps_and_vehicles() {
    let tmp = tempfile::tempdir().unwrap();
    let trace = sumo_trace(tmp.path());
    let theirs = sumolib_view(&trace);
    let mut reader = FcdReader::open(&trace).unwrap();
    let mut times = Vec::new();
    let mut records: BTreeMap<String, u64> = BTreeMap::new();
    let mut pos_lat_seen = false;
    while let Some(step) = reader.next_timestep().unwrap() {
        times.push(step.time);
        for v in step.vehicles() {
            *records.entry(v.id.clone()).or_default() += 1;
            assert!(
                v.x.is_some() && v.speed.is_some() && v.odometer.is_some(),
                "{v:?}"
            );
            pos_lat_seen |= v.pos_lat.is_some();
        }
    }
    assert!(pos_lat_seen, "posLat was asked for and must be read");
    assert_eq!(times.len(), theirs.times.len());
    assert!(times.len() >= 400, "{} timesteps", times.len());
    assert_eq!(times, theirs.times);
    assert_eq!(records.len(), theirs.cars.len());
    assert!(records.len() >= 10, "{} vehicles", records.len());
    for (id, (n, ..)) in &theirs.cars {
        assert_eq!(records.get(id), Some(n), "records of {id}");
    }
    assert!(reader
        .header()
        .net_file
        .as_deref()
        .is_some_and(|n| n.ends_with("intersection.net.xml")));
}

#[test]
fn sumo_trace_exporter_converts_the_trace() {
    let tmp = tempfile::tempdir().unwrap();
    let trace = sumo_trace(tmp.path());
    let gps = tmp.path().join("trace.gpsdat");
    let kml = tmp.path().join("trace.kml");
    let out = Command::new("python3")
        .arg("/usr/share/sumo/tools/traceExporter.py")
        .arg("--fcd-input")
        .arg(&trace)
        .arg("--net-input")
        .arg(root().join("sumo_nets/intersection.net.xml"))
        .arg("--gpsdat-output")
        .arg(&gps)
        .arg("--kml-output")
        .arg(&kml)
        .env("SUMO_HOME", "/usr/share/sumo")
        .env("PYTHONPATH", "/usr/share/sumo/tools")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "traceExporter failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    // One gpsdat line per vehicle record, the same count our reader finds.
    let ours: usize = FcdReader::open(&trace)
        .unwrap()
        .map(|s| s.unwrap().vehicles().count())
        .sum();
    let lines = std::fs::read_to_string(&gps).unwrap().lines().count();
    assert_eq!(lines, ours);
    assert!(std::fs::read_to_string(&kml).unwrap().contains("<kml"));
}

/// Distinct colours in a PNG, and its size.
fn png_colours(path: &Path) -> (usize, u32, u32) {
    let img = image::open(path).unwrap().to_rgb8();
    let colours: std::collections::BTreeSet<[u8; 3]> = img.pixels().map(|p| p.0).collect();
    (colours.len(), img.width(), img.height())
}

#[test]
fn fcd_summary_agrees_with_sumolib_and_draws_two_pictures() {
    let tmp = tempfile::tempdir().unwrap();
    let trace = sumo_trace(tmp.path());
    let theirs = sumolib_view(&trace);
    let out_dir = tmp.path().join("summary");
    let out = summary_cmd(&[trace.as_os_str(), "--out".as_ref(), out_dir.as_os_str()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains(&format!("{} vehicles", theirs.cars.len())),
        "{stdout}"
    );
    assert!(
        stdout.contains("over the net"),
        "the net is found from the header: {stdout}"
    );

    let rows = parse_csv(&std::fs::read_to_string(out_dir.join("summary.csv")).unwrap());
    assert_eq!(rows.len(), theirs.cars.len());
    for (id, (n, first, last, stops)) in &theirs.cars {
        let row = &rows[id];
        assert_eq!(row["observations"], n.to_string(), "{id}");
        let tt: f64 = row["travel_time"].parse().unwrap();
        assert!(
            (tt - (last - first)).abs() < 1e-6,
            "{id}: {tt} vs {}",
            last - first
        );
        assert_eq!(row["stops"], stops.to_string(), "{id}");
        assert_eq!(row["distance_source"], "odometer");
    }
    // The stopper waits 3 s at its stop: one stop, found by both.
    assert_eq!(theirs.cars["stopper"].3, 1);
    assert_eq!(rows["stopper"]["stops"], "1");

    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(
        json["totals"]["timesteps"].as_u64(),
        Some(theirs.times.len() as u64)
    );
    assert!(json["warning"].is_null());

    for name in ["trajectories.png", "time_space.png"] {
        let (colours, w, h) = png_colours(&out_dir.join(name));
        assert!(w >= 300 && h >= 200, "{name}: {w}x{h}");
        // Lanes, background, text and many fading or speed colours.
        assert!(colours > 30, "{name}: only {colours} colours");
    }
}

#[test]
fn a_cut_trace_is_summarised_with_a_warning_and_strict_fails() {
    let tmp = tempfile::tempdir().unwrap();
    let trace = sumo_trace(tmp.path());
    let full = std::fs::read(&trace).unwrap();
    let cut = tmp.path().join("cut.fcd.xml");
    std::fs::write(&cut, &full[..full.len() * 6 / 10]).unwrap();
    let complete = FcdReader::open(&cut)
        .unwrap()
        .take_while(|s| s.is_ok())
        .count();

    let out_dir = tmp.path().join("cut");
    let out = summary_cmd(&[cut.as_os_str(), "--out".as_ref(), out_dir.as_os_str()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("warning") && stderr.contains("ends early"),
        "{stderr}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(json["totals"]["timesteps"].as_u64(), Some(complete as u64));
    assert!(json["warning"].as_str().unwrap().contains("line"));

    let strict = summary_cmd(&[
        cut.as_os_str(),
        "--strict".as_ref(),
        "--out".as_ref(),
        tmp.path().join("strict").as_os_str(),
    ]);
    assert_eq!(strict.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&strict.stderr).contains("cut.fcd.xml"));
}

#[test]
fn broken_xml_and_a_wrong_file_are_clear_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let trace = sumo_trace(tmp.path());
    let text = std::fs::read_to_string(&trace).unwrap();
    let broken = tmp.path().join("broken.fcd.xml");
    let at = text.find("<timestep time=\"5.00\">").unwrap();
    let line = text[..at].matches('\n').count() + 1;
    std::fs::write(
        &broken,
        format!(
            "{}<timestep time=\"5.00\" x=>{}",
            &text[..at],
            &text[at + 22..]
        ),
    )
    .unwrap();
    let out = summary_cmd(&[broken.as_os_str(), "--out".as_ref(), "-".as_ref()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("broken.fcd.xml") && stderr.contains(&format!("line {line}")),
        "expected line {line}: {stderr}"
    );

    let net = root().join("sumo_nets/intersection.net.xml");
    let out = summary_cmd(&[net.as_os_str(), "--out".as_ref(), "-".as_ref()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr.contains("not an FCD trace"), "{stderr}");
}

#[test]
fn gzip_from_stdin_to_csv_on_stdout() {
    let tmp = tempfile::tempdir().unwrap();
    let trace = sumo_trace(tmp.path());
    let from_file = summary_cmd(&[trace.as_os_str(), "--out".as_ref(), "-".as_ref()]);
    assert!(from_file.status.success());

    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    gz.write_all(&std::fs::read(&trace).unwrap()).unwrap();
    let gz = gz.finish().unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_traco-sumo"))
        .args(["fcd-summary", "-", "--out", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child.stdin.take().unwrap().write_all(&gz).unwrap();
    let piped = child.wait_with_output().unwrap();
    assert!(
        piped.status.success(),
        "{}",
        String::from_utf8_lossy(&piped.stderr)
    );
    assert_eq!(
        String::from_utf8_lossy(&piped.stdout),
        String::from_utf8_lossy(&from_file.stdout)
    );
    assert!(String::from_utf8_lossy(&piped.stdout).starts_with("id,kind,type,"));
}
