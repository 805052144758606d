//! The visual stand-in for scenes without camera images: a rendered bird's-eye view (PNG) of
//! the structured scene, ego-centred with the ego heading pointing up. It shows what the scene
//! format knows — lanes, crosswalks, stop lines, agents by kind, the ego — and nothing a camera
//! would add (appearance, lighting, occlusion), so it is documented as a stand-in.

use crate::request::{sample_2hz, Frame, Image};
use tiny_skia::{Color, FillRule, LineCap, Paint, PathBuilder, Pixmap, Stroke, Transform};

/// A planar point `[x, y]` in metres, world frame.
pub type Point = [f64; 2];

/// The structured scene at one frame, as far as the renderer needs it.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BevScene {
    pub ego: Footprint,
    pub agents: Vec<BevAgent>,
    pub lanes: Vec<BevLane>,
    pub crosswalks: Vec<Vec<Point>>,
    pub stop_lines: Vec<[Point; 2]>,
}

/// A box: centre, heading (rad, counter-clockwise from +x), length along it, width across.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Footprint {
    pub position: Point,
    pub heading: f64,
    pub length: f64,
    pub width: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BevAgent {
    pub kind: AgentKind,
    pub footprint: Footprint,
}

/// How an agent is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AgentKind {
    Vehicle,
    /// Pedestrians, cyclists, animals.
    Vulnerable,
    Static,
}

#[derive(Debug, Clone, PartialEq)]
pub struct BevLane {
    pub centerline: Vec<Point>,
    pub width: f64,
}

/// Image size and covered area.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BevStyle {
    /// Square image side, pixels.
    pub size_px: u32,
    /// Metres from the ego to the image edge.
    pub half_extent_m: f64,
}

impl Default for BevStyle {
    fn default() -> Self {
        BevStyle {
            size_px: 448,
            half_extent_m: 40.0,
        }
    }
}

const BACKGROUND: (u8, u8, u8) = (24, 26, 30);
const LANE: (u8, u8, u8) = (78, 82, 90);
const LANE_CENTRE: (u8, u8, u8) = (150, 150, 130);
const CROSSWALK: (u8, u8, u8) = (220, 220, 220);
const STOP_LINE: (u8, u8, u8) = (235, 235, 235);
const VEHICLE: (u8, u8, u8) = (70, 140, 230);
const VULNERABLE: (u8, u8, u8) = (250, 150, 40);
const STATIC: (u8, u8, u8) = (200, 70, 60);
const EGO: (u8, u8, u8) = (60, 200, 90);

/// Render the scene as a PNG.
pub fn render(scene: &BevScene, style: BevStyle) -> Result<Image, String> {
    let size = style.size_px.max(16);
    let mut pixmap = Pixmap::new(size, size).ok_or("cannot allocate the BEV image")?;
    pixmap.fill(rgb(BACKGROUND));
    let view = View::new(&scene.ego, style, size);

    for lane in &scene.lanes {
        let width = (lane.width * view.scale) as f32;
        stroke_polyline(
            &mut pixmap,
            &view,
            &lane.centerline,
            width,
            LANE,
            LineCap::Butt,
        );
    }
    for lane in &scene.lanes {
        stroke_polyline(
            &mut pixmap,
            &view,
            &lane.centerline,
            1.0,
            LANE_CENTRE,
            LineCap::Butt,
        );
    }
    for polygon in &scene.crosswalks {
        fill_polygon(&mut pixmap, &view, polygon, CROSSWALK, 140);
    }
    for line in &scene.stop_lines {
        stroke_polyline(&mut pixmap, &view, line, 3.0, STOP_LINE, LineCap::Butt);
    }
    for agent in &scene.agents {
        let colour = match agent.kind {
            AgentKind::Vehicle => VEHICLE,
            AgentKind::Vulnerable => VULNERABLE,
            AgentKind::Static => STATIC,
        };
        draw_box(
            &mut pixmap,
            &view,
            &agent.footprint,
            colour,
            agent.kind != AgentKind::Static,
        );
    }
    draw_box(&mut pixmap, &view, &scene.ego, EGO, true);

    let bytes = pixmap
        .encode_png()
        .map_err(|e| format!("PNG encoding failed: {e}"))?;
    Image::from_bytes(bytes).ok_or_else(|| "the PNG encoder wrote no PNG".to_string())
}

/// World metres to image pixels: ego at the centre, ego heading up, left on the left.
struct View {
    origin: Point,
    cos: f64,
    sin: f64,
    scale: f64,
    centre: f64,
}

impl View {
    fn new(ego: &Footprint, style: BevStyle, size: u32) -> Self {
        let half = style.half_extent_m.max(1.0);
        View {
            origin: ego.position,
            cos: ego.heading.cos(),
            sin: ego.heading.sin(),
            scale: f64::from(size) / (2.0 * half),
            centre: f64::from(size) / 2.0,
        }
    }

    fn px(&self, p: Point) -> (f32, f32) {
        let (dx, dy) = (p[0] - self.origin[0], p[1] - self.origin[1]);
        let forward = dx * self.cos + dy * self.sin;
        let left = -dx * self.sin + dy * self.cos;
        (
            (self.centre - left * self.scale) as f32,
            (self.centre - forward * self.scale) as f32,
        )
    }
}

fn rgb((r, g, b): (u8, u8, u8)) -> Color {
    Color::from_rgba8(r, g, b, 255)
}

fn paint((r, g, b): (u8, u8, u8), alpha: u8) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color_rgba8(r, g, b, alpha);
    p.anti_alias = true;
    p
}

fn stroke_polyline(
    pixmap: &mut Pixmap,
    view: &View,
    points: &[Point],
    width: f32,
    colour: (u8, u8, u8),
    cap: LineCap,
) {
    let mut pb = PathBuilder::new();
    for (i, p) in points.iter().enumerate() {
        let (x, y) = view.px(*p);
        if i == 0 {
            pb.move_to(x, y);
        } else {
            pb.line_to(x, y);
        }
    }
    if let Some(path) = pb.finish() {
        let stroke = Stroke {
            width: width.max(0.5),
            line_cap: cap,
            ..Stroke::default()
        };
        pixmap.stroke_path(
            &path,
            &paint(colour, 255),
            &stroke,
            Transform::identity(),
            None,
        );
    }
}

fn fill_polygon(
    pixmap: &mut Pixmap,
    view: &View,
    points: &[Point],
    colour: (u8, u8, u8),
    alpha: u8,
) {
    let mut pb = PathBuilder::new();
    for (i, p) in points.iter().enumerate() {
        let (x, y) = view.px(*p);
        if i == 0 {
            pb.move_to(x, y);
        } else {
            pb.line_to(x, y);
        }
    }
    pb.close();
    if let Some(path) = pb.finish() {
        pixmap.fill_path(
            &path,
            &paint(colour, alpha),
            FillRule::Winding,
            Transform::identity(),
            None,
        );
    }
}

/// A footprint box, with a notch at the front for moving participants so heading is visible.
fn draw_box(pixmap: &mut Pixmap, view: &View, f: &Footprint, colour: (u8, u8, u8), arrow: bool) {
    // Small objects still get a few pixels, and a nose only where it leaves the colour visible.
    let min = 3.0 / view.scale;
    let arrow = arrow && f.length * view.scale >= 8.0;
    let (hl, hw) = (f.length.max(min) / 2.0, f.width.max(min) / 2.0);
    let (c, s) = (f.heading.cos(), f.heading.sin());
    let at = |along: f64, across: f64| -> Point {
        [
            f.position[0] + along * c - across * s,
            f.position[1] + along * s + across * c,
        ]
    };
    let corners = [at(hl, hw), at(-hl, hw), at(-hl, -hw), at(hl, -hw)];
    fill_polygon(pixmap, view, &corners, colour, 255);
    if arrow {
        let nose = [
            at(hl, 0.0),
            at(hl - hl.min(hw), hw * 0.6),
            at(hl - hl.min(hw), -hw * 0.6),
        ];
        fill_polygon(pixmap, view, &nose, (250, 250, 250), 220);
    }
}

/// The caption view of a rendered frame.
pub const BEV_VIEW: &str = "bird's-eye view (rendered)";

/// The structured scene at frame `frame`, as the renderer sees it. Agents without a state at
/// that frame are left out; the ego must have one.
pub fn from_scene(scene: &drkl_scene::Scene, frame: i64) -> Result<BevScene, String> {
    use drkl_scene::Category;
    let at = |states: &[drkl_scene::State]| states.iter().find(|s| s.frame == frame).copied();
    let ego = at(&scene.ego.states).ok_or_else(|| {
        format!(
            "scene `{}`: the ego has no state at frame {frame}, so no bird's-eye view can be drawn",
            scene.id
        )
    })?;
    let footprint = |s: drkl_scene::State, size: drkl_scene::Size| Footprint {
        position: s.position,
        heading: s.heading,
        length: size.length,
        width: size.width,
    };
    let agents = scene
        .agents
        .iter()
        .filter_map(|a| {
            let kind = match a.category {
                Category::Pedestrian | Category::Bicycle | Category::Animal => {
                    AgentKind::Vulnerable
                }
                c if c.is_static() => AgentKind::Static,
                _ => AgentKind::Vehicle,
            };
            at(&a.states).map(|s| BevAgent {
                kind,
                footprint: footprint(s, a.size),
            })
        })
        .collect();
    Ok(BevScene {
        ego: footprint(ego, scene.ego.size),
        agents,
        lanes: scene
            .map
            .lanes
            .iter()
            .map(|l| BevLane {
                centerline: l.centerline.clone(),
                width: l.width,
            })
            .collect(),
        crosswalks: scene
            .map
            .crosswalks
            .iter()
            .map(|c| c.polygon.clone())
            .collect(),
        stop_lines: scene.map.stop_lines.iter().map(|s| s.points).collect(),
    })
}

/// Which of the scene's frames the visual input shows, without rendering them: for each 2 Hz
/// slot the scene fills ([`crate::request::sample_2hz`]), `(slot offset, scene frame id)`, oldest
/// first, the current frame last. [`scene_frames`] renders these; `drkl prompt` words its
/// visual-input sentence from them.
pub fn scene_slots(scene: &drkl_scene::Scene) -> Result<Vec<(f64, i64)>, String> {
    let current = scene.frame(scene.current_frame).ok_or_else(|| {
        format!(
            "scene `{}`: current_frame {} is not among its frames",
            scene.id, scene.current_frame
        )
    })?;
    let past: Vec<&drkl_scene::Frame> = scene.frames.iter().filter(|f| f.t <= current.t).collect();
    let times: Vec<f64> = past.iter().map(|f| f.t).collect();
    Ok(sample_2hz(&times, current.t)
        .into_iter()
        .map(|(offset_s, i)| (offset_s, past[i].id))
        .collect())
}

/// The visual input for a scene without camera images: the current frame and the history frames
/// at 2 Hz that the scene has ([`scene_slots`]), each rendered as a BEV.
pub fn scene_frames(scene: &drkl_scene::Scene, style: BevStyle) -> Result<Vec<Frame>, String> {
    scene_slots(scene)?
        .into_iter()
        .map(|(offset_s, frame)| {
            let image = render(&from_scene(scene, frame)?, style)?;
            Ok(Frame {
                offset_s,
                view: BEV_VIEW.to_string(),
                image,
            })
        })
        .collect()
}
