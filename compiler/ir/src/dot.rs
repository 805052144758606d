//! The predicate dependency graph as Graphviz DOT, one cluster per stratum (`drklc graph`).

use crate::analysis::Analysis;
use crate::ir::*;
use std::collections::BTreeSet;
use std::fmt::Write;

fn quote(s: &str) -> String {
    format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\""))
}

/// DOT text: predicates as nodes (only those some rule reads or concludes), strata as clusters
/// in evaluation order (recursive ones shaded), an edge per (body predicate, head predicate)
/// labelled with the rules that make it (DSL rules by name; axiom rules counted), and dotted
/// edges for the typing rules that only add provenance.
pub fn dependency_dot(rb: &RuleBase, an: &Analysis) -> String {
    let mut out = String::new();
    out.push_str("digraph drkl_rules {\n");
    // Graphviz 2.43's default ranking fails on the full rule base's strata clusters ("trouble
    // in init_rank"); `newrank` ranks the whole graph at once and draws it.
    out.push_str("  newrank=true;\n");
    out.push_str("  rankdir=LR;\n  node [shape=box, fontname=\"Helvetica\", fontsize=10];\n");
    out.push_str("  edge [fontname=\"Helvetica\", fontsize=8];\n");
    let mut used: BTreeSet<u32> = BTreeSet::new();
    for (a, b, _) in an.graph.all_edges() {
        used.insert(a);
        used.insert(b);
    }
    let mut in_stratum: BTreeSet<u32> = BTreeSet::new();
    for (i, s) in an.strata.iter().enumerate() {
        if s.provenance_only {
            // No predicate of its own: its rules are drawn as dotted edges below.
            continue;
        }
        let _ = writeln!(out, "  subgraph cluster_{i} {{");
        let kind = if s.recursive {
            "recursive"
        } else {
            "non-recursive"
        };
        let _ = writeln!(
            out,
            "    label={};",
            quote(&format!("stratum {i} ({kind})"))
        );
        let _ = writeln!(
            out,
            "    style={};",
            if s.recursive {
                "\"filled,rounded\""
            } else {
                "rounded"
            }
        );
        if s.recursive {
            out.push_str("    fillcolor=\"#fdf1d8\";\n");
        }
        for p in &s.preds {
            in_stratum.insert(p.0);
            let _ = writeln!(out, "    p{} [label={}];", p.0, quote(&node_label(rb, *p)));
        }
        out.push_str("  }\n");
    }
    for &p in used.difference(&in_stratum) {
        let _ = writeln!(
            out,
            "  p{p} [label={}, style=dashed];",
            quote(&node_label(rb, PredId(p)))
        );
    }
    let mut edges: Vec<(u32, u32, &Vec<RuleId>)> = an.graph.all_edges().collect();
    edges.sort_by_key(|e| (e.0, e.1));
    for (a, b, rules) in edges {
        let mut names: Vec<&str> = Vec::new();
        let mut axioms = 0;
        for r in rules {
            let rule = rb.rule(*r);
            if rule.kind == RuleKind::Axiom {
                axioms += 1;
            } else {
                names.push(&rule.name);
            }
        }
        if axioms > 0 {
            names.push(if axioms == 1 { "1 axiom" } else { "axioms" });
        }
        let style = if names.iter().all(|n| n.contains("axiom")) {
            ", style=dashed, color=gray50"
        } else {
            ""
        };
        let _ = writeln!(
            out,
            "  p{a} -> p{b} [label={}{style}];",
            quote(&names.join("\\n"))
        );
    }
    // Late typing rules (crate::typing) re-derive known facts only; they do not order the
    // strata, so they are drawn apart.
    let mut late: Vec<(u32, u32)> = Vec::new();
    for &r in &an.typing.late {
        let rule = rb.rule(r);
        for b in &rule.body {
            let BodyAtom::Atom(a) = b else { continue };
            for h in &rule.head {
                if !late.contains(&(a.pred.0, h.pred.0)) {
                    late.push((a.pred.0, h.pred.0));
                }
            }
        }
    }
    late.sort();
    for (a, b) in late {
        let _ = writeln!(
            out,
            "  p{a} -> p{b} [label=\"provenance only\", style=dotted, color=gray70];"
        );
    }
    out.push_str("}\n");
    out
}

fn node_label(rb: &RuleBase, p: PredId) -> String {
    let pred = rb.pred(p);
    match pred.kind {
        PredKind::Class => pred.name.clone(),
        PredKind::ObjectProperty => format!("{} (object)", pred.name),
        PredKind::DataProperty => format!("{} (data)", pred.name),
    }
}
