//! drkl-geometry: the planar primitives that both the scene adapter (`drkl-scene`) and the
//! planning metrics (`drkl-metrics`) compute, kept in one place so the two cannot drift apart.
//!
//! Only operations whose two former copies gave the same floating-point result, bit for bit,
//! live here. Each crate keeps its own point type (nalgebra's `Vector2` in the adapter, a serde
//! `Point` in the metrics) and passes coordinates as `[x, y]`; the functions are `#[inline]`,
//! so the adapter's hot paths compile to the same arithmetic as before.
//!
//! Near-duplicates whose formulas differ stay with their crate, because moving them would change
//! output bits: point–segment distance (`hypot` in the metrics, `sqrt` of the squared norm in
//! the adapter), point in polygon (the metrics' test is strict on the boundary and interpolates
//! each edge from the other end), segment intersection (exact orientation signs in the metrics,
//! a parametric test with tolerances in the adapter) and bounding boxes (`f64::min`/`max` in the
//! metrics, nalgebra's `inf`/`sup`, which treat NaN differently, in the adapter).

/// 2-D cross product (the z component of `a × b`): `a.x·b.y − a.y·b.x`.
#[inline]
pub fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// The four corners of a rectangle centred at `centre` whose length runs along the unit vector
/// `dir` (the heading's cosine and sine), in the order front-left, front-right, rear-right,
/// rear-left (the nuPlan devkit's order, which the adapter's footprints also use).
///
/// With `f = dir · half_length` and `l = (−dir.y, dir.x) · half_width` the corners are
/// `centre + f + l`, `centre + f − l`, `centre − f − l` and `centre − f + l`, added left to
/// right.
#[inline]
pub fn box_corners(
    centre: [f64; 2],
    dir: [f64; 2],
    half_length: f64,
    half_width: f64,
) -> [[f64; 2]; 4] {
    let [cx, cy] = centre;
    let (fx, fy) = (dir[0] * half_length, dir[1] * half_length);
    let (lx, ly) = (-dir[1] * half_width, dir[0] * half_width);
    [
        [cx + fx + lx, cy + fy + ly],
        [cx + fx - lx, cy + fy - ly],
        [cx - fx - lx, cy - fy - ly],
        [cx - fx + lx, cy - fy + ly],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Inputs over signs, magnitudes and headings all round the circle (map coordinates far
    /// from the origin included).
    fn cases() -> impl Iterator<Item = ([f64; 2], f64, f64, f64)> {
        (0..400).map(|k| {
            let k = k as f64;
            let centre = [
                (k * 37.13).sin() * 10f64.powi((k as i32) % 7),
                (k * 11.7).cos() * -(10f64.powi((k as i32) % 5)),
            ];
            let yaw = -7.0 + 0.0357 * k;
            (centre, yaw, 0.1 + (k * 0.77) % 9.0, 0.05 + (k * 0.31) % 3.0)
        })
    }

    fn bits(c: &[[f64; 2]; 4]) -> [[u64; 2]; 4] {
        c.map(|p| p.map(f64::to_bits))
    }

    #[test]
    fn box_corners_are_the_metrics_former_formula_to_the_bit() {
        // drkl-metrics' `box_corners` before it moved here.
        fn former(cx: f64, cy: f64, half_l: f64, half_w: f64, yaw: f64) -> [[f64; 2]; 4] {
            let (s, c) = yaw.sin_cos();
            let dx = [half_l, half_l, -half_l, -half_l];
            let dy = [half_w, -half_w, -half_w, half_w];
            std::array::from_fn(|i| [cx + c * dx[i] - s * dy[i], cy + s * dx[i] + c * dy[i]])
        }
        for (centre, yaw, hl, hw) in cases() {
            let (s, c) = yaw.sin_cos();
            assert_eq!(
                bits(&box_corners(centre, [c, s], hl, hw)),
                bits(&former(centre[0], centre[1], hl, hw, yaw)),
                "{centre:?} {yaw} {hl} {hw}"
            );
        }
    }

    #[test]
    fn box_corners_are_the_adapters_former_formula_to_the_bit() {
        // drkl-scene's `footprint_along` before it moved here (nalgebra vector arithmetic,
        // written out per component).
        fn former(centre: [f64; 2], dir: [f64; 2], length: f64, width: f64) -> [[f64; 2]; 4] {
            let f = [dir[0] * (length / 2.0), dir[1] * (length / 2.0)];
            let l = [-dir[1] * (width / 2.0), dir[0] * (width / 2.0)];
            let add = |a: [f64; 2], b: [f64; 2]| [a[0] + b[0], a[1] + b[1]];
            let sub = |a: [f64; 2], b: [f64; 2]| [a[0] - b[0], a[1] - b[1]];
            [
                add(add(centre, f), l),
                sub(add(centre, f), l),
                sub(sub(centre, f), l),
                add(sub(centre, f), l),
            ]
        }
        for (centre, yaw, hl, hw) in cases() {
            let dir = [yaw.cos(), yaw.sin()];
            let (length, width) = (2.0 * hl, 2.0 * hw);
            assert_eq!(
                bits(&box_corners(centre, dir, length / 2.0, width / 2.0)),
                bits(&former(centre, dir, length, width)),
                "{centre:?} {yaw} {hl} {hw}"
            );
        }
    }

    #[test]
    fn cross_is_the_z_component() {
        assert_eq!(cross([1.0, 0.0], [0.0, 1.0]), 1.0);
        assert_eq!(cross([0.0, 1.0], [1.0, 0.0]), -1.0);
        assert_eq!(cross([2.0, 3.0], [4.0, 6.0]), 0.0);
    }
}
