//! What a VLM is asked: the visual input O_s (the current frame and up to four history frames
//! at 2 Hz, each with a caption) and the prompt text p_s; and [`VisualInput`], the frames
//! without their images, from which the prompt's sentence about them is worded.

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
    /// Which template made the prompt (`prompt-v2`, `prompt-v1`, `template FILE`), recorded
    /// with the answer by [`crate::backend::replay::Recorder`]; `None` when the prompt came
    /// whole from elsewhere (`drkl decide --prompt FILE`).
    pub prompt_version: Option<String>,
}

/// The offsets of `n` camera images given oldest first, the current frame last: the last `n` of
/// [`FRAME_OFFSETS`] (0.5 s apart). `None` for more than [`FRAME_OFFSETS`] has slots.
pub fn camera_offsets(n: usize) -> Option<&'static [f64]> {
    FRAME_OFFSETS.get(FRAME_OFFSETS.len().checked_sub(n)?..)
}

/// One frame of the visual input without its image: its time and the view its caption names.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameSlot {
    /// Time relative to the current frame, s.
    pub offset_s: f64,
    /// The caption's view: a camera name, or [`crate::bev::BEV_VIEW`] for the rendered stand-in.
    pub view: String,
}

/// What the VLM is shown, without the images: the frames' times and views, oldest first. The
/// prompt's visual-input sentence ([`VisualInput::describe`], template `prompt-v2`'s
/// `{{visual_input}}`) is worded from it, so that the prompt says what the request carries.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct VisualInput {
    pub frames: Vec<FrameSlot>,
}

impl VisualInput {
    /// The visual input of frames about to be sent.
    pub fn of(frames: &[Frame]) -> VisualInput {
        VisualInput {
            frames: frames
                .iter()
                .map(|f| FrameSlot {
                    offset_s: f.offset_s,
                    view: f.view.clone(),
                })
                .collect(),
        }
    }

    /// The sentence that tells the VLM what it sees, e.g. (five rendered frames at 2 Hz)
    ///
    /// `You see five rendered bird's-eye views of the scene (ego-centred, the ego's heading up;
    /// not camera images), oldest first: four earlier frames sampled at 2 Hz (0.5 s apart),
    /// then the current frame. Each image follows a caption with its time relative to the
    /// current frame.`
    ///
    /// and for one camera image `You see one front camera image: the current frame, with no
    /// earlier frames.` Frames of different views are listed with their views; earlier frames
    /// at uneven spacing with their times.
    pub fn describe(&self) -> String {
        let n = self.frames.len();
        if n == 0 {
            return "You see no image of the scene; rely on the text below.".to_string();
        }
        let first = &self.frames[0].view;
        let one_view = self.frames.iter().all(|f| &f.view == first);
        let what = if !one_view {
            let mut views: Vec<String> = Vec::new();
            for f in &self.frames {
                if !views.contains(&f.view) {
                    views.push(f.view.clone());
                }
            }
            format!("{} images ({})", count_words(n), join_words(&views))
        } else if first == crate::bev::BEV_VIEW {
            if n == 1 {
                "one rendered bird's-eye view of the scene (ego-centred, the ego's heading up; \
                 not a camera image)"
                    .to_string()
            } else {
                format!(
                    "{} rendered bird's-eye views of the scene (ego-centred, the ego's heading \
                     up; not camera images)",
                    count_words(n)
                )
            }
        } else if n == 1 {
            format!("one {first} image")
        } else {
            format!("{} {first} images", count_words(n))
        };
        let current = self
            .frames
            .last()
            .is_some_and(|f| rounded(f.offset_s) == 0.0);
        let earlier: Vec<f64> = self
            .frames
            .iter()
            .map(|f| rounded(f.offset_s))
            .filter(|&t| t < 0.0)
            .collect();
        let timing = match (earlier.len(), current) {
            (0, true) => ": the current frame, with no earlier frames.".to_string(),
            (0, false) => format!(
                ", at {} relative to the current frame.",
                join_words(
                    &self
                        .frames
                        .iter()
                        .map(|f| seconds_label(f.offset_s))
                        .collect::<Vec<_>>()
                )
            ),
            (k, _) => {
                let steps: Vec<f64> = earlier
                    .windows(2)
                    .map(|w| w[1] - w[0])
                    .chain(current.then(|| -earlier[k - 1]))
                    .collect();
                let even = steps
                    .first()
                    .is_some_and(|&d| d > 0.0 && steps.iter().all(|&s| (s - d).abs() < 1e-6));
                let frames = if k == 1 { "frame" } else { "frames" };
                let spacing = if k == 1 {
                    format!("from {} s before", number(-earlier[0]))
                } else if even && current {
                    format!(
                        "sampled at {} Hz ({} s apart)",
                        number(1.0 / steps[0]),
                        number(steps[0])
                    )
                } else {
                    let ago: Vec<String> = earlier.iter().map(|t| number(-t)).collect();
                    format!("from {} s before", join_words(&ago))
                };
                let end = if current {
                    ", then the current frame"
                } else {
                    ", with no image of the current frame"
                };
                format!(
                    ", oldest first: {} earlier {frames} {spacing}{end}.",
                    count_words(k)
                )
            }
        };
        let captions = if n > 1 {
            " Each image follows a caption with its time relative to the current frame."
        } else {
            ""
        };
        format!("You see {what}{timing}{captions}")
    }
}

/// Times as the captions round them, to 0.1 s.
fn rounded(t: f64) -> f64 {
    let t = (t * 10.0).round() / 10.0;
    if t == 0.0 {
        0.0
    } else {
        t
    }
}

fn seconds_label(t: f64) -> String {
    format!("t={:.1} s", rounded(t))
}

/// A number with at most two decimals and no trailing zeros: 2, 0.5, 0.67.
fn number(x: f64) -> String {
    let s = format!("{x:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

fn count_words(n: usize) -> String {
    const WORDS: [&str; 11] = [
        "no", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten",
    ];
    WORDS
        .get(n)
        .map_or_else(|| n.to_string(), |w| w.to_string())
}

/// `a`, `a and b`, `a, b and c`.
fn join_words(items: &[String]) -> String {
    match items {
        [] => String::new(),
        [one] => one.clone(),
        [init @ .., last] => format!("{} and {last}", init.join(", ")),
    }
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
