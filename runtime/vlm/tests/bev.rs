//! The bird's-eye-view stand-in: geometry of the rendering and the frames drawn for a scene.

use drkl_test_support::scene_text;
use drkl_vlm::bev::{self, AgentKind, BevAgent, BevLane, BevScene, BevStyle, Footprint};
use tiny_skia::Pixmap;

const STYLE: BevStyle = BevStyle {
    size_px: 200,
    half_extent_m: 20.0, // 5 px per metre
};

fn boxed(x: f64, y: f64, heading: f64) -> Footprint {
    Footprint {
        position: [x, y],
        heading,
        length: 4.0,
        width: 2.0,
    }
}

fn pixel(p: &Pixmap, x: u32, y: u32) -> (u8, u8, u8) {
    let c = p.pixel(x, y).unwrap();
    (c.red(), c.green(), c.blue())
}

fn draw(scene: &BevScene) -> Pixmap {
    let image = bev::render(scene, STYLE).unwrap();
    assert_eq!(image.mime.as_str(), "image/png");
    Pixmap::decode_png(&image.bytes).unwrap()
}

/// A scene seen from an ego at `ego` heading `heading`, with a vehicle 10 m ahead of it and a
/// pedestrian 5 m to its left, on a lane along its heading.
fn scene_around(ego: [f64; 2], heading: f64) -> BevScene {
    let (c, s) = (heading.cos(), heading.sin());
    let at = |fwd: f64, left: f64| [ego[0] + fwd * c - left * s, ego[1] + fwd * s + left * c];
    BevScene {
        ego: boxed(ego[0], ego[1], heading),
        agents: vec![
            BevAgent {
                kind: AgentKind::Vehicle,
                footprint: Footprint {
                    position: at(10.0, 0.0),
                    ..boxed(0.0, 0.0, heading)
                },
            },
            BevAgent {
                kind: AgentKind::Vulnerable,
                footprint: Footprint {
                    position: at(0.0, 5.0),
                    length: 1.0,
                    width: 1.0,
                    heading,
                },
            },
        ],
        lanes: vec![BevLane {
            centerline: vec![at(-30.0, 0.0), at(30.0, 0.0)],
            width: 3.5,
        }],
        crosswalks: vec![],
        stop_lines: vec![],
    }
}

#[test]
fn the_view_is_ego_centred_with_the_heading_up() {
    for (ego, heading) in [
        ([0.0, 0.0], 0.0),
        ([100.0, -40.0], std::f64::consts::FRAC_PI_2),
        ([3.0, 7.0], 2.5),
    ] {
        let p = draw(&scene_around(ego, heading));
        assert_eq!((p.width(), p.height()), (200, 200));
        // Ego (green) at the centre, a little behind its nose.
        assert_eq!(
            pixel(&p, 100, 104),
            (60, 200, 90),
            "ego at {ego:?}, heading {heading}"
        );
        // The vehicle 10 m ahead: 50 px above the centre (blue).
        assert_eq!(
            pixel(&p, 100, 54),
            (70, 140, 230),
            "vehicle ahead, heading {heading}"
        );
        // The pedestrian 5 m to the left: 25 px left of the centre (orange).
        assert_eq!(
            pixel(&p, 75, 100),
            (250, 150, 40),
            "pedestrian left, heading {heading}"
        );
        // Lane surface 1.2 m right of the ego, beside it; background 10 m to the right.
        assert_eq!(pixel(&p, 106, 120), (78, 82, 90), "lane, heading {heading}");
        assert_eq!(
            pixel(&p, 150, 100),
            (24, 26, 30),
            "background, heading {heading}"
        );
    }
}

/// A scene of `times` (s), the last the current frame, with a pedestrian standing 30 m ahead
/// in the current frame.
fn scene_json(times: &[f64]) -> String {
    let current = times.len() - 1;
    let pedestrian = format!(
        r#"[{{"id": 3, "category": "pedestrian", "size": {{"length": 0.6, "width": 0.6}},
              "states": [{{"frame": {current}, "position": [30.0, 4.0], "heading": 3.1, "velocity": [0.0, 0.0]}}]}}]"#
    );
    scene_text("bev-test", times, &pedestrian)
}

#[test]
fn a_scene_gets_its_current_frame_and_four_history_frames_at_2_hz() {
    // 10 Hz recording over 2.5 s: frames exist for every 2 Hz slot.
    let times: Vec<f64> = (0..=25).map(|i| f64::from(i) * 0.1).collect();
    let scene = drkl_scene::parse_scene(&scene_json(&times), "bev-test.json").unwrap();
    let frames = bev::scene_frames(&scene, STYLE).unwrap();
    let captions: Vec<String> = frames.iter().map(|f| f.caption()).collect();
    insta::assert_snapshot!(captions.join("\n"), @r"
    t=-2.0 s, bird's-eye view (rendered)
    t=-1.5 s, bird's-eye view (rendered)
    t=-1.0 s, bird's-eye view (rendered)
    t=-0.5 s, bird's-eye view (rendered)
    t=0.0 s, bird's-eye view (rendered)
    ");
    // The pedestrian has a state only at the current frame.
    let current = Pixmap::decode_png(&frames[4].image.bytes).unwrap();
    let oldest = Pixmap::decode_png(&frames[0].image.bytes).unwrap();
    let ped = |p: &Pixmap| {
        // 30 - 25 = 5 m ahead, 4 m left of the ego at t = 2.5 s.
        pixel(p, 80, 75)
    };
    assert_eq!(ped(&current), (250, 150, 40));
    assert_ne!(ped(&oldest), (250, 150, 40));
}

#[test]
fn a_short_scene_gets_the_history_it_has() {
    let scene = drkl_scene::parse_scene(&scene_json(&[0.0, 0.5, 1.0]), "short.json").unwrap();
    let frames = bev::scene_frames(&scene, STYLE).unwrap();
    let offsets: Vec<f64> = frames.iter().map(|f| f.offset_s).collect();
    assert_eq!(offsets, [-1.0, -0.5, 0.0]);
}
