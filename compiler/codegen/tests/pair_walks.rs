//! Which joins read a pair index (`rt::PairIndex`), and the code they get: the frame's
//! states tested for their lane, as the DRKG's same-lane rule joins them.

use drkl_codegen::{generate, Options, PairWalks};
use drkl_ir::RowEstimate;

/// `at_frame` is functional; walking a frame's states and testing each one's lane is the
/// join a pair index of `in_lane` with `at_frame` replaces. (`lane_of_marked` walks a state's
/// lanes, so `in_lane` is indexed by state, which building the pair index needs.)
const RULES: &str = "\
class Marked Busy
object at_frame in_lane same_lane
functional at_frame
rule same_lane_states: in_lane(?s, ?l), at_frame(?s, ?f), at_frame(?t, ?f), in_lane(?t, ?l) => same_lane(?s, ?t)
rule lane_of_marked: Marked(?s), in_lane(?s, ?l) => Busy(?l)
";

/// The rules with measured sizes: `states_per_frame` rows of `at_frame` per frame, and a
/// state in one lane of four.
fn rules(states_per_frame: f64) -> drkl_ir::RuleBase {
    let mut rb = drkl_ir::text::parse_rule_base(RULES).expect("fixture parses");
    let frames = 5.0;
    let states = states_per_frame * frames;
    let size = |name: &str| match name {
        "at_frame" => (states, [states, frames]),
        "in_lane" => (states, [states, 4.0]),
        "Marked" | "Busy" => (2.0, [2.0, 0.0]),
        _ => (states * 2.0, [states, states]),
    };
    rb.row_estimates = rb
        .predicates
        .iter()
        .map(|p| {
            let (rows, distinct) = size(&p.name);
            Some(RowEstimate { rows, distinct })
        })
        .collect();
    rb
}

/// Each pair index field and each rule function that reads one.
fn fused_walks(rb: &drkl_ir::RuleBase, pair_walks: PairWalks) -> String {
    let options = Options {
        pair_walks,
        ..Default::default()
    };
    let code = generate(rb, &options).expect("the rules generate");
    let lines: Vec<&str> = code.lines().collect();
    let mut out = Vec::new();
    for (i, l) in lines.iter().enumerate() {
        if l.trim_start().starts_with("pair") && l.ends_with(": PairIndex,") {
            out.push(lines[i - 1].trim());
            out.push(l.trim());
        }
    }
    // Each function from its doc line to its closing brace, when it reads a pair index.
    let mut start = None;
    for (i, l) in lines.iter().enumerate() {
        if l.starts_with("    /// Rule ") {
            start = Some(i);
        }
        if let (Some(s), "    }") = (start, *l) {
            if lines[s..i].iter().any(|x| x.contains(".pairs(")) {
                out.extend(lines[s..=i].iter().copied());
            }
            start = None;
        }
    }
    out.join("\n")
}

#[test]
fn long_walks_read_a_pair_index() {
    // Thirty states a frame: the walk is long, so it reads the pair index.
    let code = fused_walks(&rules(30.0), PairWalks::WhereLong);
    assert_eq!(code, fused_walks(&rules(30.0), PairWalks::Everywhere));
    insta::assert_snapshot!(code);
}

#[test]
fn short_walks_keep_their_loops() {
    // Three states a frame: a hash lookup per walk would cost what the walk does.
    assert_eq!(fused_walks(&rules(3.0), PairWalks::WhereLong), "");
    assert_ne!(fused_walks(&rules(3.0), PairWalks::Everywhere), "");
    // No estimates: nothing is known to be long.
    let mut unmeasured = rules(30.0);
    unmeasured.row_estimates.clear();
    assert_eq!(fused_walks(&unmeasured, PairWalks::WhereLong), "");
}
