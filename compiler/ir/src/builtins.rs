//! The semantics of built-ins, shared by every engine (the Rust backend emits the same
//! expressions inline; the differential tests hold it to this module).
//!
//! Numbers are f64. An arithmetic built-in whose result is not a finite number — a division by
//! zero above all — does not satisfy its rule (PELLET.md: Pellet would otherwise declare the
//! ontology inconsistent).

use crate::ir::{ArithOp, CmpOp};

/// `op` applied to `a` (and `b` for binary operators); `None` when the rule must fail.
#[inline]
pub fn arith(op: ArithOp, a: f64, b: f64) -> Option<f64> {
    let r = match op {
        ArithOp::Add => a + b,
        ArithOp::Sub => a - b,
        ArithOp::Mul => a * b,
        ArithOp::Div => {
            if b == 0.0 {
                return None;
            }
            a / b
        }
        ArithOp::Abs => a.abs(),
        ArithOp::Neg => -a,
        ArithOp::Pow => pow(a, b),
        ArithOp::Round => round(a),
        ArithOp::Floor => a.floor(),
        ArithOp::Ceil => a.ceil(),
        ArithOp::Min => return min_max(false, a, b),
        ArithOp::Max => return min_max(true, a, b),
    };
    r.is_finite().then_some(r)
}

/// The largest `|a - b|` for which `min`/`max` hold: the SWRL encoding computes
/// `2 |a - b| + 1`, which must be finite (docs/owl-backend.md).
pub const MIN_MAX_SPAN: f64 = f64::MAX / 2.0;

/// `max(a, b)` (`larger`) or `min(a, b)`: `a` when `a >= b` for `max`, `b` for `min`, and the
/// other input otherwise. `None` (the rule fails) when `|a - b|` is over [`MIN_MAX_SPAN`],
/// where the SWRL encoding would overflow: every engine then agrees with Pellet.
#[inline]
pub fn min_max(larger: bool, a: f64, b: f64) -> Option<f64> {
    if (a - b).abs() <= MIN_MAX_SPAN {
        Some(if (a >= b) == larger { a } else { b })
    } else {
        None
    }
}

/// `pow(a, n)`: integer exponents by repeated multiplication (`powi`), others by `powf`.
#[inline]
pub fn pow(a: f64, n: f64) -> f64 {
    if n == n.trunc() && n.abs() <= i32::MAX as f64 {
        a.powi(n as i32)
    } else {
        a.powf(n)
    }
}

/// swrlb:round: the nearest integer, halves rounded up (towards +∞).
#[inline]
pub fn round(a: f64) -> f64 {
    (a + 0.5).floor()
}

/// A comparison of two raw values (`closure::num_raw` bits for numbers, symbols for
/// individuals): numbers compare as numbers; individuals are only equal or not, and any
/// ordering of them is false.
#[inline]
pub fn compare_raw(op: CmpOp, numbers: bool, x: u64, y: u64) -> bool {
    if numbers {
        compare(op, crate::closure::raw_num(x), crate::closure::raw_num(y))
    } else {
        match op {
            CmpOp::Eq => x == y,
            CmpOp::Ne => x != y,
            _ => false,
        }
    }
}

#[inline]
pub fn compare(op: CmpOp, a: f64, b: f64) -> bool {
    match op {
        CmpOp::Lt => a < b,
        CmpOp::Le => a <= b,
        CmpOp::Gt => a > b,
        CmpOp::Ge => a >= b,
        CmpOp::Eq => a == b,
        CmpOp::Ne => a != b,
    }
}
