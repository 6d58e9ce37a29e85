//! Speed of the controller tick, the physics step, whole 120 s ellipse missions (1 ms physics, 200 Hz
//! control), and the recording of such a mission written (`fly --save`), read back (`check`) and re-flown
//! and compared signal by signal (`check --refly`).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use pvtol_station::control::Controller;
use pvtol_station::control::default_gains;
use pvtol_station::metrics::MetricsAccumulator;
use pvtol_station::mission::Mission;
use pvtol_station::model::{self, Plant};
use pvtol_station::params::{ControlSettings, PhysicalParams};
use pvtol_station::runner::{IdealOptions, LinkOptions, fly_ideal, fly_link};
use pvtol_station::sim::ideal::IdealFlight;
use pvtol_station::telemetry::Targets;
use pvtol_station::tune::{self, TuneModel, TuneSettings};
use pvtol_station::{readback, refly};

fn ellipse() -> Mission {
    mission("ellipse.toml")
}

fn benches(c: &mut Criterion) {
    let m = ellipse();
    let mut ctrl = Controller::new(
        default_gains(),
        PhysicalParams::default(),
        ControlSettings::default(),
    );
    let state = model::State::new(0.1, 0.9, 0.02, 0.1, -0.05, 0.01);
    let r = m.reference(17.0);
    c.bench_function("controller tick", |b| {
        b.iter(|| black_box(ctrl.tick(black_box(&state), black_box(&r))))
    });

    let mut plant = Plant::new(PhysicalParams::default(), model::state_at_rest(0.0, 1.0));
    let rotors = model::mix(&PhysicalParams::default(), 3.8, 0.001).rotors;
    c.bench_function("physics step (RK4, 1 ms)", |b| {
        b.iter(|| plant.step(black_box(&rotors), 1e-3))
    });

    let mut g = c.benchmark_group("ellipse mission 120 s");
    g.sample_size(20);
    g.bench_function("without recording", |b| {
        b.iter(|| {
            let mut acc = MetricsAccumulator::new(m.settle_time_s);
            IdealFlight::new(&m, default_gains()).run(&mut acc);
            black_box(acc.summary())
        })
    });
    // 3-D: the same lap in the vertical plane at 45 degrees (the 3-D loops and the heading frame).
    let m45 = mission("ellipse45.toml");
    g.bench_function("at 45 deg (3-D, without recording)", |b| {
        b.iter(|| {
            let mut acc = MetricsAccumulator::for_mission(&m45, &default_gains());
            IdealFlight::new(&m45, default_gains()).run(&mut acc);
            black_box(acc.summary())
        })
    });
    let dir = std::env::temp_dir().join(format!("pvtol-station-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    g.finish();

    // What `gains tune` pays per candidate: one flight of the arrival mission, scored.
    let arrival = mission("positioning-arrival.toml");
    let mut g = c.benchmark_group("tune: one flight of positioning-arrival");
    g.sample_size(10);
    for (name, model) in [
        ("ideal model", TuneModel::Ideal),
        ("emulated AR.Drone", TuneModel::Emulator),
    ] {
        let s = TuneSettings {
            model,
            seeds: 1,
            ..Default::default()
        };
        g.bench_function(name, |b| {
            b.iter(|| black_box(tune::score(&arrival, default_gains(), &s).unwrap()))
        });
    }
    g.finish();

    // A recording written, read back by `check`, and re-flown by `check --refly`, in one run, so that the
    // three figures compare on the same machine state.
    let mut g = c.benchmark_group("recording of the 120 s ellipse: write, check, check --refly");
    g.sample_size(10);
    for (name, model) in [("ideal", None), ("emulated AR.Drone, 10 % loss", Some(0.1))] {
        let rrd = dir.join(format!("refly-{}.rrd", model.is_some()));
        let fly = |rrd: &std::path::Path| {
            let _ = std::fs::remove_file(rrd);
            let targets = Targets {
                save: Some(rrd.to_owned()),
                connect: None,
            };
            match model {
                None => {
                    fly_ideal(
                        &m,
                        default_gains(),
                        &IdealOptions::default(),
                        Some(&targets),
                        &mut (),
                    )
                    .unwrap();
                }
                Some(loss) => {
                    let mut opts = LinkOptions {
                        link_seed: 3,
                        ..Default::default()
                    };
                    opts.faults.loss = loss;
                    fly_link(&m, default_gains(), &opts, Some(&targets)).unwrap();
                }
            }
        };
        g.bench_function(format!("{name}: write (fly --save)"), |b| {
            b.iter(|| fly(&rrd))
        });
        fly(&rrd);
        g.bench_function(format!("{name}: check (read back, metrics)"), |b| {
            b.iter(|| {
                let rec = readback::read(&rrd).unwrap();
                black_box(rec.summary(&rrd, None).unwrap())
            })
        });
        g.bench_function(format!("{name}: check --refly"), |b| {
            b.iter(|| {
                let rec = readback::read(&rrd).unwrap();
                let r = refly::refly(&rec, &rrd, None).unwrap();
                let devs = refly::compare(&refly::Signals::of_recording(&rec), &r.signals, 0.0);
                assert!(refly::first_departure(&devs).is_none());
                black_box(devs)
            })
        });
    }
    g.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(flight, benches);
criterion_main!(flight);

/// A shipped mission (built into the program), by its file name.
fn mission(file: &str) -> pvtol_station::mission::Mission {
    let name = file.trim_end_matches(".toml");
    pvtol_station::mission::Mission::load(std::path::Path::new(name)).expect("a built-in mission")
}
