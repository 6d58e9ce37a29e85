//! A flight saved to `.rrd` through the Rerun SDK and read back through its dataframe API.

mod common;
use common::*;

use std::path::Path;

use pvtol_station::readback;
use pvtol_station::telemetry::SCALARS;

fn json(out: &std::process::Output) -> serde_json::Value {
    let text = String::from_utf8_lossy(&out.stdout);
    serde_json::from_str(text.trim()).unwrap_or_else(|e| {
        panic!(
            "not JSON ({e}): {text}\nstderr: {}",
            String::from_utf8_lossy(&out.stderr)
        )
    })
}

#[test]
fn saved_flight_holds_every_entity_per_tick_and_check_recomputes_the_rms() {
    let dir = scratch("ellipse");
    let rrd = dir.join("ellipse.rrd");
    let out = bin()
        .args(["fly", "missions/ellipse.toml", "--json", "--save"])
        .arg(&rrd)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let fly = json(&out);
    let ticks = fly["ticks"].as_u64().unwrap();
    assert_eq!(ticks, 24_001);

    let rec = readback::read(&rrd).unwrap();
    for (name, _) in SCALARS {
        let s = rec
            .temporal
            .get(*name)
            .unwrap_or_else(|| panic!("no {name} in the recording"));
        assert_eq!(s.t_ns.len() as u64, ticks, "{name}: samples");
        assert_eq!(s.values.len() as u64, ticks, "{name}: values");
        assert_eq!(
            s.t_ns[1] - s.t_ns[0],
            5_000_000,
            "{name}: one sample per 5 ms tick"
        );
    }
    assert_eq!(
        rec.temporal["world/drone"].t_ns.len() as u64,
        ticks,
        "drone pose per tick"
    );
    assert!(rec.temporal.contains_key("world/trail"));
    assert!(rec.temporal.contains_key("gains/z/k1") && rec.temporal.contains_key("events"));
    for s in ["world/reference", "world/waypoints"] {
        assert!(
            rec.static_entities.iter().any(|e| e == s),
            "{s} missing: {:?}",
            rec.static_entities
        );
    }
    // Decoded values are the flight's: the reference at t = 30 s is the paper's ellipse.
    let k = 6000;
    let t = rec.temporal["reference/x"].t_ns[k] as f64 * 1e-9;
    assert!((t - 30.0).abs() < 1e-12);
    assert!(
        (rec.temporal["reference/x"].values[k] - 3.0 * (std::f64::consts::PI * t / 60.0).sin())
            .abs()
            < 1e-12
    );
    assert!(
        (rec.temporal["reference/z"].values[k] - (1.5 - (std::f64::consts::PI * t / 60.0).cos()))
            .abs()
            < 1e-12
    );
    assert_eq!(rec.static_scalars.get("mission/settle_time_s"), Some(&5.0));

    let out = bin().args(["check", "--json"]).arg(&rrd).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let check = json(&out);
    for field in [
        "rms_position_error_m",
        "max_position_error_m",
        "max_abs_theta_deg",
        "max_u_n",
        "thrust_impulse_ns",
    ] {
        let (a, b) = (fly[field].as_f64().unwrap(), check[field].as_f64().unwrap());
        assert!(
            (a - b).abs() <= 1e-9 * a.abs(),
            "{field}: fly {a} vs check {b}"
        );
    }

    // Bounds: a tight bound fails with exit 1 and names the metric.
    let out = bin()
        .args(["check", "--max-rms-m", "1e-6"])
        .arg(&rrd)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("RMS position error"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = bin()
        .args([
            "check",
            "--max-rms-m",
            "0.01",
            "--max-theta-deg",
            "12",
            "--max-saturation",
            "0",
        ])
        .arg(&rrd)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    // A recording is never overwritten.
    let before = std::fs::metadata(&rrd).unwrap().len();
    let out = bin()
        .args(["fly", "missions/hover.toml", "--save"])
        .arg(&rrd)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("already exists"));
    assert_eq!(std::fs::metadata(&rrd).unwrap().len(), before);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn check_rejects_files_that_are_not_recordings() {
    let dir = scratch("bad-rrd");
    let bad = dir.join("bad.rrd");
    std::fs::write(&bad, b"this is not an rrd file").unwrap();
    let out = bin().arg("check").arg(&bad).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.rrd") && err.contains("not a readable Rerun recording"),
        "{err}"
    );
    let missing = readback::read(Path::new("/nonexistent/x.rrd")).unwrap_err();
    assert!(missing.to_string().contains("no such recording"));
    let _ = std::fs::remove_dir_all(&dir);
}
