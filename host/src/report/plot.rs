//! PNG plots of simulation runs, in the spirit of \[P\] Fig. 6 to 9.
//!
//! - `knees.png` (Fig. 6): knee angles against time, right and left panel:
//!   the human reference (the adapted, delayed human knee the controller
//!   tracks) in blue, the imitation in red, the conventional controller in
//!   green.
//! - `foot.png` (Fig. 7): the right sole's height relative to the left
//!   sole, and the activation `h` of each foot.
//! - `com_body.png` (Fig. 8): COM height and the body's roll, pitch, yaw.
//! - `zmp.png` (Fig. 9): ZMP x and y against time per controller, over the
//!   extent of the support polygon of the feet in contact (grey band), with
//!   the pattern's reference ZMP.
//! - `footprints.png`: from above, equal scale, one panel per controller:
//!   the sole rectangle at each contact, the sole paths, the COM of the
//!   controller's reference state and of the plant (they part when the
//!   plant's world drifts from the controller's), the reference ZMP path
//!   and the multibody ZMP as one dot per tick.
//!
//! Ticks where a value is NaN (the controller waiting for the delayed
//! pattern) leave gaps in the lines. Text is drawn with a font embedded
//! from `epaint_default_fonts` (no system font library).
use super::{ReportError, Run, support_extent};
use crate::sim::TickRecord;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::ops::Range;
use std::path::{Path, PathBuf};
use walkmimic_core::robot::ROBOT;

/// The files [`write_all`] writes, in order.
pub const PLOT_FILES: [&str; 5] = [
    "knees.png",
    "foot.png",
    "com_body.png",
    "zmp.png",
    "footprints.png",
];

const FONT: &str = "sans-serif";
const HUMAN: RGBColor = RGBColor(31, 119, 180);
const IMITATION: RGBColor = RGBColor(214, 39, 40);
const CONVENTIONAL: RGBColor = RGBColor(44, 160, 44);
const RIGHT_FOOT: RGBColor = RGBColor(230, 120, 20);
const LEFT_FOOT: RGBColor = RGBColor(120, 60, 170);
const MEASURED: RGBColor = RGBColor(255, 160, 0);
const GRID: RGBColor = RGBColor(232, 232, 232);
const BAND: RGBColor = RGBColor(150, 150, 150);
const WIDTH: u32 = 1400;

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;
/// A labelled path: label, colour, width, points.
type NamedPath = (&'static str, RGBColor, u32, Vec<(f64, f64)>);
type PlotFn = fn(&Path, &[Run]) -> Result<(), ReportError>;

fn ensure_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // a malformed embedded font shows up as a drawing error later
        let _ = plotters::style::register_font(
            FONT,
            FontStyle::Normal,
            epaint_default_fonts::UBUNTU_LIGHT,
        );
    });
}

/// Line width of a controller's line: the conventional one is drawn first
/// and wider, so that the imitation on top of it leaves it visible.
fn width_of(run: &Run) -> u32 {
    match run.name() {
        "imitation" => 2,
        _ => 3,
    }
}

fn color_of(run: &Run) -> RGBColor {
    match run.name() {
        "imitation" => IMITATION,
        _ => CONVENTIONAL,
    }
}

/// A line with gaps at non-finite points.
struct Line {
    label: Option<String>,
    color: RGBColor,
    width: u32,
    points: Vec<(f64, f64)>,
    /// Whether the line's values set the y range in full (otherwise they
    /// widen it by at most the span of the others, and at most 0.3, on
    /// each side).
    sets_range: bool,
}

/// A filled band between `lower` and `upper` at the same x.
struct Band {
    label: String,
    points: Vec<(f64, f64, f64)>,
}

struct Panel {
    title: String,
    x_desc: String,
    y_desc: String,
    x_range: Option<Range<f64>>,
    lines: Vec<Line>,
    bands: Vec<Band>,
}

impl Panel {
    fn new(title: impl Into<String>, x_desc: &str, y_desc: &str) -> Panel {
        Panel {
            title: title.into(),
            x_desc: x_desc.to_string(),
            y_desc: y_desc.to_string(),
            x_range: None,
            lines: Vec::new(),
            bands: Vec::new(),
        }
    }
}

/// Contiguous runs of finite points.
fn segments(points: &[(f64, f64)]) -> Vec<&[(f64, f64)]> {
    let mut out = Vec::new();
    let mut start = None;
    for (i, p) in points.iter().enumerate() {
        let ok = p.0.is_finite() && p.1.is_finite();
        match (ok, start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                out.push(&points[s..i]);
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        out.push(&points[s..]);
    }
    out
}

fn band_segments(points: &[(f64, f64, f64)]) -> Vec<&[(f64, f64, f64)]> {
    let mut out = Vec::new();
    let mut start = None;
    for (i, p) in points.iter().enumerate() {
        let ok = p.0.is_finite() && p.1.is_finite() && p.2.is_finite();
        match (ok, start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                out.push(&points[s..i]);
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        out.push(&points[s..]);
    }
    out
}

/// `[lo, hi]` padded by 5 % (or a fixed amount when flat); `0..1` when
/// there is nothing finite.
fn padded(lo: f64, hi: f64) -> Range<f64> {
    if !(lo.is_finite() && hi.is_finite()) || lo > hi {
        return 0.0..1.0;
    }
    let span = hi - lo;
    let pad = if span > 1e-12 {
        0.05 * span
    } else {
        (0.05 * lo.abs()).max(1e-3)
    };
    (lo - pad)..(hi + pad)
}

fn ranges(p: &Panel) -> (Range<f64>, Range<f64>) {
    let mut xs = (f64::INFINITY, f64::NEG_INFINITY);
    let mut ys = (f64::INFINITY, f64::NEG_INFINITY);
    let grow = |r: &mut (f64, f64), v: f64| {
        if v.is_finite() {
            r.0 = r.0.min(v);
            r.1 = r.1.max(v);
        }
    };
    let mut others = (f64::INFINITY, f64::NEG_INFINITY);
    for l in &p.lines {
        for &(x, y) in &l.points {
            if x.is_finite() && y.is_finite() {
                grow(&mut xs, x);
                grow(if l.sets_range { &mut ys } else { &mut others }, y);
            }
        }
    }
    for b in &p.bands {
        for &(x, lo, hi) in &b.points {
            if x.is_finite() && lo.is_finite() && hi.is_finite() {
                grow(&mut xs, x);
                grow(&mut ys, lo);
                grow(&mut ys, hi);
            }
        }
    }
    if others.0 <= others.1 {
        if ys.0 <= ys.1 {
            // wild values (ZMP spikes) must not flatten the rest: they widen
            // the range by the others' span, at most 0.3 (m)
            let span = (ys.1 - ys.0).clamp(0.05, 0.3);
            ys = (
                ys.0.min(others.0.max(ys.0 - span)),
                ys.1.max(others.1.min(ys.1 + span)),
            );
        } else {
            ys = others;
        }
    }
    let x = match &p.x_range {
        Some(r) => r.clone(),
        None if xs.0 < xs.1 => xs.0..xs.1,
        None => padded(xs.0, xs.1),
    };
    (x, padded(ys.0, ys.1))
}

/// Clips segment `a`–`b` to the rectangle `xr` × `yr` (Liang–Barsky);
/// `None` when it lies outside.
fn clip_segment(
    a: (f64, f64),
    b: (f64, f64),
    xr: &Range<f64>,
    yr: &Range<f64>,
) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
    for (p, q) in [
        (-dx, a.0 - xr.start),
        (dx, xr.end - a.0),
        (-dy, a.1 - yr.start),
        (dy, yr.end - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    (t0 <= t1).then_some((
        (a.0 + t0 * dx, a.1 + t0 * dy),
        (a.0 + t1 * dx, a.1 + t1 * dy),
    ))
}

/// The visible pieces of a polyline of finite points inside `xr` × `yr`
/// (plotters does not clip lines to the plotting area).
fn clip_polyline(points: &[(f64, f64)], xr: &Range<f64>, yr: &Range<f64>) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    let inside = |p: (f64, f64)| xr.contains(&p.0) && yr.contains(&p.1);
    if points.len() == 1 && inside(points[0]) {
        return vec![points.to_vec()];
    }
    for w in points.windows(2) {
        match clip_segment(w[0], w[1], xr, yr) {
            Some((a, b)) => {
                if current.is_empty() {
                    current.push(a);
                } else if current.last() != Some(&a) {
                    out.push(std::mem::take(&mut current));
                    current.push(a);
                }
                current.push(b);
                if b != w[1] {
                    out.push(std::mem::take(&mut current));
                }
            }
            None => {
                if !current.is_empty() {
                    out.push(std::mem::take(&mut current));
                }
            }
        }
    }
    if !current.is_empty() {
        out.push(current);
    }
    out
}

/// Least distance on screen between successive drawn points (pixels).
const MIN_STEP_PX: f64 = 2.5;

/// Thins a polyline to points at least [`MIN_STEP_PX`] apart on screen
/// (`scale`: pixels per unit in x and y; the last point is kept) and splits
/// it where it then turns back by more than 90°: plotters' wide strokes
/// put miter spikes on hairpins and on the pixel staircases of dense data.
fn split_hairpins(points: Vec<(f64, f64)>, scale: (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let px = |p: (f64, f64)| (p.0 * scale.0, p.1 * scale.1);
    let n = points.len();
    let mut out = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::with_capacity(n);
    let mut pixels: Vec<(f64, f64)> = Vec::with_capacity(n);
    for (i, p) in points.into_iter().enumerate() {
        let q = px(p);
        if let Some(last) = pixels.last() {
            let d = ((q.0 - last.0).powi(2) + (q.1 - last.1).powi(2)).sqrt();
            if d < MIN_STEP_PX && (i + 1 < n || d == 0.0) {
                continue;
            }
        }
        if let [.., a, b] = pixels.as_slice() {
            let d1 = (b.0 - a.0, b.1 - a.1);
            let d2 = (q.0 - b.0, q.1 - b.1);
            if d1.0 * d2.0 + d1.1 * d2.1 < 0.0 {
                let (last, last_px) = (current[current.len() - 1], *b);
                out.push(std::mem::take(&mut current));
                pixels.clear();
                current.push(last);
                pixels.push(last_px);
            }
        }
        current.push(p);
        pixels.push(q);
    }
    if current.len() > 1 {
        out.push(current);
    }
    out
}

/// The pieces of `points` to draw: finite runs, clipped to the chart,
/// split at hairpins.
fn pieces(
    points: &[(f64, f64)],
    xr: &Range<f64>,
    yr: &Range<f64>,
    pixels: (u32, u32),
) -> Vec<Vec<(f64, f64)>> {
    let scale = (
        f64::from(pixels.0) / (xr.end - xr.start).max(1e-12),
        f64::from(pixels.1) / (yr.end - yr.start).max(1e-12),
    );
    segments(points)
        .into_iter()
        .flat_map(|seg| clip_polyline(seg, xr, yr))
        .flat_map(|piece| split_hairpins(piece, scale))
        .collect()
}

/// Clamps a point into the rectangle (for filled bands, whose values set
/// the range anyway).
fn clamp_to(xr: &Range<f64>, yr: &Range<f64>) -> impl Fn((f64, f64)) -> (f64, f64) + use<> {
    let (x0, x1, y0, y1) = (xr.start, xr.end, yr.start, yr.end);
    move |(x, y)| (x.clamp(x0, x1), y.clamp(y0, y1))
}

fn err(e: impl std::fmt::Display) -> String {
    e.to_string()
}

fn draw_panel(area: &Area, p: &Panel) -> Result<(), String> {
    let (xr, yr) = ranges(p);
    let clamp = clamp_to(&xr, &yr);
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, (FONT, 22))
        .margin(8)
        .margin_right(20)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(xr.clone(), yr.clone())
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(p.x_desc.as_str())
        .y_desc(p.y_desc.as_str())
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .light_line_style(GRID)
        .max_light_lines(2)
        .bold_line_style(GRID.mix(0.0))
        .draw()
        .map_err(err)?;
    let pixels = chart.plotting_area().dim_in_pixel();
    let mut labelled = false;
    for b in &p.bands {
        let mut first = true;
        for seg in band_segments(&b.points) {
            let mut poly: Vec<(f64, f64)> = seg.iter().map(|&(x, _, hi)| clamp((x, hi))).collect();
            poly.extend(seg.iter().rev().map(|&(x, lo, _)| clamp((x, lo))));
            let anno = chart
                .draw_series(std::iter::once(Polygon::new(poly, BAND.mix(0.35).filled())))
                .map_err(err)?;
            if first {
                anno.label(b.label.as_str()).legend(|(x, y)| {
                    Rectangle::new([(x, y - 6), (x + 20, y + 6)], BAND.mix(0.35).filled())
                });
                labelled = true;
                first = false;
            }
        }
    }
    for l in &p.lines {
        let mut first = true;
        let style = l.color.stroke_width(l.width);
        for piece in pieces(&l.points, &xr, &yr, pixels) {
            let anno = chart
                .draw_series(LineSeries::new(piece, style))
                .map_err(err)?;
            if first {
                if let Some(label) = &l.label {
                    anno.label(label.as_str())
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
                    labelled = true;
                }
                first = false;
            }
        }
    }
    if labelled {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.5))
            .label_font((FONT, 15))
            .draw()
            .map_err(err)?;
    }
    Ok(())
}

fn draw_file(path: &Path, height: u32, rows: usize, panels: &[Panel]) -> Result<(), ReportError> {
    ensure_font();
    let fail = |message: String| ReportError::Plot {
        path: path.to_path_buf(),
        message,
    };
    let root = BitMapBackend::new(path, (WIDTH, height)).into_drawing_area();
    root.fill(&WHITE).map_err(err).map_err(fail)?;
    let areas = root.split_evenly((rows, panels.len().div_ceil(rows.max(1)).max(1)));
    for (area, panel) in areas.iter().zip(panels) {
        draw_panel(area, panel).map_err(fail)?;
    }
    root.present().map_err(err).map_err(fail)?;
    Ok(())
}

fn time_range(runs: &[Run]) -> Option<Range<f64>> {
    let end = runs
        .iter()
        .filter_map(|r| r.result.ticks.last().map(|t| t.t))
        .fold(f64::NEG_INFINITY, f64::max);
    (end > 0.0).then_some(0.0..end)
}

/// A panel against time with one line per run (the imitation drawn last,
/// on top): `y` of every tick.
fn time_panel(
    title: impl Into<String>,
    y_label: &str,
    runs: &[Run],
    y: impl Fn(&TickRecord) -> f64,
) -> Panel {
    let mut p = Panel::new(title, "time (s)", y_label);
    p.x_range = time_range(runs);
    for r in runs.iter().rev() {
        p.lines.push(Line {
            label: Some(r.name().into()),
            color: color_of(r),
            width: width_of(r),
            sets_range: true,
            points: r.result.ticks.iter().map(|t| (t.t, y(t))).collect(),
        });
    }
    p
}

/// `knees.png`: \[P\] Fig. 6.
pub fn knees(path: &Path, runs: &[Run]) -> Result<(), ReportError> {
    let mut panels = Vec::new();
    for (side, name) in [(0usize, "Right knee"), (1, "Left knee")] {
        let knee = ROBOT.legs[side].knee;
        let mut p = time_panel(name, "knee angle (deg)", runs, |t| {
            let y = if t.walking { t.q[knee] } else { f64::NAN };
            y.to_degrees()
        });
        // the human reference of the first run that has one, under the runs
        if let Some(r) = runs
            .iter()
            .find(|r| r.result.ticks.iter().any(|t| t.knee_ref[side].is_finite()))
        {
            p.lines.insert(
                0,
                Line {
                    label: Some("human (adapted, delayed)".into()),
                    color: HUMAN,
                    width: 3,
                    sets_range: true,
                    points: r
                        .result
                        .ticks
                        .iter()
                        .map(|t| (t.t, t.knee_ref[side].to_degrees()))
                        .collect(),
                },
            );
        }
        panels.push(p);
    }
    draw_file(path, 900, 2, &panels)
}

/// `foot.png`: \[P\] Fig. 7.
pub fn foot(path: &Path, runs: &[Run]) -> Result<(), ReportError> {
    let mut panels = vec![time_panel(
        "Right sole height relative to the left sole",
        "z_right - z_left (cm)",
        runs,
        |t| 100.0 * (t.soles[0][2] - t.soles[1][2]),
    )];
    for (side, name) in [(0usize, "right"), (1, "left")] {
        panels.push(time_panel(
            format!("Activation h of the {name} foot's x/z targets"),
            "h",
            runs,
            |t| if t.walking { t.h[side] } else { f64::NAN },
        ));
    }
    draw_file(path, 1050, 3, &panels)
}

/// `com_body.png`: \[P\] Fig. 8.
pub fn com_body(path: &Path, runs: &[Run]) -> Result<(), ReportError> {
    let mut panels = vec![time_panel("COM height", "COM z (m)", runs, |t| t.com[2])];
    for (axis, name) in ["roll", "pitch", "yaw"].iter().enumerate() {
        panels.push(time_panel(
            format!("Body {name}"),
            &format!("{name} (deg)"),
            runs,
            |t| t.body_rpy[axis].to_degrees(),
        ));
    }
    draw_file(path, 1300, 4, &panels)
}

/// The ZMP a run's plot shows: the plant's noiseless one when known,
/// otherwise the one read from the joint interface.
fn zmp_of(run: &Run, k: usize) -> [f64; 2] {
    match run.zmp_plant.get(k) {
        Some(z) => *z,
        None => run
            .result
            .ticks
            .get(k)
            .map_or([f64::NAN; 2], |t| t.zmp_true),
    }
}

/// `zmp.png`: \[P\] Fig. 9.
pub fn zmp(path: &Path, runs: &[Run]) -> Result<(), ReportError> {
    let mut panels = Vec::new();
    for r in runs {
        let ticks = &r.result.ticks;
        let extents: Vec<[f64; 4]> = ticks.iter().map(support_extent).collect();
        // the measurement differs from the plant's ZMP only with noise/delay
        // the reading differs from the plant's ZMP of the tick before only
        // with sensor noise or delay
        let noisy = ticks.iter().enumerate().skip(1).any(|(k, t)| {
            let z = zmp_of(r, k - 1);
            t.walking
                && ((t.zmp_measured[0] - z[0]).abs() > 1e-9
                    || (t.zmp_measured[1] - z[1]).abs() > 1e-9)
        });
        for (axis, name) in ["x", "y"].iter().enumerate() {
            let mut p = Panel::new(
                format!("{}: ZMP {name}", r.name()),
                "time (s)",
                &format!("{name} (m)"),
            );
            p.x_range = time_range(runs);
            p.bands.push(Band {
                label: "support polygon extent".into(),
                points: ticks
                    .iter()
                    .zip(&extents)
                    .map(|(t, e)| (t.t, e[2 * axis], e[2 * axis + 1]))
                    .collect(),
            });
            p.lines.push(Line {
                label: Some("reference ZMP".into()),
                color: HUMAN,
                width: 1,
                sets_range: true,
                points: ticks.iter().map(|t| (t.t, t.zmp_ref[axis])).collect(),
            });
            p.lines.push(Line {
                label: Some("ZMP (multibody)".into()),
                color: color_of(r),
                width: 2,
                sets_range: false,
                points: ticks
                    .iter()
                    .enumerate()
                    .map(|(k, t)| {
                        let z = if t.walking {
                            zmp_of(r, k)[axis]
                        } else {
                            f64::NAN
                        };
                        (t.t, z)
                    })
                    .collect(),
            });
            if noisy {
                p.lines.push(Line {
                    label: Some("measured (noise, delay)".into()),
                    color: MEASURED,
                    width: 1,
                    sets_range: false,
                    points: ticks.iter().map(|t| (t.t, t.zmp_measured[axis])).collect(),
                });
            }
            panels.push(p);
        }
    }
    let rows = panels.len();
    draw_file(path, 330 * rows as u32, rows, &panels)
}

/// Sole corners (world x, y) of foot `side` at a tick.
fn sole_corners(side: usize, pos: [f64; 3], yaw: f64) -> Vec<(f64, f64)> {
    let s = ROBOT.legs[side].sole;
    let (sn, cs) = yaw.sin_cos();
    [
        (s.x_min, s.y_min),
        (s.x_max, s.y_min),
        (s.x_max, s.y_max),
        (s.x_min, s.y_max),
    ]
    .iter()
    .map(|&(x, y)| (pos[0] + cs * x - sn * y, pos[1] + sn * x + cs * y))
    .collect()
}

/// The sole rectangles of each contact (at the tick it began) per foot.
fn contacts(run: &Run) -> [Vec<Vec<(f64, f64)>>; 2] {
    let mut out = [Vec::new(), Vec::new()];
    for (side, rects) in out.iter_mut().enumerate() {
        let mut prev = false;
        for t in run.result.ticks.iter() {
            let c = t.walking && t.contact[side];
            let p = t.soles[side];
            if c && !prev && p.iter().all(|v| v.is_finite()) && t.sole_yaw[side].is_finite() {
                rects.push(sole_corners(side, p, t.sole_yaw[side]));
            }
            prev = c && p.iter().all(|v| v.is_finite());
        }
    }
    out
}

/// `footprints.png`: the walk from above.
pub fn footprints(path: &Path, runs: &[Run]) -> Result<(), ReportError> {
    ensure_font();
    let fail = |message: String| ReportError::Plot {
        path: path.to_path_buf(),
        message,
    };
    // common bounds from the soles and the COM
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    let mut grow = |x: f64, y: f64| {
        if x.is_finite() && y.is_finite() {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    };
    let all_contacts: Vec<_> = runs.iter().map(contacts).collect();
    for (r, cs) in runs.iter().zip(&all_contacts) {
        for rect in cs.iter().flatten() {
            rect.iter().for_each(|&(x, y)| grow(x, y));
        }
        for t in r.result.ticks.iter().filter(|t| t.walking) {
            grow(t.com[0], t.com[1]);
        }
    }
    if !(x0 <= x1 && y0 <= y1) {
        (x0, x1, y0, y1) = (-0.5, 0.5, -0.5, 0.5);
    }
    let pad = 0.15;
    let (mut xr, mut yr) = ((x0 - pad)..(x1 + pad), (y0 - pad)..(y1 + pad));
    // equal scale: plot area width is WIDTH minus label areas and margins
    let (plot_w, extra_h) = ((WIDTH - 70 - 28) as f64, 40.0 + 16.0 + 34.0);
    let (xs, ys) = (xr.end - xr.start, yr.end - yr.start);
    let plot_h = (plot_w * ys / xs).clamp(220.0, 900.0);
    // widen whichever range is too short for the chosen panel shape
    let scale = (plot_w / xs).min(plot_h / ys);
    let (need_x, need_y) = (plot_w / scale, plot_h / scale);
    let (cx, cy) = ((xr.start + xr.end) / 2.0, (yr.start + yr.end) / 2.0);
    xr = (cx - need_x / 2.0)..(cx + need_x / 2.0);
    yr = (cy - need_y / 2.0)..(cy + need_y / 2.0);
    let panel_h = (plot_h + extra_h).round() as u32;
    let height = panel_h * runs.len().max(1) as u32;
    let root = BitMapBackend::new(path, (WIDTH, height)).into_drawing_area();
    root.fill(&WHITE).map_err(err).map_err(fail)?;
    let areas = root.split_evenly((runs.len().max(1), 1));
    for ((area, r), cs) in areas.iter().zip(runs).zip(&all_contacts) {
        draw_footprints(area, r, cs, xr.clone(), yr.clone()).map_err(fail)?;
    }
    root.present().map_err(err).map_err(fail)?;
    Ok(())
}

fn draw_footprints(
    area: &Area,
    r: &Run,
    cs: &[Vec<Vec<(f64, f64)>>; 2],
    xr: Range<f64>,
    yr: Range<f64>,
) -> Result<(), String> {
    let mut chart = ChartBuilder::on(area)
        .caption(format!("{}: footprints from above", r.name()), (FONT, 22))
        .margin(8)
        .margin_right(20)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(xr.clone(), yr.clone())
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .light_line_style(GRID)
        .max_light_lines(2)
        .bold_line_style(GRID.mix(0.0))
        .draw()
        .map_err(err)?;
    let pixels = chart.plotting_area().dim_in_pixel();
    for (side, (name, color)) in [("right sole", RIGHT_FOOT), ("left sole", LEFT_FOOT)]
        .into_iter()
        .enumerate()
    {
        let mut first = true;
        for rect in &cs[side] {
            chart
                .draw_series(std::iter::once(Polygon::new(
                    rect.clone(),
                    color.mix(0.25).filled(),
                )))
                .map_err(err)?;
            let mut closed = rect.clone();
            if let Some(&p) = rect.first() {
                closed.push(p);
            }
            let anno = chart
                .draw_series(std::iter::once(PathElement::new(
                    closed,
                    color.stroke_width(2),
                )))
                .map_err(err)?;
            if first {
                anno.label(name).legend(move |(x, y)| {
                    Rectangle::new([(x, y - 6), (x + 20, y + 6)], color.mix(0.5).filled())
                });
                first = false;
            }
        }
        // the sole's path (swing included)
        let path: Vec<(f64, f64)> = r
            .result
            .ticks
            .iter()
            .map(|t| {
                if t.walking {
                    (t.soles[side][0], t.soles[side][1])
                } else {
                    (f64::NAN, f64::NAN)
                }
            })
            .collect();
        for piece in pieces(&path, &xr, &yr, pixels) {
            chart
                .draw_series(LineSeries::new(piece, color.mix(0.6).stroke_width(1)))
                .map_err(err)?;
        }
    }
    // the multibody ZMP as dots: a chattering ZMP would hide all else as
    // a line
    let zmp_color = color_of(r);
    let dots: Vec<(f64, f64)> = r
        .result
        .ticks
        .iter()
        .enumerate()
        .filter(|(_, t)| t.walking)
        .map(|(k, _)| {
            let z = zmp_of(r, k);
            (z[0], z[1])
        })
        .filter(|p| xr.contains(&p.0) && yr.contains(&p.1))
        .collect();
    chart
        .draw_series(
            dots.iter()
                .map(|&p| Circle::new(p, 1, zmp_color.mix(0.5).filled())),
        )
        .map_err(err)?
        .label("ZMP (multibody, one dot per tick)")
        .legend(move |(x, y)| Circle::new((x + 10, y), 3, zmp_color.filled()));
    let mut series: Vec<NamedPath> = vec![
        (
            "reference ZMP",
            HUMAN,
            1,
            r.result
                .ticks
                .iter()
                .map(|t| (t.zmp_ref[0], t.zmp_ref[1]))
                .collect(),
        ),
        (
            "COM (controller)",
            BLACK,
            2,
            r.result
                .ticks
                .iter()
                .map(|t| (t.com[0], t.com[1]))
                .collect(),
        ),
    ];
    if !r.com_plant.is_empty() {
        series.push((
            "COM (plant)",
            RGBColor(120, 120, 120),
            2,
            r.com_plant
                .iter()
                .zip(&r.result.ticks)
                .map(|(c, t)| {
                    if t.walking {
                        (c[0], c[1])
                    } else {
                        (f64::NAN, f64::NAN)
                    }
                })
                .collect(),
        ));
    }
    for (name, color, width, pts) in series {
        let style = color.stroke_width(width);
        let mut first = true;
        for piece in pieces(&pts, &xr, &yr, pixels) {
            let anno = chart
                .draw_series(LineSeries::new(piece, style))
                .map_err(err)?;
            if first {
                anno.label(name)
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
                first = false;
            }
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.5))
        .label_font((FONT, 15))
        .draw()
        .map_err(err)?;
    Ok(())
}

/// Writes every plot of [`PLOT_FILES`] into `dir`; returns their paths.
pub fn write_all(dir: &Path, runs: &[Run]) -> Result<Vec<PathBuf>, ReportError> {
    let draw: [PlotFn; 5] = [knees, foot, com_body, zmp, footprints];
    let mut out = Vec::new();
    for (name, f) in PLOT_FILES.iter().zip(draw) {
        let path = dir.join(name);
        f(&path, runs)?;
        out.push(path);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segments_split_at_nan() {
        let p = [
            (0.0, 1.0),
            (1.0, f64::NAN),
            (2.0, 1.0),
            (3.0, 2.0),
            (f64::INFINITY, 0.0),
        ];
        let s = segments(&p);
        assert_eq!(s.len(), 2);
        assert_eq!(s[0], &p[..1]);
        assert_eq!(s[1], &p[2..4]);
    }

    #[test]
    fn clipping_keeps_what_is_inside() {
        let (xr, yr) = (0.0..10.0, -1.0..1.0);
        // inside
        assert_eq!(
            clip_segment((1.0, 0.0), (2.0, 0.5), &xr, &yr),
            Some(((1.0, 0.0), (2.0, 0.5)))
        );
        // leaves through the top at y = 1
        let (a, b) = clip_segment((1.0, 0.0), (2.0, 1e9), &xr, &yr).unwrap();
        assert_eq!(a, (1.0, 0.0));
        assert!((b.1 - 1.0).abs() < 1e-12 && (b.0 - 1.0).abs() < 1e-6);
        // wholly outside
        assert_eq!(clip_segment((1.0, 2.0), (2.0, 3.0), &xr, &yr), None);
        // a zigzag between inside and far outside: every piece inside
        let zig: Vec<(f64, f64)> = (0..100)
            .map(|k| (k as f64 * 0.1, if k % 2 == 0 { 0.0 } else { -1e6 }))
            .collect();
        let pieces = clip_polyline(&zig, &xr, &yr);
        assert_eq!(pieces.len(), 50);
        for p in pieces.iter().flatten() {
            assert!(
                xr.contains(&p.0) && p.1 >= -1.0 - 1e-9 && p.1 <= 1.0,
                "{p:?}"
            );
        }
    }

    #[test]
    fn hairpins_are_split() {
        let p = vec![(0.0, 0.0), (1.0, 1.0), (2.0, 0.0), (3.0, 0.1), (4.0, 0.2)];
        // with y stretched, (1,1)->(2,0) still goes forward in x: no split
        assert_eq!(split_hairpins(p.clone(), (10.0, 10.0)).len(), 1);
        let back = vec![(0.0, 0.0), (1.0, 0.0), (0.5, 0.0), (2.0, 0.0)];
        let s = split_hairpins(back.clone(), (10.0, 10.0));
        assert_eq!(s.len(), 3);
        assert_eq!(s[1][0], (1.0, 0.0));
        // at one pixel per unit, 0.5 is too close to 1.0 to be drawn; the
        // last point always is
        assert_eq!(
            split_hairpins(back, (1.0, 1.0)),
            vec![vec![(0.0, 0.0), (2.0, 0.0)]]
        );
    }

    #[test]
    fn ranges_ignore_nothing_finite() {
        let mut p = Panel::new("t", "x", "y");
        p.lines.push(Line {
            label: None,
            color: HUMAN,
            width: 1,
            points: vec![(f64::NAN, f64::NAN)],
            sets_range: true,
        });
        let (x, y) = ranges(&p);
        assert_eq!((x.start, x.end, y.start, y.end), (0.0, 1.0, 0.0, 1.0));
        // wild values widen the range by at most the others' span, and 0.3
        p.lines.push(Line {
            label: None,
            color: HUMAN,
            width: 1,
            points: vec![(0.0, 0.0), (1.0, 1.0)],
            sets_range: true,
        });
        p.lines.push(Line {
            label: None,
            color: HUMAN,
            width: 1,
            points: vec![(0.5, 1e9)],
            sets_range: false,
        });
        let (_, y) = ranges(&p);
        assert!(y.end > 1.3 && y.end < 1.4, "{y:?}");
    }
}
