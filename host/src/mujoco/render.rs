//! Offscreen snapshots of a MuJoCo run, in a strip after \[P\] Fig. 5: the
//! robot seen from its right side at evenly spaced times, the camera
//! following the pelvis, each panel stamped with its time.
//!
//! Rendering needs an OpenGL context without a window: mujoco-rs opens one
//! through EGL (on a machine without a GPU, Mesa's software renderer:
//! Debian packages `libegl1`, `libegl-mesa0`, `libgl1-mesa-dri`). When no
//! context can be had, [`snapshot_strip`] says so in its error and the rest
//! of the report is unaffected.
use super::robot::{Frame, MujocoRobot};
use mujoco_rs::prelude::*;
use mujoco_rs::renderer::MjRenderer;
use std::path::Path;

/// Why snapshots could not be made.
#[derive(Debug)]
pub enum RenderError {
    /// No OpenGL context (no EGL, no Mesa) or the renderer failed.
    Renderer(String),
    /// No frames to draw.
    NoFrames,
    /// The PNG could not be written.
    Io(String),
}

impl std::fmt::Display for RenderError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RenderError::Renderer(m) => write!(
                f,
                "offscreen rendering failed ({m}); it needs EGL with an OpenGL driver \
                 (Debian: apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri)"
            ),
            RenderError::NoFrames => write!(f, "no frames were recorded"),
            RenderError::Io(m) => write!(f, "{m}"),
        }
    }
}

impl std::error::Error for RenderError {}

/// Picks `n` frames evenly spaced in `[t0, t1]` (the nearest recorded).
pub fn pick_frames(frames: &[Frame], t0: f64, t1: f64, n: usize) -> Vec<&Frame> {
    if frames.is_empty() || n == 0 {
        return Vec::new();
    }
    (0..n)
        .filter_map(|k| {
            let t = if n == 1 {
                t0
            } else {
                t0 + (t1 - t0) * k as f64 / (n - 1) as f64
            };
            frames.iter().min_by(|a, b| {
                (a.time - t)
                    .abs()
                    .partial_cmp(&(b.time - t).abs())
                    .unwrap_or(std::cmp::Ordering::Equal)
            })
        })
        .collect()
}

/// An RGB image.
pub struct Image {
    /// Width (pixels).
    pub width: usize,
    /// Height (pixels).
    pub height: usize,
    /// Rows top to bottom, RGB.
    pub rgb: Vec<u8>,
}

/// Renders `frames` of `robot`'s model, one panel of `panel` (width,
/// height) pixels each, side by side, the camera `distance` metres from the
/// pelvis on the robot's right, walking direction to the right.
pub fn render_strip(
    robot: &MujocoRobot,
    frames: &[&Frame],
    panel: (usize, usize),
    distance: f64,
) -> Result<Image, RenderError> {
    if frames.is_empty() {
        return Err(RenderError::NoFrames);
    }
    let model = robot.model();
    let (w, h) = panel;
    let mut renderer = MjRenderer::builder()
        .width(w as u32)
        .height(h as u32)
        .rgb(true)
        .depth(false)
        .build(model)
        .map_err(|e| RenderError::Renderer(format!("{e} ({e:?})")))?;
    let mut data = MjData::new(model);
    let mut strip = vec![255u8; w * frames.len() * h * 3];
    let stride = w * frames.len() * 3;
    let base = model
        .name_to_id(MjtObjBase::mjOBJ_BODY, &robot.mjcf().names.base_body)
        .unwrap_or(1);
    for (k, f) in frames.iter().enumerate() {
        data.qpos_mut().copy_from_slice(&f.qpos);
        data.forward();
        let p = data.xpos()[base];
        let mut cam = MjvCamera::new_free(model);
        cam.lookat = [p[0], p[1], 0.75];
        cam.distance = distance;
        // azimuth -90: the camera stands at -y (the robot's right) and
        // looks along +y, so the robot walks (+x) to the right
        cam.azimuth = -90.0;
        cam.elevation = -8.0;
        renderer.set_camera(cam);
        renderer
            .sync_data(&mut data)
            .map_err(|e| RenderError::Renderer(e.to_string()))?;
        renderer
            .render()
            .map_err(|e| RenderError::Renderer(e.to_string()))?;
        let rgb = renderer
            .rgb_flat()
            .ok_or_else(|| RenderError::Renderer("no RGB buffer".into()))?;
        for row in 0..h {
            let src = &rgb[row * w * 3..(row + 1) * w * 3];
            let dst = row * stride + k * w * 3;
            strip[dst..dst + w * 3].copy_from_slice(src);
        }
    }
    Ok(Image {
        width: w * frames.len(),
        height: h,
        rgb: strip,
    })
}

/// Stamps each panel of `image` (`panels` equal panels) with its time and
/// writes the PNG.
pub fn write_png(path: &Path, image: &mut Image, labels: &[String]) -> Result<(), RenderError> {
    use plotters::prelude::*;
    let panels = labels.len().max(1);
    let pw = image.width / panels;
    {
        let backend =
            BitMapBackend::with_buffer(&mut image.rgb, (image.width as u32, image.height as u32));
        let root = backend.into_drawing_area();
        static FONT: std::sync::Once = std::sync::Once::new();
        FONT.call_once(|| {
            // a malformed embedded font shows up as a drawing error below
            let _ = plotters::style::register_font(
                "walkmimic-snapshots",
                FontStyle::Normal,
                epaint_default_fonts::UBUNTU_LIGHT,
            );
        });
        let font = ("walkmimic-snapshots", 18.0).into_font().color(&BLACK);
        for (k, label) in labels.iter().enumerate() {
            let x = (k * pw + 8) as i32;
            root.draw(&Text::new(label.clone(), (x, 8), font.clone()))
                .map_err(|e| RenderError::Io(e.to_string()))?;
            if k > 0 {
                let xs = (k * pw) as i32;
                root.draw(&PathElement::new(
                    vec![(xs, 0), (xs, image.height as i32)],
                    RGBColor(200, 200, 200),
                ))
                .map_err(|e| RenderError::Io(e.to_string()))?;
            }
        }
        root.present().map_err(|e| RenderError::Io(e.to_string()))?;
    }
    let file = std::fs::File::create(path)
        .map_err(|e| RenderError::Io(format!("cannot write {}: {e}", path.display())))?;
    let mut enc = png::Encoder::new(
        std::io::BufWriter::new(file),
        image.width as u32,
        image.height as u32,
    );
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut writer = enc
        .write_header()
        .map_err(|e| RenderError::Io(format!("{}: {e}", path.display())))?;
    writer
        .write_image_data(&image.rgb)
        .map_err(|e| RenderError::Io(format!("{}: {e}", path.display())))?;
    Ok(())
}

/// Renders `n` snapshots between `t0` and `t1` into `path` (PNG strip).
pub fn snapshot_strip(
    robot: &MujocoRobot,
    path: &Path,
    t0: f64,
    t1: f64,
    n: usize,
) -> Result<(), RenderError> {
    let frames = pick_frames(robot.frames(), t0, t1, n);
    let mut image = render_strip(robot, &frames, (320, 480), 2.3)?;
    let labels: Vec<String> = frames
        .iter()
        .map(|f| format!("t = {:.2} s", f.time))
        .collect();
    write_png(path, &mut image, &labels)
}
