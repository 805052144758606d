//! The visual-input sentence (`{{visual_input}}` of prompt-v2): worded from the frames a request
//! carries, and, before any image is made, from the same rule `drkl decide` sends frames by.

use clap::Parser;
use drkl_test_support::{camera_images, scene_text, tiny_png};
use drkl_vlm::bev::BEV_VIEW;
use drkl_vlm::cli::{frames, visual_input, CameraArgs};
use drkl_vlm::request::{FrameSlot, ImageMime, VisualInput};
use drkl_vlm::Image;
use tiny_skia::Pixmap;

fn input(view: &str, offsets: &[f64]) -> VisualInput {
    VisualInput {
        frames: offsets
            .iter()
            .map(|&offset_s| FrameSlot {
                offset_s,
                view: view.to_string(),
            })
            .collect(),
    }
}

#[test]
fn the_sentence_says_how_many_images_how_far_apart_and_of_what() {
    let cases = [
        input(BEV_VIEW, &[-2.0, -1.5, -1.0, -0.5, 0.0]),
        input(BEV_VIEW, &[-1.0, -0.5, 0.0]),
        input(BEV_VIEW, &[0.0]),
        input("front camera", &[-2.0, -1.5, -1.0, -0.5, 0.0]),
        input("front camera", &[-0.5, 0.0]),
        input("front camera", &[0.0]),
        // A 1 Hz recording fills every other 2 Hz slot; a gap leaves uneven spacing.
        input(BEV_VIEW, &[-2.0, -1.0, 0.0]),
        input(BEV_VIEW, &[-2.0, -1.5, 0.0]),
        VisualInput {
            frames: vec![
                FrameSlot {
                    offset_s: -0.5,
                    view: "left camera".into(),
                },
                FrameSlot {
                    offset_s: 0.0,
                    view: "front camera".into(),
                },
            ],
        },
        VisualInput::default(),
    ];
    let text: Vec<String> = cases.iter().map(VisualInput::describe).collect();
    insta::assert_snapshot!(text.join("\n"), @r"
    You see five rendered bird's-eye views of the scene (ego-centred, the ego's heading up; not camera images), oldest first: four earlier frames sampled at 2 Hz (0.5 s apart), then the current frame. Each image follows a caption with its time relative to the current frame.
    You see three rendered bird's-eye views of the scene (ego-centred, the ego's heading up; not camera images), oldest first: two earlier frames sampled at 2 Hz (0.5 s apart), then the current frame. Each image follows a caption with its time relative to the current frame.
    You see one rendered bird's-eye view of the scene (ego-centred, the ego's heading up; not a camera image): the current frame, with no earlier frames.
    You see five front camera images, oldest first: four earlier frames sampled at 2 Hz (0.5 s apart), then the current frame. Each image follows a caption with its time relative to the current frame.
    You see two front camera images, oldest first: one earlier frame from 0.5 s before, then the current frame. Each image follows a caption with its time relative to the current frame.
    You see one front camera image: the current frame, with no earlier frames.
    You see three rendered bird's-eye views of the scene (ego-centred, the ego's heading up; not camera images), oldest first: two earlier frames sampled at 1 Hz (1 s apart), then the current frame. Each image follows a caption with its time relative to the current frame.
    You see three rendered bird's-eye views of the scene (ego-centred, the ego's heading up; not camera images), oldest first: two earlier frames from 2 and 1.5 s before, then the current frame. Each image follows a caption with its time relative to the current frame.
    You see two images (left camera and front camera), oldest first: one earlier frame from 0.5 s before, then the current frame. Each image follows a caption with its time relative to the current frame.
    You see no image of the scene; rely on the text below.
    ");
}

/// A scene of `times` (s), the last the current frame.
fn scene(times: &[f64]) -> drkl_scene::Scene {
    drkl_scene::parse_scene(&scene_text("visual", times, "[]"), "visual.json").unwrap()
}

#[derive(Parser)]
struct Camera {
    #[command(flatten)]
    camera: CameraArgs,
}

fn camera_args(args: &[&str]) -> CameraArgs {
    Camera::try_parse_from(std::iter::once("x").chain(args.iter().copied()))
        .unwrap()
        .camera
}

/// What `drkl prompt` words without images is what `drkl decide` then sends: the same frames
/// at the same times, for full and short history, 1 Hz recordings, and camera images.
#[test]
fn the_planned_input_is_the_input_sent() {
    let dir = std::env::temp_dir().join(format!("drkl-vlm-visual-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let images = camera_images(&dir, 3);
    let image_args: Vec<&str> = std::iter::once("--camera")
        .chain(images.iter().map(|p| p.to_str().unwrap()))
        .collect();
    let ten_hz: Vec<f64> = (0..=25).map(|i| f64::from(i) * 0.1).collect();
    let cases: [(&[f64], CameraArgs, usize); 6] = [
        (&ten_hz, CameraArgs::default(), 5),
        (&[0.0, 0.5, 1.0], CameraArgs::default(), 3),
        (&[0.0], CameraArgs::default(), 1),
        (&[0.0, 1.0, 2.0, 3.0], CameraArgs::default(), 3),
        (&ten_hz, camera_args(&image_args), 3),
        (
            &[0.0],
            camera_args(&[&image_args[..2], &["--camera-view", "dash cam"]].concat()),
            1,
        ),
    ];
    for (times, camera, n) in cases {
        let scene = scene(times);
        let planned = visual_input(&camera, &scene).unwrap();
        let sent = frames(&camera, &scene).unwrap();
        assert_eq!(sent.len(), n, "{times:?}");
        assert_eq!(planned, VisualInput::of(&sent), "{times:?}");
        assert_eq!(planned.describe(), VisualInput::of(&sent).describe());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The camera images of the tests, `drkl_test_support::tiny_png`: a PNG by its signature, and
/// one that decodes, 16 × 16 px.
#[test]
fn the_test_image_is_a_png_that_decodes() {
    let image = Image::from_bytes(tiny_png().to_vec()).expect("a PNG or JPEG signature");
    assert_eq!(image.mime, ImageMime::Png);
    let pixmap = Pixmap::decode_png(tiny_png()).expect("the test image decodes");
    assert_eq!((pixmap.width(), pixmap.height()), (16, 16));
}
