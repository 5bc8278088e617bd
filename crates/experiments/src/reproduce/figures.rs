//! Figure styling: titles, axis labels, line styles and reference lines of
//! the reproduction's figures, from the measured series.

use crate::metrics::{JointStiffnessSweepPoint, SweepPoint};
use crate::plot::{Band, Color, Figure, LineStyle, Marker, Series};
use crate::report::design_label;

use super::AXES;

/// The two null-space signals of one run, as the figures draw them.
pub(super) struct NullSeries<'a> {
    /// Time, s.
    pub(super) t: &'a [f64],
    /// `‖e_x‖_t`, translational error norm, m.
    pub(super) e_norm: &'a [f64],
    /// `‖V (q − q_N)‖₂`, rad.
    pub(super) null_error: &'a [f64],
}

/// Solid or dashed, width 2, in palette colour `i`.
fn style(i: usize, dashed: bool) -> LineStyle {
    LineStyle {
        color: Color::Palette(i),
        width: 2,
        dashed,
    }
}

/// A series in palette colour `i`, solid.
fn line(label: impl Into<String>, x: &[f64], y: Vec<f64>, i: usize) -> Series {
    Series {
        label: label.into(),
        x: x.to_vec(),
        y,
        style: style(i, false),
    }
}

/// m to mm.
fn mm(v: &[f64]) -> Vec<f64> {
    v.iter().map(|x| 1000.0 * x).collect()
}

/// The upper panel of the null-space figures: ‖e_x‖ over time.
fn cartesian_error_panel(title: String) -> Figure {
    Figure::new(title, "time [s]", "Cartesian error ‖e_x‖ [mm]")
}

/// The lower panel of the null-space figures: ‖V(q)(q − q_N)‖₂ over time.
fn null_error_panel() -> Figure {
    Figure::new(
        "Projected joint error ‖V(q)(q − q_N)‖₂",
        "time [s]",
        "projected position deviation [rad]",
    )
}

/// A dashed marker at each switch, labelled `from → to`; `switches` holds
/// each phase's start time and projection, the first phase first.
pub(super) fn switch_markers(switches: &[(f64, String)]) -> Vec<Marker> {
    switches[1..]
        .iter()
        .enumerate()
        .map(|(k, (t, p))| Marker {
            x: *t,
            label: format!("{} → {}", switches[k].1, p),
        })
        .collect()
}

/// Figs. 3 and 4: ‖e_x‖ and the projected joint error of the run with the
/// projections switched online, with a marker at each switch.
pub(super) fn nullspace_switched(
    run: &NullSeries<'_>,
    markers: Vec<Marker>,
    variant: &str,
) -> [Figure; 2] {
    let mut error = cartesian_error_panel(format!(
        "Cartesian error ‖e_x‖ with the projections switched online ({variant})"
    ));
    error
        .series
        .push(line("‖e_x‖ (N1 → N3 → N2)", run.t, mm(run.e_norm), 0));
    error.markers = markers.clone();
    let mut null = null_error_panel();
    null.series
        .push(line("‖V(q − q_N)‖₂", run.t, run.null_error.to_vec(), 1));
    null.markers = markers;
    [error, null]
}

/// The same two panels for the runs with each projection alone, one
/// series per projection.
pub(super) fn nullspace_single(runs: &[(&str, NullSeries<'_>)], variant: &str) -> [Figure; 2] {
    let mut error = cartesian_error_panel(format!(
        "Cartesian error ‖e_x‖, each projection alone from the same start ({variant})"
    ));
    let mut null = null_error_panel();
    for (k, (p, run)) in runs.iter().enumerate() {
        error
            .series
            .push(line(format!("with {p}"), run.t, mm(run.e_norm), k));
        null.series
            .push(line(format!("with {p}"), run.t, run.null_error.to_vec(), k));
    }
    [error, null]
}

/// Figs. 5–7: the end-effector motion `pos` (m, per axis) from its start
/// against time `t` (s), with the step height.
pub(super) fn damping(
    design: &str,
    xi: [f64; 3],
    variant: &str,
    t: &[f64],
    pos: &[Vec<f64>],
) -> Figure {
    let title = format!(
        "Position steps, {} design, ξ = ({}, {}, {}), {variant}",
        design_label(design),
        xi[0],
        xi[1],
        xi[2],
    );
    let mut fig = Figure::new(&title, "time [s]", "x − x₀ [mm]");
    for (a, p) in pos.iter().enumerate() {
        let p0 = p[0];
        fig.series.push(line(
            AXES[a],
            t,
            p.iter().map(|v| 1000.0 * (v - p0)).collect(),
            a,
        ));
    }
    fig.hlines.push(Band {
        y: 40.0,
        label: "40 mm step".into(),
    });
    fig
}

/// The stiffness sweep: ξ from the step overshoot against the stiffness,
/// one line per design and axis (double diagonalization dashed), with the
/// requested values.
pub(super) fn sweep(points: &[SweepPoint], designs: &[&str]) -> Figure {
    let mut fig = Figure::new(
        "Achieved damping ratio over the stiffness, requested ξ = (0.3, 1.0, 0.3)",
        "translational stiffness [N/m]",
        "ξ from the step overshoot",
    );
    let mut idx = 0;
    for &design in designs {
        for axis in AXES {
            let pts: Vec<&SweepPoint> = points
                .iter()
                .filter(|p| p.design == design && p.axis == axis)
                .collect();
            fig.series.push(Series {
                label: format!(
                    "{} {axis}",
                    if design == "factorization" {
                        "fact."
                    } else {
                        "d. diag."
                    }
                ),
                x: pts.iter().map(|p| p.stiffness_n_per_m).collect(),
                y: pts.iter().map(|p| p.xi_step).collect(),
                style: style(idx % 3, design != "factorization"),
            });
            idx += 1;
        }
    }
    fig.hlines.push(Band {
        y: 0.3,
        label: "ξ = 0.3 requested (x, z)".into(),
    });
    fig.hlines.push(Band {
        y: 1.0,
        label: "ξ = 1 requested (y)".into(),
    });
    fig.y_range = Some((0.0, 1.3));
    fig
}

/// Where the joint-stiffness sweep draws the rigid limit on its
/// `log₂ s` axis.
const RIGID_LIMIT_X: f64 = 6.0;

/// The joint-stiffness sweep: the overshoot of the x and z steps (ξ = 0.3)
/// against `log₂` of the joint-stiffness factor, the rigid limit at
/// [`RIGID_LIMIT_X`], with the second-order overshoot of ξ = 0.3 and its
/// ±2-point band.
pub(super) fn joint_stiffness_sweep(
    points: &[JointStiffnessSweepPoint],
    designs: &[&str],
) -> Figure {
    let mut fig = Figure::new(
        "Overshoot over the joint stiffness K ← s K (K_S ← K_S/√s, D ← √s D), requested ξ = 0.3",
        "log₂ s (rigid limit, the reduced model (4), at 6)",
        "overshoot [%]",
    );
    let mut idx = 0;
    for &design in designs {
        for axis in ["x", "z"] {
            let pts: Vec<&JointStiffnessSweepPoint> = points
                .iter()
                .filter(|p| p.design == design && p.axis == axis)
                .collect();
            fig.series.push(Series {
                label: format!(
                    "{} {axis}",
                    if design == "factorization" {
                        "fact."
                    } else {
                        "d. diag."
                    }
                ),
                x: pts
                    .iter()
                    .map(|p| p.scale.map_or(RIGID_LIMIT_X, f64::log2))
                    .collect(),
                y: pts.iter().map(|p| p.overshoot_pct).collect(),
                style: style(idx % 3, design != "factorization"),
            });
            idx += 1;
        }
    }
    let target = 100.0 * crate::metrics::overshoot_from_xi(0.3);
    for (y, label) in [
        (target, format!("ξ = 0.3: {target:.1} %")),
        (target + 2.0, "+2 points".to_string()),
        (target - 2.0, "−2 points".to_string()),
    ] {
        fig.hlines.push(Band { y, label });
    }
    fig.markers.push(Marker {
        x: RIGID_LIMIT_X,
        label: "rigid limit".into(),
    });
    fig
}
