//! Runs a rule base's `test` blocks through the reference interpreter (`drklc test`, the
//! language server) and measures which rules and body atoms the tests exercise.

use crate::analysis::{analyse, AnalysisError};
use crate::closure::{Closure, Engine, ProvenanceLevel};
use crate::interp::Interpreter;
use crate::ir::*;
use crate::near_miss::{why_not, NearMiss};
use std::borrow::Cow;

/// Why an expectation failed.
#[derive(Debug, Clone, PartialEq)]
pub enum Failure {
    /// `expect ATOM`: the atom is not in the closure.
    Missing { expectation: String },
    /// `expect ATOM by RULE`: the atom is there, but RULE does not derive it.
    WrongRule {
        expectation: String,
        rule: String,
        derived_by: Vec<String>,
    },
    /// `expect not ATOM`: the atom is in the closure, derived by these rules.
    Present {
        expectation: String,
        derived_by: Vec<String>,
    },
    /// `expect not ATOM by RULE`: RULE derives it.
    DerivedBy { expectation: String, rule: String },
    /// A fact of the `facts` block does not fit its predicate.
    BadFact { fact: String, error: String },
}

impl Failure {
    pub fn message(&self) -> String {
        let list = |v: &[String]| {
            if v.is_empty() {
                "no rule (asserted)".to_string()
            } else {
                v.join(", ")
            }
        };
        match self {
            Failure::Missing { expectation } => format!("expected {expectation}, but it is not in the closure"),
            Failure::WrongRule { expectation, rule, derived_by } => format!(
                "expected {expectation}: the fact holds but `{rule}` does not derive it (derived by {})",
                list(derived_by)
            ),
            Failure::Present { expectation, derived_by } => {
                format!("expected {expectation}, but it is in the closure (derived by {})", list(derived_by))
            }
            Failure::DerivedBy { expectation, rule } => format!("expected {expectation}, but `{rule}` derives it"),
            Failure::BadFact { fact, error } => format!("test fact {fact} is invalid: {error}"),
        }
    }
}

/// One failed expectation (or bad fact), with where it is written.
#[derive(Debug, Clone, PartialEq)]
pub struct FailedExpectation {
    pub failure: Failure,
    pub origin: Origin,
    /// For an expected fact that the rule meant to derive it does not: where that rule's body
    /// stops matching ([`crate::near_miss`]). The rule is the `by` rule; without `by`, each
    /// DSL rule that concludes the fact's predicate, when there are at most
    /// [`NEAR_MISS_RULES`] of them.
    pub why_not: Vec<NearMiss>,
}

/// The most rules a failed `expect ATOM` without `by` is explained by.
pub const NEAR_MISS_RULES: usize = 3;

#[derive(Debug, Clone, PartialEq)]
pub struct TestResult {
    pub name: String,
    pub origin: Origin,
    pub expectations: usize,
    pub failures: Vec<FailedExpectation>,
    /// Inconsistencies of the test's closure, as text (reported, not failures).
    pub inconsistencies: Vec<String>,
}

impl TestResult {
    pub fn passed(&self) -> bool {
        self.failures.is_empty()
    }
}

/// How much of the rule base the tests exercised.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Coverage {
    /// Per rule: the number of derivations over all tests.
    pub rule_derivations: Vec<usize>,
    /// Per rule and body item: whether some test's closure had a fact matching the atom on
    /// its own (its predicate, with its constants); a built-in counts once its rule fired.
    /// An unmatched atom of a rule that never fires is what the tests fail to provide.
    pub atoms_matched: Vec<Vec<bool>>,
}

impl Coverage {
    pub fn rules_fired(&self) -> usize {
        self.rule_derivations.iter().filter(|&&n| n > 0).count()
    }

    /// The DSL rules no test fired, in rule order, each with why: the body atoms no test has
    /// facts for, or that every atom has some but never together.
    pub fn never_fired(&self, rb: &RuleBase) -> Vec<NeverFired> {
        (0..rb.rules.len())
            .filter(|&i| rb.rules[i].kind != RuleKind::Axiom && self.rule_derivations[i] == 0)
            .map(|i| {
                let rule = &rb.rules[i];
                let missing: Vec<String> = rule
                    .body
                    .iter()
                    .enumerate()
                    .filter(|(k, b)| matches!(b, BodyAtom::Atom(_)) && !self.atoms_matched[i][*k])
                    .map(|(_, b)| crate::near_miss::condition_text(rb, rule, b))
                    .collect();
                let why = if missing.is_empty() {
                    "every atom has facts in some test, but never together".to_string()
                } else {
                    format!("no test has facts for {}", missing.join(", "))
                };
                NeverFired { rule: i, why }
            })
            .collect()
    }
}

/// A DSL rule that no test fires ([`Coverage::never_fired`]).
#[derive(Debug, Clone, PartialEq)]
pub struct NeverFired {
    /// Its index in the rule base.
    pub rule: usize,
    pub why: String,
}

#[derive(Debug, Clone, PartialEq)]
pub struct TestReport {
    pub results: Vec<TestResult>,
    pub coverage: Coverage,
}

impl TestReport {
    pub fn passed(&self) -> usize {
        self.results.iter().filter(|r| r.passed()).count()
    }

    pub fn failed(&self) -> usize {
        self.results.len() - self.passed()
    }
}

/// Runs every test of `rb` (those whose name contains `filter`, when given).
pub fn run_tests(rb: &RuleBase, filter: Option<&str>) -> Result<TestReport, Vec<AnalysisError>> {
    let an = analyse(rb)?;
    let mut coverage = Coverage {
        rule_derivations: vec![0; rb.rules.len()],
        atoms_matched: rb.rules.iter().map(|r| vec![false; r.body.len()]).collect(),
    };
    let mut results = Vec::new();
    for test in rb
        .tests
        .iter()
        .filter(|t| filter.is_none_or(|f| t.name.contains(f)))
    {
        let mut it = Interpreter::with_analysis(rb, Cow::Borrowed(&an));
        let mut failures = Vec::new();
        for f in &test.facts {
            if let Err(e) = it.insert_fact(f) {
                failures.push(FailedExpectation {
                    failure: Failure::BadFact {
                        fact: fact_text(rb, f),
                        error: e.to_string(),
                    },
                    origin: test.origin.clone(),
                    why_not: Vec::new(),
                });
            }
        }
        let closure = it.run(ProvenanceLevel::Full);
        record_coverage(rb, &closure, &mut coverage);
        for e in &test.expects {
            if let Some(failure) = check(rb, &closure, e) {
                let why_not = match failure {
                    Failure::Missing { .. } | Failure::WrongRule { .. } => {
                        near_misses(rb, &closure, e)
                    }
                    _ => Vec::new(),
                };
                failures.push(FailedExpectation {
                    failure,
                    origin: e.origin.clone(),
                    why_not,
                });
            }
        }
        let inconsistencies = closure
            .inconsistencies()
            .iter()
            .map(|i| closure.inconsistency_text(rb, i))
            .collect();
        results.push(TestResult {
            name: test.name.clone(),
            origin: test.origin.clone(),
            expectations: test.expects.len(),
            failures,
            inconsistencies,
        });
    }
    Ok(TestReport { results, coverage })
}

fn fact_text(rb: &RuleBase, f: &Fact) -> String {
    if (f.pred.0 as usize) < rb.predicates.len() {
        crate::pretty::fact(rb, f)
    } else {
        format!("#{}{:?}", f.pred.0, f.args)
    }
}

fn check(rb: &RuleBase, c: &Closure, e: &Expectation) -> Option<Failure> {
    // The front end's text may already say `not`.
    let expectation = if e.negated && !e.text.starts_with("not ") {
        format!("not {}", e.text)
    } else {
        e.text.clone()
    };
    let found = c.find(&e.fact);
    let derived_by: Vec<String> = found
        .map(|f| {
            c.rules_for(f)
                .iter()
                .map(|&r| rb.rule(r).name.clone())
                .collect()
        })
        .unwrap_or_default();
    let by = e.by.map(|r| rb.rule(r).name.clone());
    match (e.negated, found, by) {
        (false, None, _) => Some(Failure::Missing { expectation }),
        (false, Some(_), Some(rule)) if !derived_by.contains(&rule) => Some(Failure::WrongRule {
            expectation,
            rule,
            derived_by,
        }),
        (false, Some(_), _) => None,
        (true, Some(_), None) => Some(Failure::Present {
            expectation,
            derived_by,
        }),
        (true, Some(_), Some(rule)) if derived_by.contains(&rule) => {
            Some(Failure::DerivedBy { expectation, rule })
        }
        (true, _, _) => None,
    }
}

/// Where the rules meant to derive `e`'s fact stop matching the test's closure.
fn near_misses(rb: &RuleBase, closure: &Closure, e: &Expectation) -> Vec<NearMiss> {
    let rules: Vec<RuleId> = match e.by {
        Some(r) => vec![r],
        None => {
            let concluding: Vec<RuleId> = rb
                .rule_ids()
                .filter(|&r| {
                    let rule = rb.rule(r);
                    matches!(rule.origin, Origin::Source { .. })
                        && rule.head.iter().any(|h| h.pred == e.fact.pred)
                })
                .collect();
            if concluding.len() > NEAR_MISS_RULES {
                return Vec::new();
            }
            concluding
        }
    };
    rules
        .into_iter()
        .filter_map(|r| why_not(rb, closure, r, &e.fact))
        .collect()
}

fn record_coverage(rb: &RuleBase, c: &Closure, cov: &mut Coverage) {
    for d in c.derivations() {
        cov.rule_derivations[d.rule.0 as usize] += 1;
    }
    for (r, rule) in rb.rules.iter().enumerate() {
        let fired = cov.rule_derivations[r] > 0;
        for (i, b) in rule.body.iter().enumerate() {
            if cov.atoms_matched[r][i] {
                continue;
            }
            cov.atoms_matched[r][i] = match b {
                BodyAtom::Builtin(_) => fired,
                BodyAtom::Atom(a) => {
                    // Constants in raw form; a constant individual unknown to this closure
                    // matches nothing.
                    let consts: Option<Vec<Option<u64>>> = a
                        .args
                        .iter()
                        .map(|t| match t {
                            Term::Var(_) => Some(None),
                            Term::Const(Value::Ind(n)) => {
                                c.symbols().get(n).map(|s| Some(s as u64))
                            }
                            Term::Const(Value::Num(x)) => Some(Some(crate::closure::num_raw(*x))),
                        })
                        .collect();
                    consts.is_some_and(|consts| {
                        c.relation(a.pred).rows.iter().any(|row| {
                            consts
                                .iter()
                                .enumerate()
                                .all(|(i, k)| k.is_none_or(|k| row[i] == k))
                        })
                    })
                }
            };
        }
    }
}
