//! The Savitzky–Golay derivatives and the PCHIP interpolation against scipy 1.17.1 on random
//! signals. `scipy_reference.json` was written by this script (numpy default_rng(0)):
//!
//! ```python
//! for n in [11, 9, 6]:                                   # 11 = the comfort subsample
//!     for deriv, order, wl in [(2,2,8), (1,2,15), (2,3,15)]:
//!         v = rng.normal(size=n).cumsum()
//!         w = min(wl, n); w -= (w % 2 == 0)
//!         out = savgol_filter(v, w, order, deriv=deriv, delta=0.5) if w >= max(order+1, 3)
//!               else np.gradient applied `deriv` times (dt 0.5, edge_order 1)
//! for n in [3, 5, 8]:
//!     x = sort(uniform(0, 20, n)).cumsum(); y = normal(size=n) * 3
//!     out = PchipInterpolator(x, y)(linspace(x[0], x[-1], 37))
//! ```

use drkl_metrics::route::Pchip;
use drkl_metrics::savgol::derivative;
use serde_json::Value;

fn reference() -> Value {
    serde_json::from_str(include_str!("scipy_reference.json")).unwrap()
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn savgol_derivatives_match_scipy() {
    let r = reference();
    let cases = r["savgol"].as_array().unwrap();
    assert_eq!(cases.len(), 9);
    for c in cases {
        let got = derivative(
            &floats(&c["values"]),
            0.5,
            c["deriv"].as_u64().unwrap() as usize,
            c["order"].as_u64().unwrap() as usize,
            c["window"].as_u64().unwrap() as usize,
        );
        for (a, b) in got.iter().zip(floats(&c["out"])) {
            assert!((a - b).abs() < 1e-9, "{a} vs scipy {b} in {c}");
        }
    }
}

#[test]
fn pchip_matches_scipy() {
    let r = reference();
    for c in r["pchip"].as_array().unwrap() {
        let p = Pchip::new(&floats(&c["x"]), &floats(&c["y"]));
        for (t, want) in floats(&c["t"]).iter().zip(floats(&c["out"])) {
            assert!(
                (p.eval(*t) - want).abs() < 1e-9,
                "at {t}: {} vs scipy {want}",
                p.eval(*t)
            );
        }
    }
}
