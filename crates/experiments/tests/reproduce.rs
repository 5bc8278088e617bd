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
        "damping-factorization-0.7.png",
        "damping-double-diag-0.3-1.0-0.3-nofriction.svg",
        "damping-factorization-0.3-1.0-0.3.csv",
    ] {
        assert!(out.join(f).is_file(), "{f} written");
    }
    assert!(m.experiments_runtime_s < 120.0);
    // Null space, no friction: N1's Cartesian error is several times N2's
    // and N3's, which are of similar size.
    let phases = m.nullspace["phases"].as_array().expect("phases");
    let rms = |p: &str| {
        phases
            .iter()
            .find(|x| x["projection"] == p)
            .and_then(|x| x["rms_cart_error_mm"].as_f64())
            .expect("phase")
    };
    assert!(rms("N1") > 5.0 * rms("N3").max(rms("N2")), "{phases:?}");
    assert!(rms("N3") / rms("N2") < 3.0 && rms("N2") / rms("N3") < 3.0);
    // Damping, no friction: ξ = 0.3 on x overshoots by about 37 %, ξ = 1 on y
    // hardly at all, for both designs.
    for d in m
        .damping
        .iter()
        .filter(|d| !d.friction && d.experiment.contains("0.3-1.0-0.3"))
    {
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
