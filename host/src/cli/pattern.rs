//! `walkmimic pattern FILE [--plot OUT.png] [--json]`: the walking pattern
//! of a recording — footprints, reference ZMP and the COM of preview
//! control — with the tracking error of the cart-table ZMP; `--plot` draws
//! the footprints (sole rectangles), ZMP reference, cart-table ZMP and COM
//! from above, the ZMP tracking error against time, and y of ZMP and COM
//! against time.
use super::CliResult;
use super::footprints::{foot_name, load_and_run};
use crate::patterns::PatternRun;
use serde_json::json;
use std::path::PathBuf;

/// Arguments of `walkmimic pattern`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The recording (.bvh, .c3d, .mvnx).
    file: PathBuf,
    /// Write a PNG plot here.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Print the figures as JSON.
    #[arg(long)]
    json: bool,
}

/// ZMP tracking error figures (m) over the outputs from 1 s after the first
/// to 0.2 s before `t_last`: (rms, p95, max, count).
pub(crate) fn zmp_error(run: &PatternRun, t_last: f64) -> (f64, f64, f64, usize) {
    let t0 = run.outputs.first().map_or(0.0, |o| o.time) + 1.0;
    let mut e: Vec<f64> = run
        .outputs
        .iter()
        .filter(|o| o.time > t0 && o.time < t_last - 0.2)
        .map(|o| ((o.zmp[0] - o.zmp_ref[0]).powi(2) + (o.zmp[1] - o.zmp_ref[1]).powi(2)).sqrt())
        .collect();
    if e.is_empty() {
        return (f64::NAN, f64::NAN, f64::NAN, 0);
    }
    e.sort_by(f64::total_cmp);
    let rms = (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt();
    (rms, e[e.len() * 95 / 100], e[e.len() - 1], e.len())
}

/// Runs `walkmimic pattern`.
pub fn run_cli(args: Args) -> CliResult {
    let (rec, run, offset) = load_and_run(&args.file)?;
    let t_last = rec.samples.last().map_or(0.0, |s| s.time);
    let (rms, p95, max, n) = zmp_error(&run, t_last);
    if let Some(out) = &args.plot {
        plot(&run, out, &args.file.display().to_string())?;
    }
    if args.json {
        let doc = json!({
            "file": args.file.display().to_string(),
            "clock_offset": offset,
            "outputs": run.outputs.len(),
            "footprints": run.footprints().len(),
            "strikes": run.strikes().iter().map(|s| json!({"foot": foot_name(s.side), "t": s.time + offset})).collect::<Vec<_>>(),
            "zmp_error_m": {"rms": rms, "p95": p95, "max": max, "samples": n},
        });
        println!("{}", serde_json::to_string_pretty(&doc)?);
    } else {
        println!(
            "{}: {} footprints, {} delayed outputs; cart-table ZMP error in steady walking: rms {:.2} cm, p95 {:.2} cm, max {:.2} cm",
            args.file.display(),
            run.footprints().len(),
            run.outputs.len(),
            rms * 100.0,
            p95 * 100.0,
            max * 100.0
        );
        if let Some(out) = &args.plot {
            println!("plot: {}", out.display());
        }
    }
    Ok(())
}

#[cfg(not(feature = "plot"))]
fn plot(_: &PatternRun, _: &std::path::Path, _: &str) -> CliResult {
    Err("this walkmimic was built without the `plot` feature".into())
}

#[cfg(feature = "plot")]
fn plot(run: &PatternRun, out: &std::path::Path, title: &str) -> CliResult {
    use plotters::prelude::*;
    use walkmimic_core::robot::ROBOT;
    static FONT: std::sync::Once = std::sync::Once::new();
    let mut font_err = None;
    FONT.call_once(|| {
        if plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            epaint_default_fonts::UBUNTU_LIGHT,
        )
        .is_err()
        {
            font_err = Some("cannot load the plot font");
        }
    });
    if let Some(e) = font_err {
        return Err(e.into());
    }
    let err =
        |e: &dyn std::fmt::Display| -> Box<dyn std::error::Error> { format!("plot: {e}").into() };
    let root = BitMapBackend::new(out, (1400, 1000)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let (top, bottom) = root.split_vertically(560);
    let (bx, by) = bottom.split_vertically(220);
    // Top view bounds over footprints, ZMP and COM.
    let mut xs: Vec<f64> = Vec::new();
    let mut ys: Vec<f64> = Vec::new();
    for f in run.footprints() {
        xs.push(f.position[0]);
        ys.push(f.position[1]);
    }
    for o in &run.outputs {
        xs.extend([o.zmp_ref[0], o.com[0]]);
        ys.extend([o.zmp_ref[1], o.com[1]]);
    }
    let bounds = |v: &[f64]| {
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if lo.is_finite() && hi.is_finite() {
            (lo, hi)
        } else {
            (-1.0, 1.0)
        }
    };
    let (x0, x1) = bounds(&xs);
    let (y0, y1) = bounds(&ys);
    // Equal scales on both axes (plot area about 1330 x 490 pixels).
    let ppm = (1330.0 / (x1 - x0 + 0.4)).min(490.0 / (y1 - y0 + 0.4));
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let (hw, hh) = (0.5 * 1330.0 / ppm, 0.5 * 490.0 / ppm);
    let mut chart = ChartBuilder::on(&top)
        .caption(
            format!("{title}: footprints, ZMP and COM from above"),
            ("sans-serif", 22),
        )
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(50)
        .build_cartesian_2d((cx - hw)..(cx + hw), (cy - hh)..(cy + hh))
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .draw()
        .map_err(|e| err(&e))?;
    for f in run.footprints() {
        let sole = ROBOT.legs[f.side.index()].sole;
        let (s, c) = f.yaw.sin_cos();
        let corner =
            |x: f64, y: f64| (f.position[0] + c * x - s * y, f.position[1] + s * x + c * y);
        let poly = vec![
            corner(sole.x_min, sole.y_min),
            corner(sole.x_max, sole.y_min),
            corner(sole.x_max, sole.y_max),
            corner(sole.x_min, sole.y_max),
            corner(sole.x_min, sole.y_min),
        ];
        let color = if f.side == walkmimic_core::model::Side::Left {
            BLUE
        } else {
            RED
        };
        chart
            .draw_series(LineSeries::new(poly, color.stroke_width(2)))
            .map_err(|e| err(&e))?;
    }
    let step = (run.outputs.len() / 4000).max(1);
    chart
        .draw_series(LineSeries::new(
            run.outputs
                .iter()
                .step_by(step)
                .map(|o| (o.zmp_ref[0], o.zmp_ref[1])),
            BLACK.stroke_width(1),
        ))
        .map_err(|e| err(&e))?
        .label("reference ZMP")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
    chart
        .draw_series(LineSeries::new(
            run.outputs
                .iter()
                .step_by(step)
                .map(|o| (o.zmp[0], o.zmp[1])),
            GREEN.stroke_width(1),
        ))
        .map_err(|e| err(&e))?
        .label("cart-table ZMP")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], GREEN));
    chart
        .draw_series(LineSeries::new(
            run.outputs
                .iter()
                .step_by(step)
                .map(|o| (o.com[0], o.com[1])),
            MAGENTA.stroke_width(2),
        ))
        .map_err(|e| err(&e))?
        .label("COM")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], MAGENTA));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| err(&e))?;
    // Against time.
    let t0 = run.outputs.first().map_or(0.0, |o| o.time);
    let t1 = run.outputs.last().map_or(1.0, |o| o.time).max(t0 + 1e-3);
    // ZMP tracking error against time.
    let e: Vec<(f64, f64)> = run
        .outputs
        .iter()
        .step_by(step)
        .map(|o| {
            let d = ((o.zmp[0] - o.zmp_ref[0]).powi(2) + (o.zmp[1] - o.zmp_ref[1]).powi(2)).sqrt();
            (o.time, 100.0 * d)
        })
        .collect();
    let emax = e.iter().map(|p| p.1).fold(1.0, f64::max).min(10.0);
    let mut ch = ChartBuilder::on(&bx)
        .caption(
            "|cart-table ZMP - reference ZMP| against time (cm, clipped at 10)",
            ("sans-serif", 18),
        )
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(50)
        .build_cartesian_2d(t0..t1, 0.0..emax)
        .map_err(|e| err(&e))?;
    ch.configure_mesh()
        .x_desc("t (s)")
        .y_desc("error (cm)")
        .draw()
        .map_err(|e| err(&e))?;
    ch.draw_series(LineSeries::new(
        e.into_iter().map(|(t, v)| (t, v.min(emax))),
        RED.stroke_width(1),
    ))
    .map_err(|e| err(&e))?;
    ch.draw_series(LineSeries::new(
        [(t0, 1.0), (t1, 1.0)],
        BLACK.mix(0.5).stroke_width(1),
    ))
    .map_err(|e| err(&e))?;
    for (area, axis, name) in [(&by, 1usize, "y")] {
        let v: Vec<f64> = run
            .outputs
            .iter()
            .flat_map(|o| [o.zmp_ref[axis], o.zmp[axis], o.com[axis]])
            .collect();
        let (lo, hi) = bounds(&v);
        let pad = 0.05 * (hi - lo).max(0.05);
        let mut ch = ChartBuilder::on(area)
            .caption(
                format!("{name} against time: reference ZMP, cart-table ZMP, COM"),
                ("sans-serif", 18),
            )
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .build_cartesian_2d(t0..t1, (lo - pad)..(hi + pad))
            .map_err(|e| err(&e))?;
        ch.configure_mesh()
            .x_desc("t (s)")
            .y_desc(format!("{name} (m)"))
            .draw()
            .map_err(|e| err(&e))?;
        for (color, f) in [(BLACK, 0usize), (GREEN, 1usize), (MAGENTA, 2usize)] {
            ch.draw_series(LineSeries::new(
                run.outputs.iter().step_by(step).map(|o| {
                    let val = match f {
                        0 => o.zmp_ref[axis],
                        1 => o.zmp[axis],
                        _ => o.com[axis],
                    };
                    (o.time, val)
                }),
                color.stroke_width(if f == 2 { 2 } else { 1 }),
            ))
            .map_err(|e| err(&e))?;
        }
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}
