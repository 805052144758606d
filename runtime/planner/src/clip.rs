//! A scene with a logged future → the metric inputs of drkl-metrics ([`ClipInput`]).

use drkl_metrics::trajectory::{GRID_DT_S, GRID_STEPS};
use drkl_metrics::{ClipInput, MetricMap, ObjectBox, Point, Pose};
use drkl_scene::Scene;

use crate::map_geometry::{drivable_lane_polygons, intersection_polygons};
use crate::track::{
    centre_to_base_link, devkit_category, ego_current, ego_timeline, interpolate, timed_states,
};

/// States are matched to a grid time within half a grid step.
const MATCH_TOLERANCE_S: f64 = GRID_DT_S / 2.0;

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ClipError {
    #[error("scene `{0}`: the ego has no state at the current frame")]
    NoCurrentState(String),
    #[error("scene `{id}`: the logged ego future covers {covered_s:.1} s; scoring needs 5 s (add `ego.future` poses up to 5 s after the current frame)")]
    ShortFuture { id: String, covered_s: f64 },
}

/// Build the metric inputs. GT future and objects are sampled on the 0.1-s grid from the
/// current frame; objects are the agents whose logged states cover that time.
pub fn clip_input(scene: &Scene) -> Result<ClipInput, ClipError> {
    let now = ego_current(scene).ok_or_else(|| ClipError::NoCurrentState(scene.id.clone()))?;
    let timeline = ego_timeline(scene);
    let covered = timeline.last().map_or(0.0, |s| s.t - now.t);
    let horizon = GRID_DT_S * (GRID_STEPS - 1) as f64;
    if covered < horizon - MATCH_TOLERANCE_S {
        return Err(ClipError::ShortFuture {
            id: scene.id.clone(),
            covered_s: covered.max(0.0),
        });
    }
    let gt_future: Vec<Pose> = (0..GRID_STEPS)
        .filter_map(|k| interpolate(&timeline, now.t + k as f64 * GRID_DT_S, MATCH_TOLERANCE_S))
        .map(|s| centre_to_base_link(&s.pose))
        .collect();
    let tracks: Vec<_> = scene
        .agents
        .iter()
        .map(|a| (a, timed_states(scene, &a.states)))
        .collect();
    let objects: Vec<Vec<ObjectBox>> = (0..GRID_STEPS)
        .map(|k| {
            let t = now.t + k as f64 * GRID_DT_S;
            tracks
                .iter()
                .filter_map(|(a, track)| {
                    let s = interpolate(track, t, MATCH_TOLERANCE_S)?;
                    Some(ObjectBox {
                        track: a.id.to_string(),
                        category: devkit_category(a.category).to_string(),
                        centre: s.pose,
                        length: a.size.length,
                        width: a.size.width,
                        vx: s.vx,
                        vy: s.vy,
                    })
                })
                .collect()
        })
        .collect();
    let lanes = drivable_lane_polygons(&scene.map);
    let intersections = intersection_polygons(&scene.map);
    let map = (!lanes.is_empty() || !intersections.is_empty()).then(|| MetricMap {
        lanes,
        intersections,
        road_blocks: Vec::new(),
    });
    Ok(ClipInput {
        current: centre_to_base_link(&now.pose),
        current_speed: now.vx.hypot(now.vy),
        gt_future,
        objects,
        map,
        route: route_path(scene),
    })
}

/// The route path: the centrelines of the route's lanes, joined in order.
pub fn route_path(scene: &Scene) -> Option<Vec<Point>> {
    let route = scene.route.as_ref()?;
    let pts: Vec<Point> = route
        .lanes
        .iter()
        .filter_map(|id| scene.lane(id))
        .flat_map(|l| l.centerline.iter().map(|p| Point::new(p[0], p[1])))
        .collect();
    (pts.len() >= 2).then_some(pts)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth;

    #[test]
    fn synthetic_scenes_become_clips_and_the_human_scores_full_marks() {
        for i in 0..5 {
            let scene = synth::generate(9, i).unwrap();
            let clip = clip_input(&scene).unwrap();
            assert_eq!(clip.gt_future.len(), GRID_STEPS);
            assert_eq!(clip.objects.len(), GRID_STEPS);
            let s = drkl_metrics::score_clip(&clip.gt_future, &clip).unwrap();
            assert_eq!(s.nc, 1.0, "{}: the logged human collides", scene.id);
            assert_eq!(s.da, 1.0, "{}", scene.id);
            assert_eq!(s.hl, 1.0);
            assert!(s.ade < 1e-9);
        }
    }

    #[test]
    fn a_scene_without_a_future_is_refused_with_the_fix() {
        let mut scene = synth::generate(9, 0).unwrap();
        scene.ego.future.truncate(10);
        let err = clip_input(&scene).unwrap_err();
        assert!(err.to_string().contains("covers 1.0 s"), "{err}");
    }
}
