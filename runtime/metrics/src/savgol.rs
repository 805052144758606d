//! Savitzky–Golay derivatives with scipy's `mode="interp"` edge handling: every sample is the
//! derivative, at that sample, of the least-squares polynomial over its window; interior samples
//! use the centred window, edge samples the first or last full window.

/// The devkit's window handling: cap at `n`, make odd, and fall back to first differences when the
/// window cannot hold the polynomial.
pub fn derivative(
    values: &[f64],
    dt: f64,
    deriv: usize,
    poly_order: usize,
    window: usize,
) -> Vec<f64> {
    let n = values.len();
    if n < 2 {
        return vec![0.0; n];
    }
    let mut wl = window.min(n);
    if wl.is_multiple_of(2) {
        wl -= 1;
    }
    if wl >= (poly_order + 1).max(3) {
        savgol(values, dt, deriv, poly_order, wl)
    } else {
        let mut out = values.to_vec();
        for _ in 0..deriv {
            out = gradient(&out, dt);
        }
        out
    }
}

fn savgol(values: &[f64], dt: f64, deriv: usize, order: usize, wl: usize) -> Vec<f64> {
    let n = values.len();
    let half = wl / 2;
    (0..n)
        .map(|i| {
            let start = i.saturating_sub(half).min(n - wl);
            let window = &values[start..start + wl];
            // Fit in a centred abscissa for conditioning; evaluate at the sample's offset.
            let centre = half as f64;
            let coeffs = polyfit(window, centre, order);
            let at = (i - start) as f64 - centre;
            poly_derivative_at(&coeffs, deriv, at) / dt.powi(deriv as i32)
        })
        .collect()
}

/// Least-squares polynomial coefficients c[0] + c[1]·u + … for samples at u = j − centre.
fn polyfit(ys: &[f64], centre: f64, order: usize) -> Vec<f64> {
    let m = order + 1;
    let mut ata = vec![vec![0.0; m]; m];
    let mut aty = vec![0.0; m];
    for (j, &y) in ys.iter().enumerate() {
        let u = j as f64 - centre;
        let pows: Vec<f64> = (0..m).map(|k| u.powi(k as i32)).collect();
        for r in 0..m {
            aty[r] += pows[r] * y;
            for c in 0..m {
                ata[r][c] += pows[r] * pows[c];
            }
        }
    }
    solve(ata, aty)
}

/// Gaussian elimination with partial pivoting on a small dense system.
fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
    let m = b.len();
    for col in 0..m {
        let pivot = (col..m)
            .max_by(|&x, &y| a[x][col].abs().total_cmp(&a[y][col].abs()))
            .unwrap_or(col);
        a.swap(col, pivot);
        b.swap(col, pivot);
        let p = a[col][col];
        if p == 0.0 {
            continue;
        }
        let pivot_row = a[col].clone();
        for row in col + 1..m {
            let f = a[row][col] / p;
            for (dst, src) in a[row].iter_mut().zip(&pivot_row).skip(col) {
                *dst -= f * src;
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = vec![0.0; m];
    for row in (0..m).rev() {
        let s: f64 = (row + 1..m).map(|k| a[row][k] * x[k]).sum();
        x[row] = if a[row][row] == 0.0 {
            0.0
        } else {
            (b[row] - s) / a[row][row]
        };
    }
    x
}

fn poly_derivative_at(c: &[f64], deriv: usize, u: f64) -> f64 {
    let mut total = 0.0;
    for (k, &ck) in c.iter().enumerate().skip(deriv) {
        let falling: f64 = (0..deriv).map(|j| (k - j) as f64).product();
        total += ck * falling * u.powi((k - deriv) as i32);
    }
    total
}

/// numpy's `gradient` with first-order edges.
fn gradient(v: &[f64], dt: f64) -> Vec<f64> {
    let n = v.len();
    (0..n)
        .map(|i| match i {
            0 => (v[1] - v[0]) / dt,
            _ if i == n - 1 => (v[n - 1] - v[n - 2]) / dt,
            _ => (v[i + 1] - v[i - 1]) / (2.0 * dt),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quadratics_are_differentiated_exactly() {
        // x(t) = 1 + 2t + 1.5t², sampled at 0.5 s: x' = 2 + 3t, x'' = 3.
        let dt = 0.5;
        let xs: Vec<f64> = (0..11)
            .map(|i| {
                let t = i as f64 * dt;
                1.0 + 2.0 * t + 1.5 * t * t
            })
            .collect();
        let acc = derivative(&xs, dt, 2, 2, 8);
        assert!(acc.iter().all(|a| (a - 3.0).abs() < 1e-9), "{acc:?}");
        let vel = derivative(&xs, dt, 1, 2, 15);
        for (i, v) in vel.iter().enumerate() {
            assert!((v - (2.0 + 3.0 * i as f64 * dt)).abs() < 1e-9);
        }
    }

    #[test]
    fn interior_points_match_the_classic_five_point_smoother() {
        // Window 5, order 2, deriv 0: coefficients (−3, 12, 17, 12, −3)/35.
        let ys = [0.0, 1.0, 0.0, 4.0, 2.0, 7.0, 1.0];
        let out = derivative(&ys, 1.0, 0, 2, 5);
        let expected = (-3.0 * 1.0 + 12.0 * 0.0 + 17.0 * 4.0 + 12.0 * 2.0 - 3.0 * 7.0) / 35.0;
        assert!((out[3] - expected).abs() < 1e-12);
    }

    #[test]
    fn short_signals_fall_back_to_gradients() {
        let out = derivative(&[0.0, 1.0], 0.5, 1, 2, 15);
        assert_eq!(out, vec![2.0, 2.0]);
    }
}
