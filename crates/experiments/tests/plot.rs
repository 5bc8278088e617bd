//! Figures are written as PNG and SVG, with labels as text, and fail cleanly.

use std::path::{Path, PathBuf};

use impedance_experiments::plot::{render, render_stack, Color, Figure, PlotError, Series};

const PNG_SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a];

fn out_dir(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("plot")
        .join(test);
    std::fs::create_dir_all(&dir).expect("create output directory");
    dir
}

fn time(n: usize, t_end: f64) -> Vec<f64> {
    (0..n).map(|i| t_end * i as f64 / (n - 1) as f64).collect()
}

/// Three error norms that settle, with two switching instants and a target line.
fn example() -> Figure {
    let t = time(2401, 24.0);
    let curve = |amp: f64, w: f64, tau: f64| -> Vec<f64> {
        t.iter()
            .map(|&t| amp * (1.0 + (w * t).sin()) * (-t / tau).exp() + 2.0)
            .collect()
    };
    Figure::new(
        "Position error ‖e_x‖ under damping switches",
        "t [s]",
        "‖e_x‖ [mm]",
    )
    .series(Series::new(
        "ξ = 0.7 (constant)",
        t.clone(),
        curve(30.0, 1.1, 9.0),
    ))
    .series(Series::new(
        "factorization",
        t.clone(),
        curve(24.0, 0.9, 7.0),
    ))
    .series(Series::new("double diagonalization", t.clone(), curve(18.0, 1.4, 5.0)).dashed())
    .marker(8.0, "N1 → N3")
    .marker(16.0, "N3 → N2")
    .hline(40.0, "40 mm target")
}

fn assert_png(path: &Path) {
    let bytes = std::fs::read(path).expect("read png");
    assert_eq!(bytes[..8], PNG_SIGNATURE, "{} is not a PNG", path.display());
    // A blank 1000×560 white image compresses to well under 4 KiB.
    assert!(
        bytes.len() > 8 * 1024,
        "{} is suspiciously small ({} bytes)",
        path.display(),
        bytes.len()
    );
}

fn read_svg(path: &Path) -> String {
    let svg = std::fs::read_to_string(path).expect("read svg");
    assert!(svg.contains("<svg"), "{} is not an SVG", path.display());
    svg
}

fn no_temporaries_left(dir: &Path) {
    let leftovers: Vec<_> = std::fs::read_dir(dir)
        .expect("list output directory")
        .filter_map(Result::ok)
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
        .map(|e| e.path())
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
}

#[test]
fn figure_with_series_markers_and_band_is_written_as_png_and_svg() {
    let dir = out_dir("single");
    let (png, svg) = (dir.join("example.png"), dir.join("example.svg"));
    render(&example(), &png, &svg).expect("render");

    assert_png(&png);
    let text = read_svg(&svg);
    for label in [
        "ξ = 0.7 (constant)",
        "factorization",
        "double diagonalization",
        "N1 → N3",
        "N3 → N2",
        "40 mm target",
        "‖e_x‖ [mm]",
        "t [s]",
        "Position error ‖e_x‖ under damping switches",
    ] {
        assert!(text.contains(label), "SVG lacks the text {label:?}");
    }
    no_temporaries_left(&dir);
}

#[test]
fn rendering_again_replaces_the_files() {
    let dir = out_dir("replace");
    let (png, svg) = (dir.join("f.png"), dir.join("f.svg"));
    let fig = Figure::new("first", "t [s]", "y [m]").line("a", vec![0.0, 1.0], vec![0.0, 1.0]);
    render(&fig, &png, &svg).expect("first render");
    let fig = Figure {
        title: "second".into(),
        ..fig
    };
    render(&fig, &png, &svg).expect("second render");
    assert!(read_svg(&svg).contains("second"));
    assert!(!read_svg(&svg).contains("first"));
    no_temporaries_left(&dir);
}

#[test]
fn stacked_panels_are_written_as_png_and_svg() {
    let dir = out_dir("stack");
    let (png, svg) = (dir.join("stack.png"), dir.join("stack.svg"));
    let t = time(1201, 24.0);
    let top = example();
    let bottom = Figure::new("Damping ratio", "t [s]", "ξ [−]")
        .series(Series::new(
            "ξ",
            t.clone(),
            t.iter()
                .map(|&t| {
                    if t < 8.0 {
                        0.7
                    } else if t < 16.0 {
                        1.0
                    } else {
                        0.5
                    }
                })
                .collect(),
        ))
        .series(
            Series::new(
                "ξ, smoothed",
                t.clone(),
                t.iter().map(|&t| 0.7 + 0.1 * (t / 3.0).sin()).collect(),
            )
            .color(Color::Rgb(90, 90, 90)),
        )
        .marker(8.0, "N1 → N3")
        .marker(16.0, "N3 → N2");
    render_stack(&[top, bottom], &png, &svg).expect("render stack");

    assert_png(&png);
    let text = read_svg(&svg);
    assert!(text.contains(r#"height="1120""#), "panels are stacked");
    for label in [
        "ξ [−]",
        "ξ, smoothed",
        "Damping ratio",
        "factorization",
        "N3 → N2",
    ] {
        assert!(text.contains(label), "SVG lacks the text {label:?}");
    }
    no_temporaries_left(&dir);
}

#[test]
fn missing_directory_gives_an_error_naming_the_path() {
    let dir = out_dir("missing");
    let png = dir.join("no/such/dir/fig.png");
    let svg = dir.join("fig.svg");
    let err = render(&example(), &png, &svg).expect_err("directory does not exist");
    assert!(
        matches!(err, PlotError::Io { ref path, .. } if path == &png),
        "{err:?}"
    );
    assert!(err.to_string().contains(&*png.to_string_lossy()), "{err}");

    let png = dir.join("fig.png");
    let svg = dir.join("nowhere/fig.svg");
    let err = render_stack(&[example()], &png, &svg).expect_err("directory does not exist");
    assert!(err.to_string().contains(&*svg.to_string_lossy()), "{err}");
}

#[test]
fn mismatched_series_lengths_are_rejected() {
    let dir = out_dir("invalid");
    let fig = Figure::new("", "x", "y").line("bad", vec![0.0, 1.0, 2.0], vec![0.0]);
    let err = render(&fig, &dir.join("a.png"), &dir.join("a.svg")).expect_err("invalid");
    assert!(matches!(err, PlotError::Invalid { .. }), "{err:?}");
    assert!(err.to_string().contains("bad"), "{err}");
    let err = render_stack(&[], &dir.join("a.png"), &dir.join("a.svg")).expect_err("no panels");
    assert!(matches!(err, PlotError::Invalid { .. }), "{err:?}");
}

#[test]
fn non_finite_points_and_empty_figures_do_not_panic() {
    let dir = out_dir("nan");
    let t = time(500, 5.0);
    let mut y: Vec<f64> = t.iter().map(|t| t.sin()).collect();
    y[10] = f64::NAN;
    y[200] = f64::INFINITY;
    y[201] = f64::NEG_INFINITY;
    let mut x = t.clone();
    x[300] = f64::NAN;
    let fig = Figure::new("gaps", "t [s]", "y [−]")
        .line("with gaps", x, y)
        .line("all NaN", vec![f64::NAN; 3], vec![f64::NAN; 3])
        .marker(f64::NAN, "nowhere")
        .hline(f64::INFINITY, "nowhere either");
    render(&fig, &dir.join("nan.png"), &dir.join("nan.svg")).expect("render with NaN");
    assert_png(&dir.join("nan.png"));

    let empty = Figure::new("empty", "t [s]", "y [−]");
    render(&empty, &dir.join("empty.png"), &dir.join("empty.svg")).expect("render empty");
    let text = read_svg(&dir.join("empty.svg"));
    assert!(
        text.contains("t [s]") && text.contains("y [−]"),
        "axes are drawn"
    );
}

#[test]
fn long_series_and_fixed_ranges_render() {
    let dir = out_dir("long");
    let t = time(200_001, 20.0);
    let y: Vec<f64> = t
        .iter()
        .map(|&t| (7.0 * t).sin() + if (t - 12.345).abs() < 1e-3 { 5.0 } else { 0.0 })
        .collect();
    let fig = Figure::new("long", "t [s]", "y [−]")
        .line("200 001 points", t, y)
        .x_range(2.0, 18.0)
        .y_range(-2.0, 2.0)
        .size(800, 400);
    render(&fig, &dir.join("long.png"), &dir.join("long.svg")).expect("render long series");
    let svg = read_svg(&dir.join("long.svg"));
    assert!(svg.contains(r#"width="800""#));
    // Thinned for drawing: the SVG stays far below one point per sample.
    assert!(svg.len() < 400_000, "SVG has {} bytes", svg.len());
}

#[test]
fn figures_can_be_drawn_from_several_threads() {
    let dir = out_dir("threads");
    std::thread::scope(|s| {
        for i in 0..4 {
            let dir = &dir;
            s.spawn(move || {
                let png = dir.join(format!("t{i}.png"));
                let svg = dir.join(format!("t{i}.svg"));
                render(&example(), &png, &svg).expect("render in thread");
                assert_png(&png);
            });
        }
    });
    no_temporaries_left(&dir);
}

#[test]
fn crowded_figure_renders() {
    let dir = out_dir("crowded");
    let t = time(3001, 3.0);
    let mut fig = Figure::new("Joint velocities with close switches", "t [s]", "q̇ [rad/s]");
    for k in 0..7 {
        let phase = k as f64 * 0.6;
        fig = fig.line(
            format!("joint {}", k + 1),
            t.clone(),
            t.iter()
                .map(|&t| -0.002 * (k as f64 + 1.0) * (4.0 * t + phase).sin())
                .collect(),
        );
    }
    let fig = fig
        .marker(1.0, "N1 → N3")
        .marker(1.05, "N3 → N2")
        .marker(1.1, "N2 → N1")
        .marker(1.15, "N1 → N2")
        .marker(3.0, "end of run")
        .marker(7.0, "outside");
    render(&fig, &dir.join("crowded.png"), &dir.join("crowded.svg")).expect("render crowded");
    let svg = read_svg(&dir.join("crowded.svg"));
    assert!(svg.contains("end of run") && !svg.contains("outside"));
    assert!(
        svg.contains("\u{2212}0.01"),
        "negative ticks use a minus sign"
    );
}

#[test]
fn unicode_labels_render() {
    let dir = out_dir("unicode");
    let t = time(201, 2.0);
    let fig = Figure::new(
        "Projected joint error ‖V(q)(q − q_N)‖₂",
        "time [s]",
        "x − x₀ [mm]",
    )
    .line(
        "ξ = (0.7, 1.0, 0.5), Λ⁻¹ → D",
        t.clone(),
        t.iter().map(|t| t * t).collect(),
    )
    .hline(2.0, "40 mm step · ±5 %")
    .size(700, 400);
    render(&fig, &dir.join("unicode.png"), &dir.join("unicode.svg")).expect("render unicode");
    assert_png(&dir.join("unicode.png"));
    let svg = read_svg(&dir.join("unicode.svg"));
    assert!(svg.contains("x − x₀ [mm]") && svg.contains("Λ⁻¹ → D"));
}
