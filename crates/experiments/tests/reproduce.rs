//! `reproduce` end to end: every output is written, and the paper's claims
//! that the simulation confirms stay confirmed (numbers from
//! `metrics.json`, thresholds from the paper's wording).

use std::path::Path;

use impedance_experiments::reproduce::{reproduce, Options};

#[test]
fn reproduce_writes_everything_and_confirms_the_claims() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let out = std::env::temp_dir().join(format!("impedance-reproduce-{}", std::process::id()));
    let opts = Options {
        scenarios: root.join("scenarios/paper"),
        out: out.clone(),
        names: Vec::new(),
    };
    let m = reproduce(&opts, &|_, _| {}).expect("reproduce runs");
    for f in [
        "metrics.json",
        "report.md",
        "nullspace.png",
        "nullspace.svg",
        "nullspace-single.png",
        "nullspace-nofriction.csv",
        "nullspace-uncompensated.png",
        "nullspace-n2-uncompensated.csv",
        "damping-factorization-0.7-feedforward.csv",
        "damping-factorization-0.7.png",
        "damping-double-diag-0.3-1.0-0.3-nofriction.svg",
        "damping-factorization-0.3-1.0-0.3.csv",
    ] {
        assert!(out.join(f).is_file(), "{f} written");
    }
    assert!(m.experiments_runtime_s < 120.0);
    // Null space, on the primary runs (friction compensated by the
    // observer) and without friction: N1's Cartesian error is several times
    // N2's and N3's, which are of similar size; N1's null-space amplitude is
    // the lowest; the oscillation is sustained to the end of each phase.
    for variant in ["observer", "nofriction"] {
        for runs in ["phases", "single"] {
            let phases = m.nullspace[variant][runs].as_array().expect("phases");
            let get = |p: &str, key: &str| {
                phases
                    .iter()
                    .find(|x| x["projection"] == p)
                    .and_then(|x| x[key].as_f64())
                    .expect("phase")
            };
            let rms = |p: &str| get(p, "rms_cart_error_mm");
            let amp = |p: &str| get(p, "nullspace_amplitude_rad");
            let case = format!("{variant} {runs}: {phases:?}");
            assert!(rms("N1") > 5.0 * rms("N3").max(rms("N2")), "{case}");
            assert!(
                rms("N3") / rms("N2") < 3.0 && rms("N2") / rms("N3") < 3.0,
                "{case}"
            );
            assert!(amp("N1") <= amp("N3").min(amp("N2")), "{case}");
            for p in ["N1", "N2", "N3"] {
                assert!(get(p, "final_amplitude_rad") > 0.15, "{case}");
            }
            // Uncompensated, the friction stops the switched oscillation.
        }
    }
    let dead = m.nullspace["uncompensated"]["phases"]
        .as_array()
        .expect("phases");
    assert!(
        dead.iter()
            .all(|x| x["final_amplitude_rad"].as_f64().expect("amplitude") < 0.05),
        "{dead:?}"
    );
    // The periods of the projections alone are those of the linearised
    // closed loop (flexible plant) within 5 %.
    let single = m.nullspace["observer"]["single"]
        .as_array()
        .expect("single");
    for pred in &m.nullspace_modes {
        let measured = single
            .iter()
            .find(|x| x["projection"] == pred.projection.as_str())
            .and_then(|x| x["period_s"].as_f64())
            .expect("measured period");
        let predicted = pred.flexible.period_s;
        assert!(
            (measured / predicted - 1.0).abs() < 0.05,
            "{}: measured {measured} s, predicted {predicted} s",
            pred.projection
        );
    }
    // The friction observer removes most of the steady-state error that the
    // uncompensated friction leaves in the steps of Figs. 5-7.
    let ss_of = |comp: &str| {
        m.damping
            .iter()
            .filter(|d| d.friction && d.compensation == comp)
            .map(|d| d.step.steady_state_error_mm)
            .fold(0.0, f64::max)
    };
    assert!(
        ss_of("none") > 10.0 * ss_of("observer"),
        "{} vs {}",
        ss_of("none"),
        ss_of("observer")
    );
    // Damping, no friction: ξ = 0.3 on x overshoots by about 37 %, ξ = 1 on y
    // hardly at all, for both designs.
    for d in m.damping.iter().filter(|d| {
        (!d.friction || d.compensation == "observer") && d.experiment.contains("0.3-1.0-0.3")
    }) {
        match d.axis.as_str() {
            "x" => assert!((d.step.overshoot_pct - 37.2).abs() < 5.0, "{d:?}"),
            "y" => assert!(d.step.overshoot_pct < 2.0, "{d:?}"),
            _ => {}
        }
        // The disturbance on the other axes decays.
        assert!(
            d.step.final_cross_coupling_mm < 0.5 * d.step.max_cross_coupling_mm,
            "{d:?}"
        );
    }
    // Friction leaves a steady-state error that is absent without it.
    let ss = |friction: bool| {
        m.damping
            .iter()
            .filter(|d| d.friction == friction)
            .map(|d| d.step.steady_state_error_mm)
            .fold(0.0, f64::max)
    };
    assert!(ss(true) > 10.0 * ss(false), "{} vs {}", ss(true), ss(false));
    // Double diagonalization is exact on the rigid reduced model.
    for e in m
        .eigen
        .iter()
        .filter(|e| e.design == "double_diagonalization")
    {
        for mode in &e.rigid_reduced {
            assert!(
                (mode.xi_achieved - mode.xi_requested).abs() < 1e-4,
                "{mode:?}"
            );
        }
    }
    // The report states the setup the scenario files give, not a fixed text.
    let report = std::fs::read_to_string(out.join("report.md")).expect("report");
    let scenario = std::fs::read_to_string(root.join("scenarios/paper/nullspace.toml"))
        .expect("nullspace scenario");
    let table: toml::Table = scenario.parse().expect("TOML");
    let amplitude = table["controller"]["nullspace"]["amplitude"]
        .as_float()
        .expect("amplitude");
    assert!(
        report.contains(&format!("below that of a {amplitude} rad amplitude")),
        "report does not state the excitation limit {amplitude} rad"
    );
    let q0: Vec<String> = table["initial"]["q_deg"]
        .as_array()
        .expect("q_deg")
        .iter()
        .map(|x| format!("{}", x.as_float().expect("number")))
        .collect();
    assert!(
        report.contains(&format!("q₀ = ({})° (nullspace)", q0.join(", "))),
        "report does not state the null-space start pose"
    );
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn the_joint_stiffness_sweep_converges_to_the_rigid_design() {
    use impedance_experiments::reproduce::sweep_joint_stiffness;
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let out = std::env::temp_dir().join(format!("impedance-sweep-joint-{}", std::process::id()));
    let opts = Options {
        scenarios: root.join("scenarios/paper"),
        out: out.clone(),
        names: Vec::new(),
    };
    let points = sweep_joint_stiffness(&opts, &|_, _| {}).expect("sweep runs");
    for f in [
        "sweep-joint-stiffness.md",
        "sweep-joint-stiffness.json",
        "sweep-joint-stiffness.png",
    ] {
        assert!(out.join(f).is_file(), "{f} written");
    }
    for design in ["factorization", "double_diagonalization"] {
        let z: Vec<_> = points
            .iter()
            .filter(|p| p.design == design && p.axis == "z")
            .collect();
        // K × 0.5 … 32 and the rigid limit.
        assert_eq!(z.len(), 8, "{design}");
        let rigid = z.iter().find(|p| p.scale.is_none()).expect("rigid limit");
        // The linearised rigid loop is the design's; the double
        // diagonalization gives ξ exactly there.
        assert!((rigid.xi_linearised - rigid.xi_rigid).abs() < 1e-9);
        if design == "double_diagonalization" {
            assert!((rigid.xi_rigid - 0.3).abs() < 1e-4, "{rigid:?}");
        }
        // Stiffer joints lower the z overshoot step by step towards the
        // rigid limit's, which is within 2 points of ξ = 0.3's 37.2 %.
        let flexible: Vec<f64> = z
            .iter()
            .filter(|p| p.scale.is_some())
            .map(|p| p.overshoot_pct)
            .collect();
        assert!(
            flexible.windows(2).all(|w| w[1] < w[0]),
            "{design}: {flexible:?}"
        );
        assert!(
            flexible.iter().all(|o| *o > rigid.overshoot_pct),
            "{design}"
        );
        assert!((rigid.overshoot_pct - 37.2).abs() < 2.0, "{rigid:?}");
        assert!(
            flexible[1] - 37.2 > 5.0,
            "the robot file's K overshoots: {flexible:?}"
        );
    }
    std::fs::remove_dir_all(&out).ok();
}
