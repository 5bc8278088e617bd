//! `report.md`: each claim of the paper beside the measured number and a
//! verdict, with the figures embedded.

use std::fmt::Write;

use crate::metrics::{overshoot_from_xi, PhaseMetrics};
use crate::reproduce::{DampingMetrics, Metrics};

fn phases(v: &serde_json::Value, key: &str) -> Vec<PhaseMetrics> {
    v.get(key)
        .and_then(|p| serde_json::from_value::<Vec<serde_json::Value>>(p.clone()).ok())
        .map(|list| {
            list.into_iter()
                .filter_map(|x| {
                    Some(PhaseMetrics {
                        projection: x.get("projection")?.as_str()?.to_string(),
                        window_s: [
                            x.get("window_s")?.get(0)?.as_f64()?,
                            x.get("window_s")?.get(1)?.as_f64()?,
                        ],
                        max_cart_error_mm: x.get("max_cart_error_mm")?.as_f64()?,
                        rms_cart_error_mm: x.get("rms_cart_error_mm")?.as_f64()?,
                        nullspace_amplitude_rad: x.get("nullspace_amplitude_rad")?.as_f64()?,
                        period_s: x.get("period_s").and_then(|p| p.as_f64()),
                    })
                })
                .collect()
        })
        .unwrap_or_default()
}

fn find<'a>(ps: &'a [PhaseMetrics], p: &str) -> Option<&'a PhaseMetrics> {
    ps.iter().find(|x| x.projection == p)
}

fn verdict(ok: bool) -> &'static str {
    if ok {
        "**confirmed**"
    } else {
        "**not confirmed**"
    }
}

fn nullspace_claims(md: &mut String, label: &str, ps: &[PhaseMetrics]) {
    let (Some(n1), Some(n2), Some(n3)) = (find(ps, "N1"), find(ps, "N2"), find(ps, "N3")) else {
        return;
    };
    let ratio = n1.rms_cart_error_mm / n2.rms_cart_error_mm.max(n3.rms_cart_error_mm);
    let _ = writeln!(
        md,
        "| {label}: with N1 the Cartesian error is considerably larger than with N2 and N3 | RMS ‖e_x‖: N1 {:.2} mm, N3 {:.2} mm, N2 {:.2} mm (max {:.2} / {:.2} / {:.2} mm); N1 / max(N2, N3) = {:.1} | {} |",
        n1.rms_cart_error_mm, n3.rms_cart_error_mm, n2.rms_cart_error_mm,
        n1.max_cart_error_mm, n3.max_cart_error_mm, n2.max_cart_error_mm, ratio,
        verdict(ratio > 2.0)
    );
    let r23 = n2.rms_cart_error_mm.max(n3.rms_cart_error_mm)
        / n2.rms_cart_error_mm.min(n3.rms_cart_error_mm).max(1e-12);
    let _ = writeln!(
        md,
        "| {label}: N2 and N3 give errors of similar magnitude | RMS ratio N2 : N3 = {:.2} (within a factor 3 counts as similar) | {} |",
        n2.rms_cart_error_mm / n3.rms_cart_error_mm.max(1e-12),
        verdict(r23 < 3.0)
    );
    let lowest =
        n1.nullspace_amplitude_rad <= n2.nullspace_amplitude_rad.min(n3.nullspace_amplitude_rad);
    let _ = writeln!(
        md,
        "| {label}: the null-space amplitude is lowest with N1 | max ‖V(q − q_N)‖: N1 {:.3} rad, N3 {:.3} rad, N2 {:.3} rad | {} |",
        n1.nullspace_amplitude_rad, n3.nullspace_amplitude_rad, n2.nullspace_amplitude_rad,
        verdict(lowest)
    );
    let per = |p: &PhaseMetrics| p.period_s.map_or("–".to_string(), |x| format!("{x:.2} s"));
    let periods: Vec<f64> = [n1, n3, n2].iter().filter_map(|p| p.period_s).collect();
    let spread = if periods.len() == 3 {
        let (lo, hi) = periods
            .iter()
            .fold((f64::INFINITY, 0.0_f64), |(a, b), x| (a.min(*x), b.max(*x)));
        (hi - lo) / lo
    } else {
        f64::NAN
    };
    let _ = writeln!(
        md,
        "| {label}: the oscillation periods differ slightly | N1 {}, N3 {}, N2 {} (spread {:.0} %) | {} |",
        per(n1), per(n3), per(n2), 100.0 * spread,
        verdict(spread > 0.005 && spread < 0.5)
    );
}

fn damping_rows<'a>(m: &'a Metrics, experiment: &str, friction: bool) -> Vec<&'a DampingMetrics> {
    m.damping
        .iter()
        .filter(|d| d.experiment == experiment && d.friction == friction)
        .collect()
}

fn rows_xi(rows: &[&DampingMetrics]) -> [f64; 3] {
    let mut xi = [0.7; 3];
    for r in rows {
        let k = match r.axis.as_str() {
            "x" => 0,
            "y" => 1,
            _ => 2,
        };
        xi[k] = r.xi_requested;
    }
    xi
}

/// The flexible-plant damping ratio of the mode labelled `axis` for the
/// design and translational ξ of a damping run, from `metrics.eigen`.
fn flexible_xi(m: &Metrics, design: &str, xi: &[f64; 3], axis: &str) -> Option<f64> {
    m.eigen
        .iter()
        .find(|e| e.design == design && (0..3).all(|k| (e.xi_requested[k] - xi[k]).abs() < 1e-9))
        .and_then(|e| e.flexible.iter().find(|mr| mr.axis == axis))
        .map(|mr| mr.xi_achieved)
}

fn friction_table(md: &mut String, label: &str, ps: &[PhaseMetrics]) {
    for p in ps {
        let _ = writeln!(
            md,
            "| {label} | {} | {:.2} | {:.2} | {:.3} | {} |",
            p.projection,
            p.rms_cart_error_mm,
            p.max_cart_error_mm,
            p.nullspace_amplitude_rad,
            p.period_s.map_or("–".to_string(), |x| format!("{x:.2} s"))
        );
    }
}

/// The report text.
pub fn report(m: &Metrics) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "# Reproduction of the paper's experiments\n");
    let _ = writeln!(
        md,
        "Albu-Schäffer, Ott, Frese, Hirzinger: *Cartesian Impedance Control of Redundant Robots: Recent Results with the DLR-Light-Weight-Arms* (ICRA 2003), Figs. 3–7, re-created in simulation on the LWR-like arm of `robots/lwr/` (flexible joints, motor inertia, the joint torque loop (3) at 3 kHz, the Cartesian controller at 1 kHz, motor friction). The joint stiffness, damping and torque-loop gains of that arm are assumptions (see `robots/lwr/lwr.toml`): the numbers below are those of this simulated arm, not of DLR's robot.\n"
    );
    let _ = writeln!(
        md,
        "Generated by `impedance reproduce`; simulations {:.1} s of wall time, {:.1} s in all ({} runs).\n",
        m.experiments_runtime_s,
        m.runtime_s,
        m.runs.len()
    );
    // Claims.
    let _ = writeln!(md, "## The paper's claims\n");
    let _ = writeln!(md, "| claim | measured | verdict |\n| --- | --- | --- |");
    let ns = &m.nullspace;
    let sw = phases(ns, "phases");
    let single = phases(ns, "single");
    nullspace_claims(&mut md, "null space, switched online", &sw);
    nullspace_claims(&mut md, "null space, each projection alone", &single);
    for (exp, fig) in [
        ("damping-factorization-0.7", "Fig. 5"),
        ("damping-factorization-0.3-1.0-0.3", "Fig. 6"),
        ("damping-double-diag-0.3-1.0-0.3", "Fig. 7"),
    ] {
        let rows = damping_rows(m, exp, false);
        if rows.is_empty() {
            continue;
        }
        let mut parts = Vec::new();
        let mut ok = true;
        let mut explained = true;
        for r in &rows {
            let expect = 100.0 * overshoot_from_xi(r.xi_requested);
            // Consistent: within 8 points of overshoot of the second-order
            // value of the requested ξ.
            let consistent = (r.step.overshoot_pct - expect).abs() <= 8.0;
            ok &= consistent;
            // Otherwise: does the flexible-plant eigenvalue analysis predict it?
            let flex = flexible_xi(m, &r.design, &rows_xi(&rows), &r.axis);
            if !consistent {
                explained &= flex.is_some_and(|x| (x - r.step.xi_estimated).abs() < 0.05);
            }
            parts.push(format!(
                "{}: ξ = {} → overshoot {:.1} % (ideal {:.1} %), ξ est. {:.2}{}",
                r.axis,
                r.xi_requested,
                r.step.overshoot_pct,
                expect,
                r.step.xi_estimated,
                flex.map_or(String::new(), |x| format!(
                    " (flexible-plant eigenvalues: {x:.2})"
                ))
            ));
        }
        let v = if ok {
            verdict(true).to_string()
        } else if explained {
            "**partly**: the deviating axis matches the damping the linearised flexible-joint loop predicts; on the rigid reduced model (4) the design is exact (see the eigenvalue table)".to_string()
        } else {
            verdict(false).to_string()
        };
        let _ = writeln!(
            md,
            "| {fig}, {}: the step responses match the requested damping (ξ = 0.3 ≈ 37 % overshoot, ξ = 1 none) | no friction: {} | {v} |",
            rows[0].design.replace('_', " "),
            parts.join("; "),
        );
        let cross: Vec<String> = rows
            .iter()
            .map(|r| {
                format!(
                    "{}: peak {:.1} mm → {:.2} mm",
                    r.axis, r.step.max_cross_coupling_mm, r.step.final_cross_coupling_mm
                )
            })
            .collect();
        let decays = rows.iter().all(|r| {
            r.step.max_cross_coupling_mm > 0.05
                && r.step.final_cross_coupling_mm < 0.5 * r.step.max_cross_coupling_mm
        });
        let _ = writeln!(
            md,
            "| {fig}: a step excites the other axes, but the disturbance is rejected | peak and final motion of the other two axes: {} | {} |",
            cross.join("; "),
            verdict(decays)
        );
        let fr = damping_rows(m, exp, true);
        if !fr.is_empty() {
            let ss_f: f64 = fr
                .iter()
                .map(|r| r.step.steady_state_error_mm)
                .fold(0.0, f64::max);
            let ss_n: f64 = rows
                .iter()
                .map(|r| r.step.steady_state_error_mm)
                .fold(0.0, f64::max);
            let _ = writeln!(
                md,
                "| {fig}: small steady-state errors come from uncompensated Coulomb friction | largest steady-state error: {ss_f:.2} mm with friction, {ss_n:.3} mm without | {} |",
                verdict(ss_f > 2.0 * ss_n && ss_f > 0.05)
            );
        }
    }
    // The null space with the arm's motor friction.
    let swf = phases(ns, "phases_friction");
    let sf = phases(ns, "single_friction");
    if !swf.is_empty() || !sf.is_empty() {
        let _ = writeln!(
            md,
            "\nThe null-space claims above are checked without motor friction: the LWR-like arm's motor friction, which the torque loop reduces only by 1 + K_T and which DLR compensated by a feed-forward term, damps the null-space oscillation until it dies (the injected energy of d_N grows with the square of the amplitude, the Coulomb losses only linearly). With that friction and no compensation:\n"
        );
        let _ = writeln!(md, "| run | projection | RMS ‖e_x‖ [mm] | max ‖e_x‖ [mm] | max ‖V(q − q_N)‖ [rad] | period |\n| --- | --- | --- | --- | --- | --- |");
        friction_table(&mut md, "switched online", &swf);
        friction_table(&mut md, "alone", &sf);
    }
    // Eigen.
    if !m.eigen.is_empty() {
        let _ = writeln!(md, "\n## Damping ratios of the linearised closed loop\n");
        let _ = writeln!(
            md,
            "At the start pose, the six Cartesian modes of the closed loop linearised (a) on the rigid reduced model (4) and (b) on the flexible-joint model with the torque loop (friction left out). Each mode is labelled by the axis holding most of its elastic energy. The paper states that factorization gives ratios \"very close to the desired one\"; double diagonalization gives them exactly on (a).\n"
        );
        let _ = writeln!(md, "| design | ξ requested (x, y, z, roll, pitch, yaw) | mode (axis, Hz) | ξ requested | ξ (a) rigid reduced | ξ (b) flexible |\n| --- | --- | --- | --- | --- | --- |");
        for e in &m.eigen {
            for (a, b) in e.rigid_reduced.iter().zip(&e.flexible) {
                let _ = writeln!(
                    md,
                    "| {} | {:?} | {} ({:.0} %), {:.2} Hz | {} | {:.3} | {:.3} |",
                    e.design.replace('_', " "),
                    e.xi_requested,
                    a.axis,
                    100.0 * a.axis_share,
                    a.frequency_hz,
                    a.xi_requested,
                    a.xi_achieved,
                    b.xi_achieved
                );
            }
        }
    }
    // Figures.
    let _ = writeln!(md, "\n## Figures\n");
    let figs = [
        ("nullspace-nofriction", "Figs. 3 and 4: Cartesian error and projected joint error, projections switched online N1 → N3 → N2 (no motor friction)."),
        ("nullspace-single", "The same, each projection alone from the same start (no motor friction)."),
        ("nullspace", "Switched online, with the arm's motor friction: the oscillation dies."),
        ("damping-factorization-0.7", "Fig. 5: steps with the factorization design, ξ = 0.7 (friction on)."),
        ("damping-factorization-0.7-nofriction", "Fig. 5 without friction."),
        ("damping-factorization-0.3-1.0-0.3", "Fig. 6: factorization, ξ = (0.3, 1.0, 0.3) (friction on)."),
        ("damping-factorization-0.3-1.0-0.3-nofriction", "Fig. 6 without friction."),
        ("damping-double-diag-0.3-1.0-0.3", "Fig. 7: double diagonalization, ξ = (0.3, 1.0, 0.3) (friction on)."),
        ("damping-double-diag-0.3-1.0-0.3-nofriction", "Fig. 7 without friction."),
    ];
    for (stem, caption) in figs {
        if m.runs
            .iter()
            .any(|r| r.get("name").and_then(|n| n.as_str()) == Some(stem))
            || (stem == "nullspace-single" && !single.is_empty())
        {
            let _ = writeln!(md, "![{caption}]({stem}.png)\n\n*{caption}*\n");
        }
    }
    // Method notes, with the start poses and the excitation limit the
    // scenarios used.
    let _ = writeln!(md, "## How the experiments were set up\n");
    let deg = |v: &serde_json::Value| -> Option<String> {
        let q: Vec<String> = v
            .as_array()?
            .iter()
            .map(|x| x.as_f64().map(|x| format!("{x}")))
            .collect::<Option<_>>()?;
        Some(format!("({})°", q.join(", ")))
    };
    // Experiments grouped by start pose.
    let mut poses: Vec<(String, Vec<&str>)> = Vec::new();
    let mut amplitude = None;
    for (experiment, setup) in &m.setup {
        if let Some(q) = setup.get("q0_deg").and_then(deg) {
            match poses.iter_mut().find(|(p, _)| *p == q) {
                Some((_, names)) => names.push(experiment),
                None => poses.push((q, vec![experiment])),
            }
        }
        if let Some(a) = setup
            .get("nullspace_amplitude_rad")
            .and_then(|a| a.as_f64())
        {
            amplitude = Some(a);
        }
    }
    if !poses.is_empty() {
        let _ = writeln!(
            md,
            "- Start poses: {}. The paper's Fig. 2 pose is not published. The joint-3 offset takes the arm off the plane where the projected null-space torque of q_N = 0 vanishes (at a planar start nothing moves); the null-space start has the larger offset so that the motor friction does not stop the excitation at once.",
            poses
                .iter()
                .map(|(q, names)| format!("q₀ = {q} ({})", names.join(", ")))
                .collect::<Vec<_>>()
                .join("; ")
        );
    }
    if let Some(a) = amplitude {
        let _ = writeln!(
            md,
            "- Null-space excitation: the paper's d_N = −0.5 √k_N gives the null-space mode a negative damping ratio (about −0.25 here), so the oscillation would grow without bound. The controller's excitation limiter keeps the negative damping only while the null-space energy ½ (N1 q̇)ᵀ M̄ (N1 q̇) + ½ k_N ‖V(q − q_N)‖² is below that of a {a} rad amplitude and turns it positive above (a smooth tanh switch), the same for all three projections, which gives a sustained oscillation like the paper's."
        );
    }
    let _ = writeln!(
        md,
        "- Metrics of each null-space phase leave out its first second (the build-up and the switching transient).\n\
- Step metrics: overshoot relative to the final value of each step window, ξ from the overshoot of a second-order response, 2 % settling time, steady-state error as the mean of the last 0.3 s of the window against 40 mm, cross-coupling as the peak motion of the other two axes in the window.\n\
- Each experiment is run with the motor friction of the robot file and without it."
    );
    md
}
