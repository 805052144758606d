//! PNG output without a plotting stack: a small RGB canvas with lines and boxes, the loss curve
//! and a trajectory drawn over the BEV raster.

use drkl_metrics::Pose;

use crate::bev::{cell_of, BEV_SIZE};
use crate::features::SceneFeatures;
use crate::model::Stage;
use crate::track::BASE_LINK_OFFSET_M;
use crate::train::StepRecord;
use crate::PlannerError;

type Rgb = [u8; 3];

pub struct Canvas {
    w: usize,
    h: usize,
    px: Vec<u8>,
}

impl Canvas {
    pub fn new(w: usize, h: usize, bg: Rgb) -> Self {
        let px = bg.iter().copied().cycle().take(w * h * 3).collect();
        Self { w, h, px }
    }

    pub fn set(&mut self, x: i64, y: i64, c: Rgb) {
        if x >= 0 && y >= 0 && (x as usize) < self.w && (y as usize) < self.h {
            let i = (y as usize * self.w + x as usize) * 3;
            self.px[i..i + 3].copy_from_slice(&c);
        }
    }

    pub fn get(&self, x: usize, y: usize) -> Rgb {
        let i = (y * self.w + x) * 3;
        [self.px[i], self.px[i + 1], self.px[i + 2]]
    }

    /// A line `width` pixels thick.
    pub fn line(&mut self, (x0, y0): (f64, f64), (x1, y1): (f64, f64), c: Rgb, width: i64) {
        let steps = ((x1 - x0).abs().max((y1 - y0).abs()).ceil() as usize).max(1);
        for i in 0..=steps {
            let u = i as f64 / steps as f64;
            let (x, y) = (x0 + (x1 - x0) * u, y0 + (y1 - y0) * u);
            for dx in -(width / 2)..=(width / 2) {
                for dy in -(width / 2)..=(width / 2) {
                    self.set(x.round() as i64 + dx, y.round() as i64 + dy, c);
                }
            }
        }
    }

    pub fn fill_rect(&mut self, x0: usize, y0: usize, x1: usize, y1: usize, c: Rgb) {
        for y in y0..y1.min(self.h) {
            for x in x0..x1.min(self.w) {
                self.set(x as i64, y as i64, c);
            }
        }
    }

    /// The canvas as PNG bytes (callers write them, atomically, with their other outputs).
    pub fn png(&self) -> Result<Vec<u8>, PlannerError> {
        let err = |detail: String| PlannerError::Output {
            path: "<png>".into(),
            detail,
        };
        let mut bytes = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut bytes, self.w as u32, self.h as u32);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            let mut writer = enc.write_header().map_err(|e| err(e.to_string()))?;
            writer
                .write_image_data(&self.px)
                .map_err(|e| err(e.to_string()))?;
        }
        Ok(bytes)
    }
}

/// The total loss per step on a log scale as PNG bytes; stage 1 blue, stage 2 orange, the five
/// terms faint.
pub fn loss_curve_png(records: &[StepRecord]) -> Result<Vec<u8>, PlannerError> {
    loss_curve_canvas(records).png()
}

fn loss_curve_canvas(records: &[StepRecord]) -> Canvas {
    let (w, h, margin) = (800usize, 400usize, 30.0);
    let mut c = Canvas::new(w, h, [255, 255, 255]);
    let grey = [200, 200, 200];
    c.line((margin, margin), (margin, h as f64 - margin), [0, 0, 0], 1);
    c.line(
        (margin, h as f64 - margin),
        (w as f64 - margin, h as f64 - margin),
        [0, 0, 0],
        1,
    );
    if records.is_empty() {
        return c;
    }
    let vals: Vec<f32> = records.iter().map(|r| r.total.max(1e-6)).collect();
    let (lo, hi) = vals
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let (llo, lhi) = (
        f64::from(lo).ln(),
        f64::from(hi).ln().max(f64::from(lo).ln() + 1e-3),
    );
    let n = records.len().max(2) - 1;
    let px = |i: usize| margin + (w as f64 - 2.0 * margin) * i as f64 / n as f64;
    let py = |v: f32| {
        let l = f64::from(v.max(1e-6)).ln().clamp(llo, lhi);
        h as f64 - margin - (h as f64 - 2.0 * margin) * (l - llo) / (lhi - llo)
    };
    // decades as grid lines
    let mut d = llo.floor();
    while d <= lhi {
        let y = py(d.exp() as f32);
        c.line((margin, y), (w as f64 - margin, y), grey, 1);
        d += std::f64::consts::LN_10;
    }
    // a moving average keeps the noisy per-batch losses readable
    let smooth: Vec<f32> = (0..vals.len())
        .map(|i| {
            let a = i.saturating_sub(10);
            vals[a..=i].iter().sum::<f32>() / (i - a + 1) as f32
        })
        .collect();
    for i in 1..records.len() {
        c.line(
            (px(i - 1), py(vals[i - 1])),
            (px(i), py(vals[i])),
            [220, 220, 235],
            1,
        );
    }
    for i in 1..records.len() {
        let colour = match records[i].stage {
            Stage::DecisionOnly => [31, 119, 180],
            Stage::Full => [255, 127, 14],
        };
        c.line(
            (px(i - 1), py(smooth[i - 1])),
            (px(i), py(smooth[i])),
            colour,
            2,
        );
    }
    if let Some(switch) = records.iter().position(|r| r.stage == Stage::Full) {
        let x = px(switch);
        c.line((x, margin), (x, h as f64 - margin), [120, 120, 120], 1);
    }
    c
}

const SCALE: usize = 4;

fn to_px(p: &Pose) -> Option<(f64, f64)> {
    let (row, col) = cell_of(p.x, p.y)?;
    let frac_x = (p.x - crate::bev::cell_centre(row, col).0) / crate::bev::BEV_RESOLUTION_M + 0.5;
    let frac_y = (crate::bev::cell_centre(row, col).1 - p.y) / crate::bev::BEV_RESOLUTION_M + 0.5;
    Some((
        (col as f64 + frac_x) * SCALE as f64,
        (row as f64 + frac_y) * SCALE as f64,
    ))
}

/// The BEV raster (road grey, centrelines white, agents blue, static objects purple) with the ego
/// box, the logged future (green, when known) and each plan (first red, others in turn), as PNG
/// bytes.
pub fn trajectory_over_bev_png(
    f: &SceneFeatures,
    plans: &[&[Pose]],
    logged: Option<&[Pose]>,
) -> Result<Vec<u8>, PlannerError> {
    trajectory_canvas(f, plans, logged).png()
}

fn trajectory_canvas(f: &SceneFeatures, plans: &[&[Pose]], logged: Option<&[Pose]>) -> Canvas {
    let n = BEV_SIZE * SCALE;
    let mut c = Canvas::new(n, n, [30, 30, 30]);
    let plane = BEV_SIZE * BEV_SIZE;
    for row in 0..BEV_SIZE {
        for col in 0..BEV_SIZE {
            let cell = row * BEV_SIZE + col;
            let mut colour = if f.bev[cell] > 0.0 {
                [110, 110, 110]
            } else {
                [30, 30, 30]
            };
            if f.bev[plane + cell] > 0.0 {
                colour = [200, 200, 200];
            }
            let occ = f.bev[2 * plane + cell];
            if occ > 0.75 {
                colour = [60, 120, 230];
            } else if occ > 0.0 {
                colour = [160, 80, 200];
            }
            c.fill_rect(
                col * SCALE,
                row * SCALE,
                (col + 1) * SCALE,
                (row + 1) * SCALE,
                colour,
            );
        }
    }
    // ego box
    let corners = drkl_metrics::clip::ego_corners(&Pose::new(0.0, 0.0, 0.0));
    for i in 0..4 {
        let (a, b) = (corners[i], corners[(i + 1) % 4]);
        if let (Some(p), Some(q)) = (
            to_px(&Pose::new(a.x, a.y, 0.0)),
            to_px(&Pose::new(b.x, b.y, 0.0)),
        ) {
            c.line(p, q, [255, 255, 255], 1);
        }
    }
    let draw = |c: &mut Canvas, poses: &[Pose], colour: Rgb| {
        let mut prev = to_px(&Pose::new(BASE_LINK_OFFSET_M * 0.0, 0.0, 0.0));
        for p in poses {
            let cur = to_px(p);
            if let (Some(a), Some(b)) = (prev, cur) {
                c.line(a, b, colour, 2);
            }
            prev = cur;
        }
    };
    if let Some(gt) = logged {
        draw(&mut c, gt, [60, 200, 90]);
    }
    let palette: [Rgb; 3] = [[235, 50, 50], [250, 200, 40], [40, 220, 220]];
    for (i, plan) in plans.iter().enumerate() {
        draw(&mut c, plan, palette[i % palette.len()]);
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_and_png_output() {
        let mut c = Canvas::new(10, 10, [0, 0, 0]);
        c.line((0.0, 0.0), (9.0, 9.0), [255, 0, 0], 1);
        assert_eq!(c.get(5, 5), [255, 0, 0]);
        assert_eq!(c.get(5, 0), [0, 0, 0]);
        let bytes = c.png().unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
    }
}
