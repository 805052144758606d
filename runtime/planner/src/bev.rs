//! The BEV raster of the structured scene (the stand-in for the paper's camera BEV encoder):
//! 64 × 64 cells of 1 m in the current base-link frame, 16 m behind to 48 m ahead and 32 m to
//! each side. Channels: drivable lanes, lane centrelines, agent footprints (1 dynamic, 0.5
//! static), agent speed along the ego heading (/20 m/s).

use drkl_metrics::{Point, Pose};
use drkl_scene::Scene;

use crate::map_geometry::{drivable_lane_polygons, intersection_polygons};
use crate::track::{interpolate, timed_states};

pub const BEV_CHANNELS: usize = 4;
pub const BEV_SIZE: usize = 64;
pub const BEV_CELLS: usize = BEV_CHANNELS * BEV_SIZE * BEV_SIZE;
pub const BEV_RESOLUTION_M: f64 = 1.0;
/// Ego-frame x of the raster's first column (metres behind the rear axle).
pub const BEV_X_MIN_M: f64 = -16.0;
pub const BEV_Y_MAX_M: f64 = 32.0;
/// A cell is on a centreline within this distance of its centre: half a diagonal, so a line
/// through cell corners (a lane centre at a whole metre) still marks a cell.
const LINE_HALF_WIDTH_M: f64 = BEV_RESOLUTION_M * std::f64::consts::FRAC_1_SQRT_2;

/// Ego-frame coordinates of a cell centre; row 0 is the left edge (+y), column 0 the rear.
pub fn cell_centre(row: usize, col: usize) -> (f64, f64) {
    (
        BEV_X_MIN_M + (col as f64 + 0.5) * BEV_RESOLUTION_M,
        BEV_Y_MAX_M - (row as f64 + 0.5) * BEV_RESOLUTION_M,
    )
}

/// The cell that holds an ego-frame point, if inside the raster.
pub fn cell_of(x: f64, y: f64) -> Option<(usize, usize)> {
    let col = ((x - BEV_X_MIN_M) / BEV_RESOLUTION_M).floor();
    let row = ((BEV_Y_MAX_M - y) / BEV_RESOLUTION_M).floor();
    let n = BEV_SIZE as f64;
    (col >= 0.0 && col < n && row >= 0.0 && row < n).then_some((row as usize, col as usize))
}

pub fn rasterize(scene: &Scene, origin: &Pose, t_now: f64) -> Vec<f32> {
    let mut out = vec![0.0f32; BEV_CELLS];
    let plane = BEV_SIZE * BEV_SIZE;
    let to_map = |row: usize, col: usize| {
        let (x, y) = cell_centre(row, col);
        let p = origin.compose(&Pose::new(x, y, 0.0));
        Point::new(p.x, p.y)
    };
    let mut drivable = drivable_lane_polygons(&scene.map);
    drivable.extend(intersection_polygons(&scene.map));
    let centrelines: Vec<&Vec<[f64; 2]>> = scene.map.lanes.iter().map(|l| &l.centerline).collect();
    let reach = BEV_SIZE as f64 * BEV_RESOLUTION_M * 1.5;
    let near = |p: &Point| p.dist(Point::new(origin.x, origin.y)) < reach;
    let agents: Vec<(drkl_metrics::Polygon, f32, f32)> = scene
        .agents
        .iter()
        .filter_map(|a| {
            let s = interpolate(&timed_states(scene, &a.states), t_now, 0.05)?;
            let poly = drkl_metrics::geometry::box_polygon(
                s.pose.x,
                s.pose.y,
                a.size.length / 2.0,
                a.size.width / 2.0,
                s.pose.yaw,
            );
            let v_along = s.vx * origin.yaw.cos() + s.vy * origin.yaw.sin();
            let occupancy = if a.category.is_static() { 0.5 } else { 1.0 };
            Some((poly, occupancy, (v_along / 20.0) as f32))
        })
        .filter(|(p, _, _)| near(&p.centroid()))
        .collect();
    for row in 0..BEV_SIZE {
        for col in 0..BEV_SIZE {
            let p = to_map(row, col);
            let cell = row * BEV_SIZE + col;
            if drivable.iter().any(|poly| poly.contains(p)) {
                out[cell] = 1.0;
            }
            let on_centreline = centrelines.iter().any(|line| {
                line.windows(2).any(|w| {
                    drkl_metrics::geometry::point_segment_distance(
                        p,
                        Point::new(w[0][0], w[0][1]),
                        Point::new(w[1][0], w[1][1]),
                    ) <= LINE_HALF_WIDTH_M
                })
            });
            if on_centreline {
                out[plane + cell] = 1.0;
            }
            for (poly, occ, v) in &agents {
                if poly.contains(p) {
                    out[2 * plane + cell] = out[2 * plane + cell].max(*occ);
                    out[3 * plane + cell] = *v;
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth;
    use crate::track::{centre_to_base_link, ego_current};

    #[test]
    fn cells_and_centres_round_trip() {
        let (x, y) = cell_centre(10, 20);
        assert_eq!(cell_of(x, y), Some((10, 20)));
        assert_eq!(cell_of(-16.5, 0.0), None);
        assert_eq!(cell_of(0.0, 0.0), Some((32, 16)));
    }

    #[test]
    fn the_ego_lane_and_the_lead_show_up() {
        let scene = synth::generate(2, 1).unwrap(); // lead braking
        let now = ego_current(&scene).unwrap();
        let origin = centre_to_base_link(&now.pose);
        let bev = rasterize(&scene, &origin, now.t);
        let plane = BEV_SIZE * BEV_SIZE;
        let (row, col) = cell_of(5.0, 0.0).unwrap();
        assert_eq!(bev[row * BEV_SIZE + col], 1.0, "ego lane drivable");
        let (row, col) = cell_of(0.0, 20.0).unwrap();
        assert_eq!(
            bev[row * BEV_SIZE + col],
            0.0,
            "20 m left is off the 3-lane road"
        );
        // Every lane centre of the road (y = −3.5, 0, 3.5 m; the heading is 0) is drawn.
        for lane_y in [-3.5, 0.0, 3.5] {
            let (row, col) = cell_of(10.0, lane_y - origin.y).unwrap();
            assert_eq!(
                bev[plane + row * BEV_SIZE + col],
                1.0,
                "centreline at y = {lane_y}"
            );
        }
        let occupied = bev[2 * plane..3 * plane]
            .iter()
            .filter(|&&v| v > 0.0)
            .count();
        assert!(occupied >= 4, "the lead's footprint is rasterised");
    }
}
