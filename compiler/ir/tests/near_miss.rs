//! Why a rule does not derive a fact (`drkl_ir::near_miss`): the first condition, in the
//! rule's order, that no match passes, and what the matches had there.

use drkl_ir::closure::{Closure, Engine, ProvenanceLevel};
use drkl_ir::interp::Interpreter;
use drkl_ir::near_miss::{why_not, NearMiss};
use drkl_ir::text::{parse_facts, parse_rule_base};
use drkl_ir::*;

const RULES: &str = "
class Vehicle Car Fast Risky Ego
object near ahead
data speed gap
rule car_is_vehicle: Car(?x) => Vehicle(?x)
rule fast: Vehicle(?x), speed(?x, ?v), ?v > 10.0 => Fast(?x)
rule headway: Vehicle(?x), gap(?x, ?g), speed(?x, ?v), ?t = div(?g, ?v), ?t < 2.0 => Risky(?x)
rule near_ego: Vehicle(?x), near(?x, ?y), Ego(?y), different(?x, ?y) => ahead(?x, ?y)
rule near_fast: Vehicle(?x), near(?x, ?y), speed(?y, ?w), ?w > 10.0 => Risky(?x)
";

fn rb() -> RuleBase {
    parse_rule_base(RULES).expect("fixture parses")
}

fn close(rb: &RuleBase, facts: &str) -> Closure {
    let mut it = Interpreter::new(rb).expect("rules analyse");
    for f in parse_facts(rb, facts).expect("facts parse") {
        it.insert_fact(&f).expect("fact fits");
    }
    it.run(ProvenanceLevel::Full)
}

fn miss(rb: &RuleBase, c: &Closure, rule: &str, fact: &str) -> Option<NearMiss> {
    let fact = parse_facts(rb, fact).expect("fact parses").remove(0);
    why_not(rb, c, rb.rule_by_name(rule).expect("rule"), &fact)
}

#[test]
fn a_comparison_that_fails_shows_its_inputs() {
    let rb = rb();
    let c = close(&rb, "Car(c1). speed(c1, 4.5)");
    let m = miss(&rb, &c, "fast", "Fast(c1)").expect("a near miss");
    assert_eq!(m.held, 2, "Vehicle(c1) and speed(c1, 4.5) hold");
    assert_eq!(m.condition, "v > 10");
    assert_eq!(m.found, vec!["v is 4.5"]);
    assert_eq!(m.text(), "`fast` fails at `v > 10` (v is 4.5)");
}

#[test]
fn an_atom_that_nothing_matches_shows_it_with_its_bound_terms() {
    let rb = rb();
    let c = close(&rb, "Car(c1). speed(c1, 20). gap(c2, 8)");
    let m = miss(&rb, &c, "headway", "Risky(c1)").expect("a near miss");
    assert_eq!(m.condition, "gap(x, g)");
    assert_eq!(m.found, vec!["no gap(c1, g)"]);
    // Without any fact of the predicate, that is the whole story.
    let c = close(&rb, "Car(c1). speed(c1, 20)");
    let m = miss(&rb, &c, "headway", "Risky(c1)").expect("a near miss");
    assert_eq!(m.found, vec!["there are no gap facts at all"]);
}

#[test]
fn a_computed_value_reaches_the_comparison_after_it() {
    let rb = rb();
    let c = close(&rb, "Car(c1). gap(c1, 50). speed(c1, 10)");
    let m = miss(&rb, &c, "headway", "Risky(c1)").expect("a near miss");
    assert_eq!(m.held, 4);
    assert_eq!(m.condition, "t < 2");
    assert_eq!(m.found, vec!["t is 5"]);
}

#[test]
fn each_distinct_match_is_shown_up_to_the_limit() {
    let rb = rb();
    let c = close(
        &rb,
        "Car(c1). near(c1, a). near(c1, b). near(c1, d). near(c1, e). \
         speed(a, 1). speed(b, 2). speed(d, 3). speed(e, 4)",
    );
    let m = miss(&rb, &c, "near_fast", "Risky(c1)").expect("a near miss");
    assert_eq!(m.condition, "w > 10");
    assert_eq!(
        m.found,
        vec!["w is 1", "w is 2", "w is 3", "1 more like these"]
    );
}

#[test]
fn an_atom_with_every_term_bound_shows_the_missing_fact() {
    let rb = rb();
    let c = close(&rb, "Car(c1). near(c1, a). Ego(ego)");
    let m = miss(&rb, &c, "near_ego", "ahead(c1, ego)").expect("a near miss");
    assert_eq!(m.condition, "near(x, y)");
    assert_eq!(m.found, vec!["no near(c1, ego)"]);
}

#[test]
fn no_near_miss_where_the_rule_derives_the_fact_or_cannot_conclude_it() {
    let rb = rb();
    let c = close(&rb, "Car(c1). speed(c1, 40)");
    assert_eq!(miss(&rb, &c, "fast", "Fast(c1)"), None, "it fires");
    assert_eq!(miss(&rb, &c, "fast", "Risky(c1)"), None, "another head");
    // An individual no fact names: nothing can bind the head to it.
    assert_eq!(miss(&rb, &c, "near_ego", "ahead(c1, nobody)"), None);
}

#[test]
fn a_silent_rule_is_explained_from_no_bindings_and_a_firing_one_not() {
    let rb = rb();
    let c = close(&rb, "Car(c1). speed(c1, 4). Car(c2). speed(c2, 6)");
    let fast = rb.rule_by_name("fast").unwrap();
    let m = drkl_ir::near_miss::why_silent(&rb, &c, fast).expect("nothing is fast");
    assert_eq!(m.condition, "v > 10");
    assert_eq!(m.found, vec!["v is 4", "v is 6"]);
    let c = close(&rb, "Car(c1). speed(c1, 4). Car(c2). speed(c2, 16)");
    assert_eq!(drkl_ir::near_miss::why_silent(&rb, &c, fast), None);
}

#[test]
fn matches_beyond_the_limit_are_cut_and_the_near_miss_says_so() {
    let rb = rb();
    let mut facts = String::from("Car(c1)");
    for i in 0..drkl_ir::near_miss::MOST_CANDIDATES + 10 {
        facts.push_str(&format!(". near(c1, y{i}). speed(y{i}, 1)"));
    }
    let c = close(&rb, &facts);
    let m = miss(&rb, &c, "near_fast", "Risky(c1)").expect("a near miss");
    assert!(m.partial);
    assert_eq!(m.condition, "w > 10");
    assert_eq!(m.cut_note().as_deref(), Some("of the first 4096 matches"));
    assert!(
        m.text().ends_with(", of the first 4096 matches"),
        "{}",
        m.text()
    );
    let c = close(&rb, "Car(c1). near(c1, a). speed(a, 1)");
    let m = miss(&rb, &c, "near_fast", "Risky(c1)").expect("a near miss");
    assert!(!m.partial && m.cut_note().is_none());
}
