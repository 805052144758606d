//! `drkl plan`: one scene → d_s (from the decision chain) → the planner → the trajectory as JSON
//! (51 poses at 0.1 s, t = 0 … 5 s, in the current base-link frame, as the devkit expects) and a
//! PNG of it over the BEV raster.

use drkl_metrics::Pose;
use drkl_scene::Scene;
use serde::Serialize;

use crate::batch::Sample;
use crate::clip::clip_input;
use crate::command::source::{Origin, SourcedDecision};
use crate::features;
use crate::planner::Planner;
use crate::plot::trajectory_over_bev_png;
use crate::PlannerError;

/// The trajectory file.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrajectoryFile {
    pub scene: String,
    /// `ego`: the current base-link (rear-axle) pose of the ego is the origin, x forward, y left.
    pub coordinate_frame: String,
    pub trajectory_dt_s: f64,
    pub trajectory_horizon_s: f64,
    pub trajectory_steps: usize,
    /// `[dx, dy, dyaw]` × 51, from t = 0 (the origin) to 5 s.
    pub trajectory: Vec<[f64; 3]>,
    /// The denoiser's own waypoints at t = 0.5 … 5 s.
    pub waypoints_0_5s: Vec<[f64; 3]>,
    /// The origin in the scene's map frame (`[x, y, yaw]`).
    pub origin_map: [f64; 3],
    pub decision: DecisionSummary,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DecisionSummary {
    pub lon: String,
    pub lat: String,
    pub origin: Origin,
    /// Where d_s came from (hidden states of a backend, or the fallback table).
    pub repr_source: serde_json::Value,
}

fn triple(p: &Pose) -> [f64; 3] {
    [p.x, p.y, p.yaw]
}

/// A scene's plan and its PNG as bytes, for a caller that writes both files as one step.
pub fn plan_scene_with_png(
    planner: &Planner,
    scene: &Scene,
    decision: &SourcedDecision,
) -> Result<(TrajectoryFile, Vec<u8>), PlannerError> {
    let f = features::extract(scene).map_err(|e| PlannerError::Output {
        path: scene.id.clone(),
        detail: e.to_string(),
    })?;
    planner.check_decision(&scene.id, &decision.repr)?;
    let sample = Sample::with_decision(f.clone(), &decision.repr, decision.command);
    let planned = planner.plan(&[&sample])?.remove(0);
    let grid = planned.grid();
    // The logged future, when the scene has one, drawn in green beside the plan.
    let logged: Option<Vec<Pose>> = clip_input(scene)
        .ok()
        .map(|c| c.gt_future.iter().map(|p| f.origin.relative(p)).collect());
    let image = trajectory_over_bev_png(&f, &[&grid], logged.as_deref())?;
    let file = TrajectoryFile {
        scene: scene.id.clone(),
        coordinate_frame: "ego".into(),
        trajectory_dt_s: drkl_metrics::GRID_DT_S,
        trajectory_horizon_s: planned.horizon_s(),
        trajectory_steps: grid.len(),
        trajectory: grid.iter().map(triple).collect(),
        waypoints_0_5s: planned.waypoints.iter().map(triple).collect(),
        origin_map: triple(&f.origin),
        decision: DecisionSummary {
            lon: decision.command.lon.as_str().into(),
            lat: decision.command.lat.as_str().into(),
            origin: decision.origin.clone(),
            repr_source: serde_json::to_value(&decision.repr.source).unwrap_or_default(),
        },
    };
    Ok((file, image))
}
