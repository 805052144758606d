//! A compact textual form of the IR, for hand-written fixtures and tests (the DSL front end
//! is the real way in). One item per line; `#` starts a comment:
//!
//! ```text
//! class Car Vehicle Fast
//! object near precedes
//! data speed
//! rule fast: Car(?x), speed(?x, ?v), ?w = mul(?v, 2.0), ?w > 3.0 => Fast(?x)
//! axiom car_vehicle: Car(?x) => Vehicle(?x)
//! disjoint Car Pedestrian
//! functional speed
//! ```
//!
//! `axiom` is a rule that stands for an ontology axiom (kind `Axiom`, as the front end lowers
//! subclass, domain, range... axioms). Terms: `?x` is a variable (a number when it is used as one, an individual otherwise),
//! a bare name an individual, a literal a number. Built-ins: comparisons `< <= > >= == !=`,
//! `?o = op(a[, b])` for the arithmetic operators, `different(a, b)`, `same(a, b)`.

use crate::ir::*;

/// Parses a rule base; the error names the line and what is wrong.
pub fn parse_rule_base(src: &str) -> Result<RuleBase, String> {
    let mut rb = RuleBase::default();
    for (n, raw) in src.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let at = |e: String| format!("line {}: {e}", n + 1);
        let (kw, rest) = line.split_once(char::is_whitespace).unwrap_or((line, ""));
        match kw {
            "class" | "object" | "data" => {
                let kind = match kw {
                    "class" => PredKind::Class,
                    "object" => PredKind::ObjectProperty,
                    _ => PredKind::DataProperty,
                };
                for name in rest.split_whitespace() {
                    rb.intern(name, kind);
                }
            }
            "disjoint" => {
                let names: Vec<&str> = rest.split_whitespace().collect();
                let [a, b] = names[..] else {
                    return Err(at("disjoint takes two classes".into()));
                };
                let (a, b) = (pred(&rb, a).map_err(at)?, pred(&rb, b).map_err(at)?);
                rb.disjoint_classes.push((a, b));
            }
            "functional" => {
                let p = pred(&rb, rest.trim()).map_err(at)?;
                if rb.pred(p).kind == PredKind::ObjectProperty {
                    rb.functional_objects.push(p);
                } else {
                    rb.functional.push(p);
                }
            }
            "rule" => {
                let rule = parse_rule(&rb, rest).map_err(at)?;
                rb.rules.push(rule);
            }
            "axiom" => {
                let mut rule = parse_rule(&rb, rest).map_err(at)?;
                rule.kind = RuleKind::Axiom;
                rule.origin = Origin::Ontology {
                    axiom: rule.name.clone(),
                    file: "<ir text>".into(),
                };
                rb.rules.push(rule);
            }
            _ => return Err(at(format!("unknown item `{kw}`"))),
        }
    }
    Ok(rb)
}

/// Parses ground facts, separated by newlines or `.`: `Car(c1). speed(s1, 3.5)`.
pub fn parse_facts(rb: &RuleBase, src: &str) -> Result<Vec<Fact>, String> {
    let mut out = Vec::new();
    for item in src
        .split(['\n', '.'])
        .map(str::trim)
        .filter(|s| !s.is_empty())
    {
        // `.` also separates decimals: glue a fragment that does not start a fact back on.
        out.push(item.to_string());
    }
    let mut joined: Vec<String> = Vec::new();
    for item in out {
        match joined.last_mut() {
            Some(last) if !last.ends_with(')') => {
                last.push('.');
                last.push_str(&item);
            }
            _ => joined.push(item),
        }
    }
    joined
        .iter()
        .map(|s| {
            let (name, args) = split_call(s)?;
            let p = pred(rb, name)?;
            let args = args
                .iter()
                .map(|a| match a.parse::<f64>() {
                    Ok(x) => Ok(Value::Num(x)),
                    Err(_) if is_name(a) => Ok(Value::Ind(a.to_string())),
                    Err(_) => Err(format!("`{a}` is no individual name or number")),
                })
                .collect::<Result<Vec<_>, _>>()?;
            Ok(Fact { pred: p, args })
        })
        .collect()
}

fn pred(rb: &RuleBase, name: &str) -> Result<PredId, String> {
    rb.pred_by_name(name)
        .ok_or_else(|| format!("unknown predicate `{name}`"))
}

fn is_name(s: &str) -> bool {
    !s.is_empty() && s.chars().all(|c| c.is_alphanumeric() || c == '_')
}

/// `name(a, b)` → (`name`, [`a`, `b`]).
fn split_call(s: &str) -> Result<(&str, Vec<&str>), String> {
    let s = s.trim();
    let open = s
        .find('(')
        .ok_or_else(|| format!("expected `name(...)`, found `{s}`"))?;
    if !s.ends_with(')') {
        return Err(format!("missing `)` in `{s}`"));
    }
    let args = &s[open + 1..s.len() - 1];
    let args = if args.trim().is_empty() {
        Vec::new()
    } else {
        args.split(',').map(str::trim).collect()
    };
    Ok((s[..open].trim(), args))
}

/// Splits at top-level commas (not inside parentheses).
fn split_top(s: &str) -> Vec<&str> {
    let (mut depth, mut start, mut out) = (0, 0, Vec::new());
    for (i, c) in s.char_indices() {
        match c {
            '(' => depth += 1,
            ')' => depth -= 1,
            ',' if depth == 0 => {
                out.push(s[start..i].trim());
                start = i + 1;
            }
            _ => {}
        }
    }
    out.push(s[start..].trim());
    out.into_iter().filter(|x| !x.is_empty()).collect()
}

struct RuleParser<'a> {
    rb: &'a RuleBase,
    vars: Vec<Var>,
}

impl RuleParser<'_> {
    fn term(&mut self, s: &str) -> Result<Term, String> {
        if let Some(v) = s.strip_prefix('?') {
            if !is_name(v) {
                return Err(format!("bad variable `{s}`"));
            }
            let id = match self.vars.iter().position(|x| x.name == v) {
                Some(i) => i,
                None => {
                    self.vars.push(Var {
                        name: v.to_string(),
                        sort: Sort::Individual,
                        synthetic: false,
                        unit: None,
                    });
                    self.vars.len() - 1
                }
            };
            return Ok(Term::Var(VarId(id as u32)));
        }
        if let Ok(x) = s.parse::<f64>() {
            return Ok(Term::Const(Value::Num(x)));
        }
        if is_name(s) {
            return Ok(Term::Const(Value::Ind(s.to_string())));
        }
        Err(format!("bad term `{s}`"))
    }

    fn numeric(&mut self, t: &Term) {
        if let Term::Var(v) = t {
            self.vars[v.0 as usize].sort = Sort::Number;
        }
    }

    fn atom(&mut self, s: &str) -> Result<Atom, String> {
        let (name, args) = split_call(s)?;
        let p = pred(self.rb, name)?;
        let args = args
            .iter()
            .map(|a| self.term(a))
            .collect::<Result<Vec<_>, _>>()?;
        if self.rb.pred(p).kind == PredKind::DataProperty && args.len() == 2 {
            self.numeric(&args[1]);
        }
        Ok(Atom { pred: p, args })
    }

    fn body_item(&mut self, s: &str) -> Result<BodyAtom, String> {
        for (tok, op) in [
            ("<=", CmpOp::Le),
            (">=", CmpOp::Ge),
            ("==", CmpOp::Eq),
            ("!=", CmpOp::Ne),
            ("<", CmpOp::Lt),
            (">", CmpOp::Gt),
        ] {
            if let Some((l, r)) = s.split_once(tok) {
                let (lhs, rhs) = (self.term(l.trim())?, self.term(r.trim())?);
                let numeric = |t: &Term, vars: &[Var]| match t {
                    Term::Const(Value::Num(_)) => true,
                    Term::Var(v) => vars[v.0 as usize].sort == Sort::Number,
                    _ => false,
                };
                if numeric(&lhs, &self.vars)
                    || numeric(&rhs, &self.vars)
                    || !matches!(op, CmpOp::Eq | CmpOp::Ne)
                {
                    self.numeric(&lhs);
                    self.numeric(&rhs);
                }
                return Ok(BodyAtom::Builtin(Builtin::compare(op, lhs, rhs)));
            }
        }
        if let Some((l, r)) = s.split_once('=') {
            let Term::Var(out) = self.term(l.trim())? else {
                return Err(format!("`{l}` must be a variable"));
            };
            let (name, args) = split_call(r)?;
            let op = match name {
                "add" => ArithOp::Add,
                "sub" => ArithOp::Sub,
                "mul" => ArithOp::Mul,
                "div" => ArithOp::Div,
                "abs" => ArithOp::Abs,
                "neg" => ArithOp::Neg,
                "pow" => ArithOp::Pow,
                "round" => ArithOp::Round,
                "floor" => ArithOp::Floor,
                "ceil" => ArithOp::Ceil,
                "min" => ArithOp::Min,
                "max" => ArithOp::Max,
                _ => return Err(format!("unknown built-in `{name}`")),
            };
            let args = args
                .iter()
                .map(|a| self.term(a))
                .collect::<Result<Vec<_>, _>>()?;
            for a in &args {
                self.numeric(a);
            }
            self.numeric(&Term::Var(out));
            return Ok(BodyAtom::Builtin(Builtin::Arith { op, out, args }));
        }
        let (name, args) = split_call(s)?;
        if matches!(name, "different" | "same") && args.len() == 2 {
            let (a, b) = (self.term(args[0])?, self.term(args[1])?);
            return Ok(BodyAtom::Builtin(if name == "different" {
                Builtin::Different(a, b)
            } else {
                Builtin::Same(a, b)
            }));
        }
        Ok(BodyAtom::Atom(self.atom(s)?))
    }
}

fn parse_rule(rb: &RuleBase, s: &str) -> Result<Rule, String> {
    let (name, rest) = s
        .split_once(':')
        .ok_or("expected `rule NAME: body => head`")?;
    let (body, head) = rest.split_once("=>").ok_or("expected `=>` in the rule")?;
    let mut p = RuleParser {
        rb,
        vars: Vec::new(),
    };
    let body = split_top(body)
        .into_iter()
        .map(|b| p.body_item(b))
        .collect::<Result<Vec<_>, _>>()?;
    let head = split_top(head)
        .into_iter()
        .map(|h| p.atom(h))
        .collect::<Result<Vec<_>, _>>()?;
    let kind = if head.iter().any(|a| rb.pred(a.pred).name == "poses_risk_to") {
        RuleKind::Risk
    } else if head.iter().all(|a| rb.pred(a.pred).kind == PredKind::Class) {
        RuleKind::Event
    } else {
        RuleKind::Relation
    };
    Ok(Rule {
        name: name.trim().to_string(),
        kind,
        origin: Origin::Source {
            file: "<ir text>".into(),
            start: 0,
            end: 0,
        },
        vars: p.vars,
        body,
        head,
        meta: RuleMeta::default(),
    })
}
