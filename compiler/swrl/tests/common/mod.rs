//! A small rule base built by hand over tests/fixtures/small.ofn: one event rule, one risk
//! rule with a division, and the ontology's axiom rules.

#![allow(dead_code)]

use drkl_ir::*;
use drkl_vocab::Vocabulary;

pub fn vocabulary() -> Vocabulary {
    let text = include_str!("../fixtures/small.ofn");
    let (v, errors) = drkl_owl::load_ontology_files(&[("small.ofn".into(), text.into())]);
    assert!(errors.is_empty(), "{errors:?}");
    v
}

pub struct Builder<'a> {
    rb: &'a RuleBase,
    pub vars: Vec<Var>,
    pub body: Vec<BodyAtom>,
}

impl<'a> Builder<'a> {
    pub fn new(rb: &'a RuleBase) -> Self {
        Builder {
            rb,
            vars: vec![],
            body: vec![],
        }
    }
    pub fn var(&mut self, name: &str, sort: Sort, synthetic: bool, unit: Option<&str>) -> VarId {
        self.vars.push(Var {
            name: name.into(),
            sort,
            synthetic,
            unit: unit.map(Into::into),
        });
        VarId(self.vars.len() as u32 - 1)
    }
    pub fn atom(&self, pred: &str, args: &[VarId]) -> Atom {
        Atom {
            pred: self
                .rb
                .pred_by_name(pred)
                .unwrap_or_else(|| panic!("no predicate {pred}")),
            args: args.iter().map(|v| Term::Var(*v)).collect(),
        }
    }
    pub fn push(&mut self, pred: &str, args: &[VarId]) {
        let a = self.atom(pred, args);
        self.body.push(BodyAtom::Atom(a));
    }
    /// `x @ f`: a fresh state variable with its has_state/at_frame atoms.
    pub fn state(&mut self, x: VarId, f: VarId) -> VarId {
        let name = format!(
            "{}@{}",
            self.vars[x.0 as usize].name, self.vars[f.0 as usize].name
        );
        let s = self.var(&name, Sort::Individual, true, None);
        self.push("has_state", &[x, s]);
        self.push("at_frame", &[s, f]);
        s
    }
}

fn src(start: usize) -> Origin {
    Origin::Source {
        file: "rules-src/small.drkl".into(),
        start,
        end: start + 10,
    }
}

pub fn rule_base(vocab: &Vocabulary) -> RuleBase {
    let mut rb = RuleBase::from_vocabulary(vocab);

    // event rule hard_braking { a: TrafficParticipant  f: Frame  acceleration(a @ f) < -4 m/s^2 } => HardBraking(a @ f)
    let mut b = Builder::new(&rb);
    let a = b.var("a", Sort::Individual, false, None);
    let f = b.var("f", Sort::Individual, false, None);
    b.push("TrafficParticipant", &[a]);
    b.push("Frame", &[f]);
    let s = b.state(a, f);
    let acc = b.var("acceleration#1", Sort::Number, true, Some("m/s^2"));
    b.push("acceleration", &[s, acc]);
    b.body.push(BodyAtom::Builtin(Builtin::Compare {
        op: CmpOp::Lt,
        lhs: Term::Var(acc),
        rhs: Term::Const(Value::Num(-4.0)),
        division_guard: false,
    }));
    let head = vec![b.atom("HardBraking", &[s])];
    let hard_braking = Rule {
        name: "hard_braking".into(),
        kind: RuleKind::Event,
        origin: src(0),
        vars: b.vars,
        body: b.body,
        head,
        meta: RuleMeta {
            doc: Some("A participant decelerates harder than 4 m/s^2.".into()),
            module: Some("motion".into()),
            ..Default::default()
        },
    };

    // risk rule lead_hard_braking ... let thw = gap_to_lead(ego @ now) / speed(ego @ now); thw < 2 s
    let mut b = Builder::new(&rb);
    let ego = b.var("ego", Sort::Individual, false, None);
    let lead = b.var("lead", Sort::Individual, false, None);
    let now = b.var("now", Sort::Individual, false, None);
    b.push("EgoVehicle", &[ego]);
    b.push("Vehicle", &[lead]);
    b.push("CurrentFrame", &[now]);
    let sl = b.state(lead, now);
    let se = b.state(ego, now);
    b.push("ahead_in_lane", &[sl, se]);
    b.push("HardBraking", &[sl]);
    let gap = b.var("gap_to_lead#1", Sort::Number, true, Some("m"));
    let v = b.var("speed#1", Sort::Number, true, Some("m/s"));
    let thw = b.var("thw", Sort::Number, false, Some("s"));
    b.push("gap_to_lead", &[se, gap]);
    b.push("speed", &[se, v]);
    b.body.push(BodyAtom::Builtin(Builtin::Arith {
        op: ArithOp::Div,
        out: thw,
        args: vec![Term::Var(gap), Term::Var(v)],
    }));
    b.body.push(BodyAtom::Builtin(Builtin::Compare {
        op: CmpOp::Lt,
        lhs: Term::Var(thw),
        rhs: Term::Const(Value::Num(2.0)),
        division_guard: false,
    }));
    b.body.push(BodyAtom::Builtin(Builtin::Different(
        Term::Var(lead),
        Term::Var(ego),
    )));
    let head = vec![b.atom("poses_risk_to", &[lead, ego])];
    let lead_hard_braking = Rule {
        name: "lead_hard_braking".into(),
        kind: RuleKind::Risk,
        origin: src(100),
        vars: b.vars,
        body: b.body,
        head,
        meta: RuleMeta {
            doc: Some("The vehicle ahead in the ego lane brakes hard at a short headway.".into()),
            risk_type: Some("lead_vehicle_braking_risk".into()),
            category: Some("vehicle_interaction".into()),
            describe: Some(vec![
                TemplatePart::Var(lead),
                TemplatePart::Text(" ahead of ".into()),
                TemplatePart::Var(ego),
                TemplatePart::Text(" brakes hard; time headway ".into()),
                TemplatePart::Var(thw),
                TemplatePart::Text(" is under 2 s".into()),
            ]),
            module: Some("vehicle_interaction".into()),
        },
    };
    rb.rules.push(hard_braking);
    rb.rules.push(lead_hard_braking);
    let messages = drkl_ir::ontology::lower_axioms(vocab, &mut rb);
    assert!(messages.is_empty(), "{messages:?}");
    rb
}
