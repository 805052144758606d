//! Render the bird's-eye-view stand-in frames of a scene file as PNGs, to look at them:
//! `cargo run -p drkl-vlm --example render_bev -- SCENE.json OUT_DIR`.

use drkl_vlm::bev::{self, BevStyle};
use std::path::PathBuf;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [scene, out] = args.as_slice() else {
        eprintln!("usage: render_bev SCENE.json OUT_DIR");
        std::process::exit(2);
    };
    let scene = match drkl_scene::read_scene(&PathBuf::from(scene)) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    };
    let frames = match bev::scene_frames(&scene, BevStyle::default()) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    };
    for (i, frame) in frames.iter().enumerate() {
        let path = PathBuf::from(out).join(format!("{}-{i}.png", scene.id));
        if let Err(e) = std::fs::write(&path, &frame.image.bytes) {
            eprintln!("{}: {e}", path.display());
            std::process::exit(1);
        }
        println!("{} {}", path.display(), frame.caption());
    }
}
