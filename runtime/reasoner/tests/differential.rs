//! The generated reasoner against the reference interpreter on 1,000 seeded fact sets of
//! varied sizes over the differential-test rule set (`fixtures/differential.ir`), which
//! exercises recursion of every shape and every built-in: identical closures, identical rules
//! per fact, identical derivation sets and identical inconsistency reports.

use drkl_ir::closure::{Closure, Engine, FactRef, ProvenanceLevel};
use drkl_ir::interp::Interpreter;
use drkl_ir::{Fact, PredKind, RuleBase, Value};
use drkl_reasoner::{fixture, fixture_costed};

/// A reasoner generated from the fixture: planned statically, or by cost from row estimates.
trait Generated: Engine + Sized {
    fn fresh() -> Self;
    fn rules() -> &'static RuleBase;
}

impl Generated for fixture::Reasoner {
    fn fresh() -> Self {
        fixture::Reasoner::new()
    }
    fn rules() -> &'static RuleBase {
        fixture::rule_base()
    }
}

impl Generated for fixture_costed::Reasoner {
    fn fresh() -> Self {
        fixture_costed::Reasoner::new()
    }
    fn rules() -> &'static RuleBase {
        fixture_costed::rule_base()
    }
}

/// xorshift64*: seeded and reproducible.
struct Rng(u64);
impl Rng {
    fn new(seed: u64) -> Self {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0xD1B5_4A32_D192_ED03)
    }
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
}

/// Numbers that hit the edges of the built-ins: zero (division), halves (round), negatives,
/// equal values (==), the 2.5 and 10 thresholds, and the bound of the numeric recursion.
const NUMBERS: [f64; 14] = [
    0.0, -0.0, 0.5, 1.0, 1.5, 2.0, 2.5, -2.5, 3.0, 4.5, 6.0, 10.0, 12.25, -7.0,
];

fn random_facts(rb: &RuleBase, seed: u64) -> Vec<Fact> {
    let mut r = Rng::new(seed);
    // Mostly small sets, some medium, a few large: sizes vary with the seed.
    let (inds, count) = match seed % 10 {
        0..=5 => (2 + r.below(5), 2 + r.below(12)),
        6..=8 => (4 + r.below(8), 10 + r.below(30)),
        _ => (8 + r.below(12), 30 + r.below(50)),
    };
    let mut names: Vec<String> = (0..inds).map(|i| format!("i{i}")).collect();
    names.push("ego".into());
    let preds: Vec<_> = rb.predicates.iter().enumerate().collect();
    let mut out = Vec::new();
    for _ in 0..count {
        let (p, pred) = preds[r.below(preds.len() as u64) as usize];
        let mut ind = || Value::Ind(names[r.below(names.len() as u64) as usize].clone());
        let args = match pred.kind {
            PredKind::Class => vec![ind()],
            PredKind::ObjectProperty => vec![ind(), ind()],
            PredKind::DataProperty => {
                let x = ind();
                vec![
                    x,
                    Value::Num(NUMBERS[r.below(NUMBERS.len() as u64) as usize]),
                ]
            }
        };
        out.push(Fact {
            pred: drkl_ir::PredId(p as u32),
            args,
        });
    }
    out
}

fn both(facts: &[Fact], level: ProvenanceLevel) -> (Closure, Closure) {
    both_with::<fixture::Reasoner>(facts, level)
}

/// The interpreter (planned as `R` was: by the same analysis of the same rule base) and `R`.
fn both_with<R: Generated>(facts: &[Fact], level: ProvenanceLevel) -> (Closure, Closure) {
    let rb = R::rules();
    let mut it = Interpreter::new(rb).expect("fixture analyses");
    let mut gen = R::fresh();
    for f in facts {
        it.insert_fact(f).expect("fact fits");
        gen.insert_fact(f).expect("fact fits");
    }
    (it.run(level), gen.run(level))
}

type OwnedDerivation = (FactRef, drkl_ir::RuleId, Vec<FactRef>, Vec<u64>);

fn owned(d: drkl_ir::closure::Derivation<'_>) -> OwnedDerivation {
    (d.head, d.rule, d.premises.to_vec(), d.bindings.to_vec())
}

/// Derivations by head fact, each fact's in the order found. (Only each fact's order is
/// kept: the closure appends the lazy typing rules' derivations after the engine's.)
fn by_head<'c>(
    ds: impl Iterator<Item = drkl_ir::closure::Derivation<'c>>,
) -> std::collections::HashMap<FactRef, Vec<OwnedDerivation>> {
    let mut out = std::collections::HashMap::<FactRef, Vec<OwnedDerivation>>::new();
    for d in ds {
        out.entry(d.head).or_default().push(owned(d));
    }
    out
}

/// Of every derivation, the first of each (fact, rule) pair, by head fact in the order found.
fn first_per_rule(full: &Closure) -> std::collections::HashMap<FactRef, Vec<OwnedDerivation>> {
    let mut seen = std::collections::HashSet::new();
    by_head(full.derivations().filter(|d| seen.insert((d.head, d.rule))))
}

fn inconsistencies(rb: &RuleBase, c: &Closure) -> Vec<String> {
    let mut v: Vec<String> = c
        .inconsistencies()
        .iter()
        .map(|i| c.inconsistency_text(rb, i))
        .collect();
    v.sort();
    v
}

#[test]
fn generated_reasoner_equals_interpreter_on_1000_fact_sets() {
    equals_interpreter_on_1000_fact_sets::<fixture::Reasoner>();
}

#[test]
fn cost_planned_reasoner_equals_interpreter_on_1000_fact_sets() {
    // The estimates really change the plans (else this repeats the test above).
    let plans = |rb: &RuleBase| {
        let an = drkl_ir::analysis::analyse(rb).expect("fixture analyses");
        drkl_ir::analysis::strata_text(rb, &an)
    };
    let (static_plans, costed_plans) = (
        plans(fixture::rule_base()),
        plans(fixture_costed::rule_base()),
    );
    let differing = static_plans
        .lines()
        .zip(costed_plans.lines())
        .filter(|(a, b)| a != b)
        .count();
    assert!(differing >= 5, "only {differing} plan lines differ");
    equals_interpreter_on_1000_fact_sets::<fixture_costed::Reasoner>();
}

fn equals_interpreter_on_1000_fact_sets<R: Generated>() {
    let rb = R::rules();
    let (mut derivations, mut derived, mut recursive_rounds) = (0usize, 0usize, 0usize);
    let literal_an = drkl_ir::analysis::analyse_literally(rb).expect("fixture analyses");
    for seed in 0..1000 {
        let facts = random_facts(rb, seed);
        let (want, got) = both_with::<R>(&facts, ProvenanceLevel::Full);
        let context = || {
            let f: Vec<String> = facts.iter().map(|f| drkl_ir::pretty::fact(rb, f)).collect();
            format!("seed {seed}, facts:\n{}", f.join("\n"))
        };
        assert_eq!(
            got.fact_texts(rb),
            want.fact_texts(rb),
            "closures differ; {}",
            context()
        );
        let d = want.derivation_texts(rb);
        assert_eq!(
            got.derivation_texts(rb),
            d,
            "derivations differ; {}",
            context()
        );
        assert_eq!(
            inconsistencies(rb, &got),
            inconsistencies(rb, &want),
            "{}",
            context()
        );
        derivations += d.len();
        derived += want.facts().filter(|&f| !want.is_asserted(f)).count();
        recursive_rounds += d
            .iter()
            .filter(|t| t.starts_with("precedes_trans") || t.starts_with("reach_step"))
            .count();
        if seed % 5 == 0 {
            // First derivation per (fact, rule): the same in both engines, and exactly the
            // first of each pair among every derivation.
            let (want_first, got_first) = both_with::<R>(&facts, ProvenanceLevel::FirstPerRule);
            assert_eq!(
                got_first.derivation_texts(rb),
                want_first.derivation_texts(rb),
                "first derivations differ; {}",
                context()
            );
            for (full, first) in [(&want, &want_first), (&got, &got_first)] {
                assert_eq!(
                    first_per_rule(full),
                    by_head(first.derivations()),
                    "{}",
                    context()
                );
                // Each fact's own list, which `FirstPerRule` reads from the records of its
                // pairs rather than from the log linked by fact.
                for f in full.facts() {
                    let mut seen = std::collections::HashSet::new();
                    let want: Vec<_> = full
                        .derivations_of(f)
                        .filter(|d| seen.insert(d.rule))
                        .map(owned)
                        .collect();
                    let got: Vec<_> = first.derivations_of(f).map(owned).collect();
                    assert_eq!(got, want, "{}; {}", full.fact_text(rb, f), context());
                }
            }
            // Each fact's rules below `Full`, where the closure computes the lazy rules' pairs.
            let rules = |c: &Closure| {
                let mut v: Vec<String> = c
                    .facts()
                    .map(|f| format!("{} {:?}", c.fact_text(rb, f), c.rules_for(f)))
                    .collect();
                v.sort();
                v
            };
            assert_eq!(rules(&got_first), rules(&want_first), "{}", context());
            for level in [ProvenanceLevel::RulesPerFact, ProvenanceLevel::Off] {
                let (want, got) = both_with::<R>(&facts, level);
                assert_eq!(
                    got.fact_texts(rb),
                    want.fact_texts(rb),
                    "{level:?}; {}",
                    context()
                );
                assert_eq!(rules(&got), rules(&want), "{level:?}; {}", context());
            }
        }
        // The typing schedule against the rules as written (every guard matched, typing
        // rules in dependency order): the same facts, each with the same rules.
        let mut literal = Interpreter::with_analysis(rb, std::borrow::Cow::Borrowed(&literal_an));
        for f in &facts {
            literal.insert_fact(f).expect("fact fits");
        }
        let literal = literal.run(ProvenanceLevel::RulesPerFact);
        assert_eq!(
            got.fact_texts(rb),
            literal.fact_texts(rb),
            "typing schedule; {}",
            context()
        );
    }
    // The generator really exercises the rules (not a vacuous comparison).
    assert!(derived > 5_000, "only {derived} derived facts");
    assert!(derivations > 10_000, "only {derivations} derivations");
    assert!(
        recursive_rounds > 500,
        "recursion barely exercised: {recursive_rounds}"
    );
}

#[test]
fn every_rule_fires_somewhere_in_the_generated_sets() {
    let rb = fixture::rule_base();
    let mut fired = vec![false; rb.rules.len()];
    // Twice the sets the comparisons use: the rarest joins (beside_states needs five facts
    // that agree) meet their facts about once in a thousand.
    for seed in 0..2000 {
        let (_, got) = both(&random_facts(rb, seed), ProvenanceLevel::Full);
        for d in got.derivations() {
            fired[d.rule.0 as usize] = true;
        }
    }
    let never: Vec<&str> = rb
        .rules
        .iter()
        .zip(&fired)
        .filter(|(_, f)| !**f)
        .map(|(r, _)| r.name.as_str())
        .collect();
    assert!(never.is_empty(), "rules never exercised: {never:?}");
}

#[test]
fn typed_inserts_match_name_based_ones() {
    let rb = fixture::rule_base();
    let mut typed = fixture::Reasoner::new();
    let (a, b) = (typed.intern("a"), typed.intern("b"));
    typed.Car(a);
    typed.next(a, b);
    typed.speed(a, 12.0).unwrap();
    typed.gap(a, 3.0).unwrap();
    assert!(typed.speed(b, f64::INFINITY).is_err());
    let mut named = Interpreter::new(rb).unwrap();
    named
        .insert_named("Car", &[Value::Ind("a".into())])
        .unwrap();
    named
        .insert_named("next", &[Value::Ind("a".into()), Value::Ind("b".into())])
        .unwrap();
    named
        .insert_named("speed", &[Value::Ind("a".into()), Value::Num(12.0)])
        .unwrap();
    named
        .insert_named("gap", &[Value::Ind("a".into()), Value::Num(3.0)])
        .unwrap();
    let (t, n) = (
        typed.run(ProvenanceLevel::Full),
        named.run(ProvenanceLevel::Full),
    );
    assert_eq!(t.fact_texts(rb), n.fact_texts(rb));
    assert!(t.contains(&Fact {
        pred: rb.pred_by_name("Fast").unwrap(),
        args: vec![Value::Ind("a".into())]
    }));
}

/// The fixture's typing cases are what drkl_ir::typing finds (so the comparison with the
/// literal schedule above covers implied guards, late rules and their early copies).
#[test]
fn fixture_typing_has_implied_guards_and_late_rules() {
    let rb = fixture::rule_base();
    let an = drkl_ir::analysis::analyse(rb).expect("fixture analyses");
    let id = |name: &str| {
        rb.rule_ids()
            .find(|&r| rb.rule(r).name == name)
            .unwrap_or_else(|| panic!("no rule {name}"))
    };
    assert!(an.typing.is_late(id("threat_range")));
    assert!(!an.typing.is_late(id("threat_domain")));
    assert!(!an.typing.is_late(id("special_agent")));
    // `Agent(?b)`, body atom 0 of threat_rule, is implied by has_state(?b, ?s).
    assert!(an.typing.is_implied(id("threat_rule"), 0));
    assert!(!an.typing.is_implied(id("threat_rule"), 3));
    assert!(an.strata.last().is_some_and(|s| s.provenance_only));
}

/// Both engines on `facts` at `level`: the same closure, derivations, and per fact the same
/// derivations in the same order and the same rules. Returns the generated reasoner's closure.
fn same_provenance(facts: &[Fact], level: ProvenanceLevel) -> Closure {
    let rb = fixture::rule_base();
    let (want, got) = both(facts, level);
    assert_eq!(got.fact_texts(rb), want.fact_texts(rb), "{level:?}");
    assert_eq!(
        got.derivation_texts(rb),
        want.derivation_texts(rb),
        "{level:?}"
    );
    for f in want.facts() {
        let of = |c: &Closure| c.derivations_of(f).map(owned).collect::<Vec<_>>();
        assert_eq!(of(&got), of(&want), "{level:?} {}", want.fact_text(rb, f));
        assert_eq!(
            got.rules_for(f),
            want.rules_for(f),
            "{level:?} {}",
            want.fact_text(rb, f)
        );
    }
    got
}

/// The late typing rule `tagged_domain`, which the generated reasoner leaves to the closure
/// (`LazyTypingRule`), on the cases its pairs depend on: a head fact whose first rule is another
/// one, an extra pair its early copy already made from an asserted row, an asserted head fact
/// with no rule yet, and several derived rows for one head fact (the first is its derivation).
#[test]
fn late_typing_pairs_left_to_the_closure_equal_the_interpreters() {
    let rb = fixture::rule_base();
    let facts = drkl_ir::text::parse_facts(
        rb,
        "has_state(x, s1)\nhas_state(x, s2)\nFast(x)\ntagged(x, s0)\n\
         Agent(y)\nhas_state(y, t1)\nFast(y)\n\
         has_state(z, u1)\nFast(z)",
    )
    .expect("fixture facts");
    for level in ProvenanceLevel::ALL {
        same_provenance(&facts, level);
    }
    let (_, got) = both(&facts, ProvenanceLevel::FirstPerRule);
    let agent_x = got
        .find(&drkl_ir::text::parse_facts(rb, "Agent(x)").expect("fact")[0])
        .expect("Agent(x) is derived");
    let rules: Vec<&str> = got
        .rules_for(agent_x)
        .iter()
        .map(|&r| rb.rule(r).name.as_str())
        .collect();
    assert!(rules.contains(&"tagged_domain"), "{rules:?}");
    assert_eq!(
        got.derivations_of(agent_x)
            .filter(|d| rb.rule(d.rule).name == "tagged_domain")
            .count(),
        1,
        "one first derivation per (fact, rule) pair"
    );
}

/// The stratum of `Tracked`, whose typing rules the generated reasoner runs below `Full` only
/// for the derivations that add a fact (`LazyTypingRule`), on the cases its pairs depend on:
/// an asserted head fact, a fact added by the first rule of the stratum and typed again by the
/// second from an asserted row, a fact added by the second rule's early copy, the second
/// rule's late copy over a derived row of a fact its early copy already typed, and a
/// derived body row.
#[test]
fn lazy_class_stratum_pairs_left_to_the_closure_equal_the_interpreters() {
    let rb = fixture::rule_base();
    let facts = drkl_ir::text::parse_facts(
        rb,
        "Tracked(w)\nhas_state(w, v1)\nSlow(w)\n\
         tagged(x, s0)\nhas_state(x, s1)\nFast(x)\n\
         tagged(q, s9)\nSlow(q)\n\
         state_of(s7, r)",
    )
    .expect("fixture facts");
    let tracked = rb.pred_by_name("Tracked").expect("Tracked");
    for level in ProvenanceLevel::ALL {
        let got = same_provenance(&facts, level);
        assert_eq!(got.facts_of(tracked).count(), 4, "{level:?}");
    }
    let (_, got) = both(&facts, ProvenanceLevel::RulesPerFact);
    let rules_of = |fact: &str| -> Vec<String> {
        let f = got
            .find(&drkl_ir::text::parse_facts(rb, fact).expect("fact")[0])
            .unwrap_or_else(|| panic!("{fact} is in the closure"));
        got.rules_for(f)
            .iter()
            .map(|&r| rb.rule(r).name.clone())
            .collect()
    };
    assert_eq!(rules_of("Tracked(w)"), ["tracked_state"]);
    assert_eq!(rules_of("Tracked(x)"), ["tracked_state", "tagged_tracked"]);
    assert_eq!(rules_of("Tracked(q)"), ["tagged_tracked"]);
    assert_eq!(rules_of("Tracked(r)"), ["tracked_state"]);
    assert_eq!(rules_of("Risky(q)"), ["tracked_slow"]);
}

/// Everything a closure tells: facts, each fact's rules, derivations, inconsistencies.
fn closure_texts(
    rb: &RuleBase,
    c: &Closure,
) -> (Vec<String>, Vec<String>, Vec<String>, Vec<String>) {
    let rules: Vec<String> = c
        .facts()
        .map(|f| format!("{} {:?}", c.fact_text(rb, f), c.rules_for(f)))
        .collect();
    (
        c.fact_texts(rb),
        rules,
        c.derivation_texts(rb),
        inconsistencies(rb, c),
    )
}

#[test]
fn recycled_buffers_give_the_closures_of_fresh_ones() {
    // Each run reuses the buffers of the one before, which its closure hands to the thread's
    // next reasoner when dropped: another fact set (larger or smaller, other symbols) at
    // another provenance level, so every buffer is emptied and regrown.
    let rb = fixture::rule_base();
    let levels = ProvenanceLevel::ALL;
    let run = |facts: &[Fact], level| {
        let mut r = fixture::Reasoner::new();
        for f in facts {
            r.insert_fact(f).expect("fact fits");
        }
        r.run(level)
    };
    let mut previous: Option<Closure> = None;
    for seed in 0..300u64 {
        let facts = random_facts(rb, seed);
        let level = levels[(seed as usize * 7 / 3) % levels.len()];
        // Made while the thread has no spare buffers (the last closure is still alive).
        let fresh = run(&facts, level);
        drop(previous.take());
        let recycled = run(&facts, level);
        assert_eq!(
            closure_texts(rb, &recycled),
            closure_texts(rb, &fresh),
            "seed {seed}, {level:?}"
        );
        // Freed rather than recycled, so the next fresh run finds no spare.
        drop(fresh.into_storage());
        previous = Some(recycled);
    }
}

#[test]
fn a_reused_box_gives_the_closures_of_a_new_reasoner() {
    // `Reasoner::boxed` refills the box of the last reasoner closed on this thread in place:
    // every relation, the symbol table and the spare buffers must come out as a new
    // reasoner's, whatever the last run held (other facts, another provenance level).
    let rb = fixture::rule_base();
    let levels = ProvenanceLevel::ALL;
    let mut last_box: Option<*const fixture::Reasoner> = None;
    let mut reused = 0;
    for seed in 0..300u64 {
        let facts = random_facts(rb, seed.wrapping_mul(31) + 5);
        let level = levels[(seed as usize * 5 / 2) % levels.len()];
        let mut boxed = fixture::Reasoner::boxed();
        let at: *const fixture::Reasoner = &*boxed;
        reused += usize::from(last_box == Some(at));
        for f in &facts {
            boxed.insert_fact(f).expect("fact fits");
        }
        let from_box = boxed.run_boxed(level);
        last_box = Some(at);
        let mut r = fixture::Reasoner::new();
        for f in &facts {
            r.insert_fact(f).expect("fact fits");
        }
        let new = r.run(level);
        assert_eq!(
            closure_texts(rb, &from_box),
            closure_texts(rb, &new),
            "seed {seed}, {level:?}"
        );
    }
    // Every run after the first found the box the one before it closed.
    assert_eq!(reused, 299);
}

#[test]
fn two_values_of_a_functional_property_are_reported_by_both_engines() {
    // `mirror` is functional: its rows are found by subject (`rt::FUNCTIONAL`), and a
    // closure whose subjects each have one row skips the check by its links. Two values for
    // `a`, one for `b`: one inconsistency, the same from both engines.
    let rb = fixture::rule_base();
    let facts: Vec<Fact> = [("a", 1.0), ("b", 2.0), ("a", 3.0)]
        .iter()
        .map(|&(s, x)| Fact {
            pred: rb.pred_by_name("mirror").expect("fixture has mirror"),
            args: vec![Value::Ind(s.into()), Value::Num(x)],
        })
        .collect();
    let (want, got) = both(&facts, ProvenanceLevel::Off);
    let texts = inconsistencies(rb, &got);
    assert_eq!(texts, inconsistencies(rb, &want));
    assert_eq!(texts.len(), 1, "{texts:?}");
    assert!(texts[0].contains("mirror"), "{texts:?}");
    // One value each: nothing to report.
    let (_, clean) = both(&facts[..2], ProvenanceLevel::Off);
    assert!(clean.is_consistent());
}
