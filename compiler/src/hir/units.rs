//! Units of measure: dimensions over the base units m, kg, s, rad, and the unit text parser.

use std::fmt;

/// A dimension: integer powers of the base units.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Dim {
    pub m: i8,
    pub kg: i8,
    pub s: i8,
    pub rad: i8,
}

impl Dim {
    pub const NONE: Dim = Dim {
        m: 0,
        kg: 0,
        s: 0,
        rad: 0,
    };
    pub const M: Dim = Dim {
        m: 1,
        kg: 0,
        s: 0,
        rad: 0,
    };
    pub const S: Dim = Dim {
        m: 0,
        kg: 0,
        s: 1,
        rad: 0,
    };
    pub const KG: Dim = Dim {
        m: 0,
        kg: 1,
        s: 0,
        rad: 0,
    };
    pub const RAD: Dim = Dim {
        m: 0,
        kg: 0,
        s: 0,
        rad: 1,
    };

    pub fn is_none(self) -> bool {
        self == Dim::NONE
    }

    pub fn times(self, o: Dim) -> Dim {
        Dim {
            m: self.m.saturating_add(o.m),
            kg: self.kg.saturating_add(o.kg),
            s: self.s.saturating_add(o.s),
            rad: self.rad.saturating_add(o.rad),
        }
    }

    pub fn per(self, o: Dim) -> Dim {
        self.times(o.pow(-1))
    }

    pub fn pow(self, n: i32) -> Dim {
        let p = |x: i8| {
            (x as i32)
                .saturating_mul(n)
                .clamp(i8::MIN as i32, i8::MAX as i32) as i8
        };
        Dim {
            m: p(self.m),
            kg: p(self.kg),
            s: p(self.s),
            rad: p(self.rad),
        }
    }

    /// What this dimension is, in words, for help texts ("a time", "a speed").
    pub fn describe(self) -> Option<&'static str> {
        Some(match (self.m, self.kg, self.s, self.rad) {
            (1, 0, 0, 0) => "a distance",
            (0, 0, 1, 0) => "a time",
            (1, 0, -1, 0) => "a speed",
            (1, 0, -2, 0) => "an acceleration",
            (1, 0, -3, 0) => "a jerk",
            (0, 0, 0, 1) => "an angle",
            (0, 0, -1, 1) => "an angular rate",
            (0, 0, -1, 0) => "a rate",
            (-1, 0, 0, 0) => "a curvature",
            (0, 1, 0, 0) => "a mass",
            (0, 0, 0, 0) => "a plain number",
            _ => return None,
        })
    }
}

impl fmt::Display for Dim {
    /// Canonical unit text: `m/s^2`, `rad/s`, `1/m`, `kg*m/s^2`; empty for no dimension.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let parts = [
            ("kg", self.kg),
            ("m", self.m),
            ("s", self.s),
            ("rad", self.rad),
        ];
        let factor = |(n, e): (&str, i8)| {
            if e.abs() == 1 {
                n.to_string()
            } else {
                format!("{n}^{}", e.abs())
            }
        };
        let num: Vec<String> = parts
            .iter()
            .filter(|p| p.1 > 0)
            .map(|p| factor(*p))
            .collect();
        let den: Vec<String> = parts
            .iter()
            .filter(|p| p.1 < 0)
            .map(|p| factor(*p))
            .collect();
        if num.is_empty() && den.is_empty() {
            return Ok(());
        }
        let num = if num.is_empty() {
            "1".to_string()
        } else {
            num.join("*")
        };
        match den.len() {
            0 => write!(f, "{num}"),
            1 => write!(f, "{num}/{}", den[0]),
            _ => write!(f, "{num}/({})", den.join("*")),
        }
    }
}

/// A parsed unit: its dimension and the factor that converts a value in it to SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unit {
    pub dim: Dim,
    pub factor: f64,
}

/// The named units: SI base units and the accepted non-SI ones.
fn named(name: &str) -> Option<Unit> {
    let u = |dim, factor| Some(Unit { dim, factor });
    match name {
        "m" => u(Dim::M, 1.0),
        "s" => u(Dim::S, 1.0),
        "kg" => u(Dim::KG, 1.0),
        "rad" => u(Dim::RAD, 1.0),
        "km" => u(Dim::M, 1000.0),
        "cm" => u(Dim::M, 0.01),
        "h" => u(Dim::S, 3600.0),
        "ms" => u(Dim::S, 0.001),
        "deg" => u(Dim::RAD, std::f64::consts::PI / 180.0),
        "g" => u(
            Dim {
                m: 1,
                kg: 0,
                s: -2,
                rad: 0,
            },
            9.80665,
        ),
        _ => None,
    }
}

/// Every unit name the parser accepts, for did-you-mean.
pub const UNIT_NAMES: &[&str] = &["m", "s", "kg", "rad", "km", "cm", "h", "ms", "deg", "g"];

/// Why a unit text is not a unit: the offending factor.
#[derive(Debug, Clone, PartialEq)]
pub struct UnitError {
    pub factor: String,
}

/// Parses `m/s^2`, `km/h`, `1/m`, `kg*m/s^2`, `m/(s*s)` is not accepted: every factor after a
/// `/` divides, as in `m/s/s`.
pub fn parse_unit(text: &str) -> Result<Unit, UnitError> {
    let mut unit = Unit {
        dim: Dim::NONE,
        factor: 1.0,
    };
    let mut divide = false;
    let mut rest = text.trim();
    if rest.is_empty() {
        return Err(UnitError {
            factor: String::new(),
        });
    }
    loop {
        let end = rest.find(['*', '/']).unwrap_or(rest.len());
        let factor_text = rest[..end].trim();
        let (name, power) = match factor_text.split_once('^') {
            Some((n, p)) => match p.trim().parse::<i32>() {
                Ok(p) => (n.trim(), p),
                Err(_) => {
                    return Err(UnitError {
                        factor: factor_text.to_string(),
                    })
                }
            },
            None => (factor_text, 1),
        };
        let base = if name == "1" {
            Unit {
                dim: Dim::NONE,
                factor: 1.0,
            }
        } else {
            named(name).ok_or_else(|| UnitError {
                factor: name.to_string(),
            })?
        };
        let power = if divide { -power } else { power };
        unit.dim = unit.dim.times(base.dim.pow(power));
        unit.factor *= base.factor.powi(power);
        if end == rest.len() {
            break;
        }
        divide = rest.as_bytes()[end] == b'/';
        rest = &rest[end + 1..];
    }
    Ok(unit)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_prints_canonical_units() {
        for (text, canon) in [
            ("m/s^2", "m/s^2"),
            ("m/s/s", "m/s^2"),
            ("rad/s", "rad/s"),
            ("1/m", "1/m"),
            ("m^2", "m^2"),
            ("kg*m/s^2", "kg*m/s^2"),
            ("km/h", "m/s"),
            ("deg", "rad"),
            ("g", "m/s^2"),
        ] {
            assert_eq!(parse_unit(text).unwrap().dim.to_string(), canon, "{text}");
        }
    }

    #[test]
    fn converts_non_si_units() {
        assert!((parse_unit("km/h").unwrap().factor - 1.0 / 3.6).abs() < 1e-12);
        assert!((parse_unit("deg").unwrap().factor - std::f64::consts::PI / 180.0).abs() < 1e-12);
        assert_eq!(parse_unit("ms").unwrap().factor, 0.001);
        assert_eq!(parse_unit("km").unwrap().factor, 1000.0);
    }

    #[test]
    fn rejects_unknown_factors() {
        assert_eq!(parse_unit("m/sec").unwrap_err().factor, "sec");
        assert_eq!(parse_unit("m^x").unwrap_err().factor, "m^x");
    }
}
