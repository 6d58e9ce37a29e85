//! `gains design` and `gains check`: the closed-form design of section 3.4 and the check of its conditions.

use pvtol_station::control::Gains;

use crate::common::RunExt;

fn bin(args: &[&str]) -> std::process::Output {
    crate::common::bin().args(args).output().unwrap()
}

fn bin_ok(args: &[&str]) -> std::process::Output {
    crate::common::bin().args(args).run_ok()
}

fn rel_eq(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}

#[test]
fn design_output_meets_the_section_3_4_equalities_and_bounds() {
    let out = bin_ok(&[
        "gains",
        "design",
        "--kz2",
        "7",
        "--kt2",
        "5",
        "--kx2",
        "1.5",
        "--theta-max-deg",
        "15",
    ]);
    let g: Gains = toml::from_str(&String::from_utf8_lossy(&out.stdout)).unwrap();
    assert_eq!(
        (g.z.k2, g.theta.k2, g.x.k2),
        (7.0, 5.0, 1.5),
        "free gains as given"
    );
    // The paper's Table 1 vehicle, a = 2.5, and the design's default reference accelerations (0.1 m/s^2).
    let (m, grav, k1, iyy, a, th) = (0.380, 9.81, 0.1782, 18.57e-3, 2.5, 15f64.to_radians());
    let b_z = (a * th.cos() - 1.0) * grav - 0.1;
    let b_t = 2.0 * k1 * (a * m * grav) / 4.0 / iyy;
    let b_x = 0.1 + grav * th.tan();
    for (name, l, b) in [("z", g.z, b_z), ("theta", g.theta, b_t), ("x", g.x, b_x)] {
        assert!(rel_eq(l.k3, l.k1 * l.k1 / 4.0), "{name}: K3 = K1^2/4");
        assert!(
            l.k1 + l.k3 <= b * (1.0 + 1e-12),
            "{name}: K1 + K3 = {} > {b}",
            l.k1 + l.k3
        );
        assert!(
            rel_eq(l.k1 + l.k3, b),
            "{name}: the design sits on its bound"
        );
    }
    for l in [g.z, g.theta] {
        assert!(
            rel_eq(l.k3 * l.k3 / l.k4, (l.k1 * l.k1 / l.k2).powi(2) / 4.0),
            "linear zone critically damped"
        );
    }
    assert!(rel_eq(
        g.x.k1 + g.x.k3,
        (4.0 * g.x.k3 * g.x.k4).sqrt() / g.x.k2
    ));
}

#[test]
fn shipped_default_gains_are_the_default_design() {
    let out = bin_ok(&["gains", "design"]);
    let designed: Gains = toml::from_str(&String::from_utf8_lossy(&out.stdout)).unwrap();
    let shipped = pvtol_station::control::default_gains();
    for ((l, i, a), (_, _, b)) in designed.iter().zip(shipped.iter()) {
        assert!(rel_eq(a, b), "K{l}{i}: designed {a}, shipped {b}");
    }
    let out = bin_ok(&["gains", "check", "assets/gains.toml"]);
    let text = String::from_utf8_lossy(&out.stdout);
    // Nine of the XZ loops and nine of the 3-D loops (yaw, cross-track, roll), all held.
    assert_eq!(
        text.matches("held").count(),
        18,
        "eighteen conditions, all held:\n{text}"
    );
    assert!(!text.contains("VIOLATED"), "{text}");
    assert!(text.contains("[psi] Kp1 + Kp3 <= B_psi"), "{text}");
    assert!(text.contains("lambda0 = 0.3473 1/s"), "{text}");
}

#[test]
fn check_flags_a_violated_bound_and_names_it() {
    let dir = std::env::temp_dir().join(format!("pvtol-station-gains-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("hot.toml");
    // Kz1 + Kz3 = 20 > B_z = 14.08: the altitude loop can ask for more than u_max.
    let mut g = pvtol_station::control::default_gains();
    g.z.k1 = 8.0;
    g.z.k3 = 12.0;
    std::fs::write(&path, g.to_toml()).unwrap();
    let out = bin(&["gains", "check", path.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let line = stdout
        .lines()
        .find(|l| l.contains("Kz1 + Kz3 <= B_z"))
        .unwrap();
    assert!(
        line.contains("VIOLATED") && line.contains("20.000000000"),
        "{line}"
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("bound violated: Kz1 + Kz3 <= B_z"));
    // Kz3 = 12 is not Kz1^2 / 4 = 16 either: the saturated-zone equality is flagged too.
    assert!(
        stdout
            .lines()
            .any(|l| l.contains("Kz3 = Kz1^2 / 4") && l.contains("VIOLATED"))
    );
    // Other loops untouched.
    assert!(
        stdout
            .lines()
            .filter(|l| l.starts_with("  [x]"))
            .all(|l| l.contains("held"))
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn design_refuses_impossible_inputs_and_never_overwrites() {
    let out = bin(&["gains", "design", "--a", "1.0"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("B_z"));
    let out = bin(&["gains", "design", "--out", "assets/gains.toml"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("already exists"));
}

/// The XZ loops of the shipped design with 3-D loops whose yaw loop breaks `Kp1 + Kp3 <= B_psi` by 1e308.
fn with_yaw_gain_1e308(dir: &std::path::Path) -> std::path::PathBuf {
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/gains.toml"),
    )
    .unwrap();
    let path = dir.join("yaw-1e308.toml");
    let three_d = "[y]\nk1 = 1.5\nk2 = 1.0\nk3 = 0.5625\nk4 = 1.9\n[phi]\nk1 = 4.0\nk2 = 6.0\nk3 = 4.0\nk4 = 24.0\n\
                   [psi]\nk1 = 1e308\nk2 = 4.0\nk3 = 4.488\nk4 = 4.0\n";
    std::fs::write(&path, format!("{text}\n{three_d}")).unwrap();
    path
}

#[test]
fn the_3d_loops_are_held_to_their_conditions_wherever_the_xz_loops_are() {
    let dir = crate::common::scratch("gains-3d-certified");
    let g = with_yaw_gain_1e308(&dir);
    // gains check: an infinite side holds nothing, and no number is printed in 309 digits.
    let out = bin(&["gains", "check", g.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1), "{out:?}");
    let text = String::from_utf8_lossy(&out.stdout);
    for line in text.lines().filter(|l| l.contains("inf")) {
        assert!(line.contains("VIOLATED"), "{line}");
    }
    assert!(text.contains("1.000e308 <="), "{text}");
    assert!(!text.lines().any(|l| l.len() > 200), "{text}");
    // fly: flown as asked with a warning naming the broken condition, and bounded: ALIGN never ends, so
    // the flight stops at the mission's limit (its 160 s and 60 s a move or hold) with a failure.
    let out = bin(&["fly", "square3d", "--gains", g.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("warning: the gains") && err.contains("Kp1 + Kp3 <= B_psi does not hold"),
        "{err}"
    );
    assert!(
        err.contains("flew 760 s of mission time without reaching the end of its 160 s mission"),
        "{err}"
    );
    // A profile with those loops is refused before anything flies, as one with broken XZ loops is.
    std::fs::copy(&g, dir.join("bad.toml")).unwrap();
    let m = dir.join("m.toml");
    std::fs::write(
        &m,
        "[profiles]\nbad = \"bad.toml\"\n[switching]\n[[segment]]\nkind = \"waypoints\"\ngains = \"bad\"\n\
         points = [{ x = 0, y = 1, z = 1, hold_s = 1 }]\n",
    )
    .unwrap();
    let out = bin(&["fly", m.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("gain profile `bad`") && err.contains("Kp1 + Kp3 <= B_psi"),
        "{err}"
    );
}

#[test]
fn gains_design_writes_only_finite_positive_gains_and_its_3d_flags_need_with_3d() {
    let dir = crate::common::scratch("gains-design-bounds");
    for (args, expected) in [
        (
            vec!["--with-3d", "--kp2", "1e308"],
            "[psi] k4: expected a finite gain > 0, got inf",
        ),
        (
            vec!["--with-3d", "--kp2", "1e-320"],
            "[psi] k4: expected a finite gain > 0, got 0",
        ),
        (
            vec!["--kp2", "6"],
            "--kp2 is a free gain of the 3-D loops: it applies with --with-3d",
        ),
        (vec!["--ky2", "2"], "--ky2 is a free gain of the 3-D loops"),
    ] {
        let out_file = dir.join("g.toml");
        let mut all = vec!["gains", "design"];
        all.extend(&args);
        all.extend(["--out", out_file.to_str().unwrap()]);
        let out = bin(&all);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(expected), "{args:?}: {err}");
        assert!(!out_file.exists(), "{args:?}: a file was written");
    }
    let out = bin(&["gains", "design", "--with-3d", "--kp2", "6"]);
    assert!(out.status.success() && String::from_utf8_lossy(&out.stdout).contains("[psi]"));
}
