//! One clip's NPS and ADE, and the mean over clips.

use serde::{Deserialize, Serialize};

use crate::clip::ClipInput;
use crate::geometry::{BufferedRegion, Polygon};
use crate::route::RouteLine;
use crate::terms::{collision, comfort, drivable, human, progress};
use crate::trajectory::{ade, normalize_to_grid, AdeConvention, Pose, TrajectoryError};

/// Weights of the non-gating terms (they sum to 1, so NPS needs no denominator).
pub const W_PROGRESS: f64 = 0.3;
pub const W_COMFORT: f64 = 0.2;
pub const W_HUMAN: f64 = 0.5;
/// The devkit buffers the drivable area by half a metre.
pub const DRIVABLE_BUFFER_M: f64 = 0.5;

/// The five terms, NPS and the displacement errors of one clip.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ClipScore {
    pub nc: f64,
    pub da: f64,
    pub ep: f64,
    pub cf: f64,
    pub hl: f64,
    pub nps: f64,
    /// Devkit ADE: mean over the 51 grid poses including t = 0.
    pub ade: f64,
    /// 10-point ADE at 0.5-s steps (t = 0.5 … 5 s).
    pub ade_10: f64,
    pub fde: f64,
}

/// NPS = NC · DA · (0.3·EP + 0.2·CF + 0.5·HL).
pub fn nps(nc: f64, da: f64, ep: f64, cf: f64, hl: f64) -> f64 {
    nc * da * (W_PROGRESS * ep + W_COMFORT * cf + W_HUMAN * hl)
}

/// Score a plan given in the map frame (any length the grid normaliser accepts).
pub fn score_clip(plan: &[Pose], clip: &ClipInput) -> Result<ClipScore, TrajectoryError> {
    let plan = normalize_to_grid(plan, &clip.current)?;
    let gt = normalize_to_grid(&clip.gt_future, &clip.current)?;
    let (region, lanes) = match &clip.map {
        Some(map) => {
            let members: Vec<Polygon> = map
                .lanes
                .iter()
                .chain(&map.intersections)
                .chain(&map.road_blocks)
                .cloned()
                .collect();
            let region = BufferedRegion::new(members, DRIVABLE_BUFFER_M);
            let lanes: Vec<Polygon> = map
                .lanes
                .iter()
                .filter(|p| p.is_usable())
                .cloned()
                .collect();
            (Some(region).filter(|r| !r.is_empty()), lanes)
        }
        None => (None, Vec::new()),
    };
    let route = clip.route.as_deref().and_then(RouteLine::from_route_path);
    let nc = collision::score(
        &plan,
        clip.current_speed,
        &clip.objects,
        region.as_ref(),
        &lanes,
    )
    .score;
    let da = drivable::score(&plan, region.as_ref());
    let ep = progress::score(&plan, &gt, route.as_ref()).score;
    let cf = comfort::score(&plan).score;
    let fde = human::fde(&plan, &gt);
    let hl = human::score_from_fde(fde);
    Ok(ClipScore {
        nc,
        da,
        ep,
        cf,
        hl,
        nps: nps(nc, da, ep, cf, hl),
        ade: ade(&plan, &gt, AdeConvention::Grid51),
        ade_10: ade(&plan, &gt, AdeConvention::HalfSecond10),
        fde,
    })
}

/// Plan given in the key-frame ego frame (the submission's frame) → map frame.
pub fn ego_plan_to_map(plan: &[Pose], current: &Pose) -> Vec<Pose> {
    plan.iter().map(|p| current.compose(p)).collect()
}

/// The mean of every field over clips (the benchmark's clip score is the mean).
pub fn mean(scores: &[ClipScore]) -> Option<ClipScore> {
    if scores.is_empty() {
        return None;
    }
    let n = scores.len() as f64;
    let avg = |f: fn(&ClipScore) -> f64| scores.iter().map(f).sum::<f64>() / n;
    Some(ClipScore {
        nc: avg(|s| s.nc),
        da: avg(|s| s.da),
        ep: avg(|s| s.ep),
        cf: avg(|s| s.cf),
        hl: avg(|s| s.hl),
        nps: avg(|s| s.nps),
        ade: avg(|s| s.ade),
        ade_10: avg(|s| s.ade_10),
        fde: avg(|s| s.fde),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::clip::{MetricMap, ObjectBox};
    use crate::geometry::Point;

    fn straight_clip() -> ClipInput {
        let lane = Polygon::new(vec![
            Point::new(-20.0, -1.75),
            Point::new(200.0, -1.75),
            Point::new(200.0, 1.75),
            Point::new(-20.0, 1.75),
        ]);
        ClipInput {
            current: Pose::new(0.0, 0.0, 0.0),
            current_speed: 10.0,
            // 10 poses at 0.5 s, 10 m/s
            gt_future: (1..=10)
                .map(|i| Pose::new(5.0 * i as f64, 0.0, 0.0))
                .collect(),
            objects: vec![vec![]],
            map: Some(MetricMap {
                lanes: vec![lane],
                ..MetricMap::default()
            }),
            route: Some(vec![Point::new(-20.0, 0.0), Point::new(200.0, 0.0)]),
        }
    }

    #[test]
    fn nps_weights() {
        assert!((nps(1.0, 1.0, 1.0, 1.0, 1.0) - 1.0).abs() < 1e-12);
        assert!((nps(1.0, 1.0, 0.5, 0.0, 0.5) - 0.4).abs() < 1e-12);
        assert_eq!(nps(0.5, 1.0, 1.0, 1.0, 1.0), 0.5);
        assert_eq!(nps(1.0, 0.0, 1.0, 1.0, 1.0), 0.0);
    }

    #[test]
    fn replaying_the_human_scores_full_marks() {
        let clip = straight_clip();
        let s = score_clip(&clip.gt_future, &clip).unwrap();
        assert_eq!((s.nc, s.da, s.ep, s.cf, s.hl), (1.0, 1.0, 1.0, 1.0, 1.0));
        assert_eq!(s.nps, 1.0);
        assert!(s.ade.abs() < 1e-12);
    }

    #[test]
    fn a_plan_at_half_speed_scores_by_hand() {
        let clip = straight_clip();
        let plan: Vec<Pose> = (1..=10)
            .map(|i| Pose::new(2.5 * i as f64, 0.0, 0.0))
            .collect();
        let s = score_clip(&plan, &clip).unwrap();
        // progress 25 of 50 m; FDE 25 m → HL 0.
        assert!((s.ep - 0.5).abs() < 1e-9);
        assert_eq!(s.hl, 0.0);
        assert!((s.fde - 25.0).abs() < 1e-9);
        // 51-point ADE: the error grows linearly from 0 to 25 m → mean 12.5 m
        assert!((s.ade - 12.5).abs() < 1e-9);
        // 10-point ADE: mean of 2.5·i for i = 1..10 = 13.75
        assert!((s.ade_10 - 13.75).abs() < 1e-9);
        assert!((s.nps - (0.3 * 0.5 + 0.2 * s.cf)).abs() < 1e-12);
    }

    #[test]
    fn a_collision_gates_the_score() {
        let mut clip = straight_clip();
        clip.objects = vec![vec![ObjectBox {
            track: "stopped".into(),
            category: "vehicle.car".into(),
            centre: Pose::new(20.0, 0.0, 0.0),
            length: 4.5,
            width: 1.9,
            vx: 0.0,
            vy: 0.0,
        }]];
        let s = score_clip(&clip.gt_future, &clip).unwrap();
        assert_eq!(s.nc, 0.0);
        assert_eq!(s.nps, 0.0);
    }

    #[test]
    fn ego_frame_plans_are_placed_at_the_current_pose() {
        let current = Pose::new(10.0, 5.0, std::f64::consts::FRAC_PI_2);
        let out = ego_plan_to_map(&[Pose::new(2.0, 0.0, 0.0)], &current);
        assert!((out[0].x - 10.0).abs() < 1e-12 && (out[0].y - 7.0).abs() < 1e-12);
    }
}
