//! What a VLM is asked: the visual input O_s (current frame plus four history frames at 2 Hz,
//! each with a caption) and the prompt text p_s.

use base64::Engine as _;
use std::path::Path;

/// The offsets (s, relative to the current frame) of the five frames the paper feeds the VLM:
/// four history frames at 2 Hz, then the current frame.
pub const FRAME_OFFSETS: [f64; 5] = [-2.0, -1.5, -1.0, -0.5, 0.0];

/// How far a recorded frame may lie from a 2 Hz slot and still fill it, s.
pub const SLOT_TOLERANCE: f64 = 0.125;

/// An encoded image.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Image {
    pub mime: ImageMime,
    pub bytes: Vec<u8>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImageMime {
    Png,
    Jpeg,
}

impl ImageMime {
    pub fn as_str(self) -> &'static str {
        match self {
            ImageMime::Png => "image/png",
            ImageMime::Jpeg => "image/jpeg",
        }
    }
}

impl Image {
    /// Recognise PNG or JPEG by their signatures.
    pub fn from_bytes(bytes: Vec<u8>) -> Option<Image> {
        let mime = if bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
            ImageMime::Png
        } else if bytes.starts_with(&[0xFF, 0xD8, 0xFF]) {
            ImageMime::Jpeg
        } else {
            return None;
        };
        Some(Image { mime, bytes })
    }

    /// Read a PNG or JPEG file; the error names the file and what is wrong with it.
    pub fn read(path: &Path) -> Result<Image, String> {
        let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
        Image::from_bytes(bytes).ok_or_else(|| {
            format!(
                "{}: not a PNG or JPEG image (the VLM backends send PNG or JPEG only)",
                path.display()
            )
        })
    }

    pub fn base64(&self) -> String {
        base64::engine::general_purpose::STANDARD.encode(&self.bytes)
    }

    /// The image as a `data:` URL, the form both chat completions and SGLang accept.
    pub fn data_url(&self) -> String {
        format!("data:{};base64,{}", self.mime.as_str(), self.base64())
    }
}

/// One captioned frame of the visual input.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Time relative to the current frame, s (0 for the current frame, negative before it).
    pub offset_s: f64,
    /// What the image shows: `front camera`, or `bird's-eye view (rendered)` for the stand-in.
    pub view: String,
    pub image: Image,
}

impl Frame {
    /// The caption sent before the image, e.g. `t=-1.5 s, front camera`.
    pub fn caption(&self) -> String {
        // Round first so that -0.04 does not print as "-0.0".
        let t = (self.offset_s * 10.0).round() / 10.0;
        let t = if t == 0.0 { 0.0 } else { t };
        format!("t={t:.1} s, {}", self.view)
    }
}

/// One request to a VLM.
#[derive(Debug, Clone, PartialEq)]
pub struct VlmRequest {
    /// The scene id; the replay backend looks recorded responses up by it.
    pub id: String,
    /// Oldest first, the current frame last.
    pub frames: Vec<Frame>,
    /// The full prompt p_s, including the format instructions.
    pub prompt: String,
}

/// Pick, for each 2 Hz slot of [`FRAME_OFFSETS`], the recorded frame nearest to it (within
/// [`SLOT_TOLERANCE`]). `times` are the frames' timestamps; returns `(slot offset, index into
/// times)` oldest first. Slots without a frame are left out (short scenes have less history).
pub fn sample_2hz(times: &[f64], current: f64) -> Vec<(f64, usize)> {
    FRAME_OFFSETS
        .iter()
        .filter_map(|&offset| {
            let target = current + offset;
            times
                .iter()
                .enumerate()
                .map(|(i, &t)| (i, (t - target).abs()))
                .filter(|&(_, d)| d <= SLOT_TOLERANCE)
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(i, _)| (offset, i))
        })
        .collect()
}
