//! The reference interpreter: stratified semi-naive evaluation of the analysed plans, with
//! provenance at any [`ProvenanceLevel`]. It is the oracle the generated reasoner is tested
//! against, and the engine of `drklc test`, the language server and `drkl reason --rules`.

use crate::analysis::{
    analyse, Access, Analysis, AnalysisError, Arg, Plan, Step, StratumRule, Version,
};
use crate::builtins;
use crate::closure::*;
use crate::ir::*;
use rustc_hash::{FxHashMap, FxHashSet};
use std::borrow::Cow;

pub struct Interpreter<'rb> {
    rb: &'rb RuleBase,
    an: Cow<'rb, Analysis>,
    /// The analysis's premise predicates, the table the closure reads the log by.
    premise_preds: PremisePreds,
    symbols: Symbols,
    rels: Vec<Relation>,
}

impl<'rb> Interpreter<'rb> {
    /// Analyses `rb` and prepares an empty fact base.
    pub fn new(rb: &'rb RuleBase) -> Result<Self, Vec<AnalysisError>> {
        let an = analyse(rb)?;
        Ok(Self::with_analysis(rb, Cow::Owned(an)))
    }

    /// With an analysis already computed (`drklc test` runs many tests on one rule base).
    pub fn with_analysis(rb: &'rb RuleBase, an: Cow<'rb, Analysis>) -> Self {
        let mut symbols = Symbols::default();
        for c in &an.constants {
            symbols.intern(c);
        }
        let premise_preds = PremisePreds::Shared(
            an.premise_preds(rb)
                .into_iter()
                .map(Vec::into_boxed_slice)
                .collect(),
        );
        Interpreter {
            rb,
            an,
            premise_preds,
            symbols,
            rels: vec![Relation::default(); rb.predicates.len()],
        }
    }
}

impl Engine for Interpreter<'_> {
    fn rule_base(&self) -> &RuleBase {
        self.rb
    }

    fn split(&mut self) -> (&RuleBase, &mut Symbols) {
        (self.rb, &mut self.symbols)
    }

    fn insert_row(&mut self, pred: PredId, row: Row) {
        self.rels[pred.0 as usize].insert(row);
    }

    fn run(self, level: ProvenanceLevel) -> Closure {
        let mut ev = Eval::new(self.rb, &self.symbols, self.rels, level);
        for stratum in &self.an.strata {
            if stratum.provenance_only && level == ProvenanceLevel::Off {
                continue;
            }
            ev.snapshot();
            if !stratum.recursive {
                for sr in &stratum.rules {
                    for plan in &sr.plans {
                        ev.run_plan(sr, plan);
                    }
                }
                continue;
            }
            let mut round = 0;
            loop {
                for sr in &stratum.rules {
                    for plan in &sr.plans {
                        // A rule without a body atom of its own stratum runs once, first round.
                        if plan.delta.is_some() || round == 0 {
                            ev.run_plan(sr, plan);
                        }
                    }
                }
                round += 1;
                let grew = stratum
                    .preds
                    .iter()
                    .any(|p| ev.rels[p.0 as usize].rows.len() as u32 > ev.end[p.0 as usize]);
                if !grew {
                    break;
                }
                for p in &stratum.preds {
                    let i = p.0 as usize;
                    ev.start[i] = ev.end[i];
                    ev.end[i] = ev.rels[i].rows.len() as u32;
                }
            }
        }
        let (rels, extra, derivations) = (ev.rels, ev.extra, ev.derivations);
        Closure::from_parts(
            self.rb,
            level,
            self.symbols,
            rels,
            extra,
            derivations,
            self.premise_preds,
        )
    }
}

/// Where a scan of a join stands: the step, what it matches, and the rows still to try.
struct Cursor<'a> {
    step: usize,
    body: usize,
    pred: PredId,
    args: &'a [Arg],
    table: &'a [Row],
    rows: Rows<'a>,
}

enum Rows<'a> {
    Range(std::ops::Range<u32>),
    /// An index bucket's rows from the version's first, ascending: they end before `hi`.
    Bucket(std::slice::Iter<'a, u32>, u32),
}

impl Iterator for Rows<'_> {
    type Item = u32;

    #[inline]
    fn next(&mut self) -> Option<u32> {
        match self {
            Rows::Range(r) => r.next(),
            Rows::Bucket(rows, hi) => rows.next().copied().filter(|r| r < hi),
        }
    }
}

/// The rule a plan belongs to, as the join needs it.
struct Site<'a> {
    rule: &'a Rule,
    id: RuleId,
    heads: &'a [usize],
    /// Body atoms recorded as premises (StratumRule::premises).
    premises: &'a [usize],
}

/// A derived head fact waiting to be inserted after its plan ran.
struct Pending {
    pred: PredId,
    row: Row,
    rule: RuleId,
    /// The premises' rows (their predicates are the rule's premise atoms').
    premises: Vec<u32>,
    bindings: Vec<u64>,
}

struct Eval<'a> {
    rb: &'a RuleBase,
    symbols: &'a Symbols,
    level: ProvenanceLevel,
    rels: Vec<Relation>,
    /// Per predicate and column: value → rows holding it, ascending.
    idx: Vec<[FxHashMap<u64, Vec<u32>>; 2]>,
    /// Delta of the current round: `start..end`; `Full` reads `0..end`, `Old` `0..start`.
    start: Vec<u32>,
    end: Vec<u32>,
    /// The (fact, rule) pairs beyond each fact's first rule, in the order found (as the
    /// generated reasoner records them); `seen` dedups them.
    extra: Vec<ExtraPair>,
    seen: FxHashSet<(FactRef, RuleId)>,
    derivations: DerivationLog,
}

impl<'a> Eval<'a> {
    fn new(
        rb: &'a RuleBase,
        symbols: &'a Symbols,
        mut rels: Vec<Relation>,
        level: ProvenanceLevel,
    ) -> Self {
        let mut idx: Vec<[FxHashMap<u64, Vec<u32>>; 2]> = Vec::with_capacity(rels.len());
        for (p, rel) in rels.iter_mut().enumerate() {
            rel.asserted = rel.rows.len() as u32;
            if level >= ProvenanceLevel::RulesPerFact {
                rel.first_rule = vec![NO_RULE; rel.rows.len()];
            }
            if level >= ProvenanceLevel::FirstPerRule {
                rel.first_derivation = vec![NO_ROW; rel.rows.len()];
            }
            let mut ix: [FxHashMap<u64, Vec<u32>>; 2] = Default::default();
            let arity = rb.predicates[p].kind.arity();
            for (r, row) in rel.rows.iter().enumerate() {
                for c in 0..arity {
                    ix[c].entry(row[c]).or_default().push(r as u32);
                }
            }
            idx.push(ix);
        }
        let n = rels.len();
        Eval {
            rb,
            symbols,
            level,
            rels,
            idx,
            start: vec![0; n],
            end: vec![0; n],
            extra: Vec::new(),
            seen: FxHashSet::default(),
            derivations: DerivationLog::default(),
        }
    }

    /// At the start of a stratum every relation's rows so far are its first delta.
    fn snapshot(&mut self) {
        for (i, rel) in self.rels.iter().enumerate() {
            self.start[i] = 0;
            self.end[i] = rel.rows.len() as u32;
        }
    }

    fn run_plan(&mut self, sr: &StratumRule, plan: &Plan) {
        let (rule, heads) = (sr.rule, &sr.heads[..]);
        let r = self.rb.rule(rule);
        let mut binds = vec![0u64; r.vars.len()];
        let mut premises = vec![
            FactRef {
                pred: PredId(0),
                row: 0
            };
            r.body.len()
        ];
        let mut out = Vec::new();
        let site = Site {
            rule: r,
            id: rule,
            heads,
            premises: &sr.premises,
        };
        self.join(&site, plan, &mut binds, &mut premises, &mut out);
        for p in out {
            self.add(p);
        }
    }

    fn const_raw(&self, v: &Value) -> u64 {
        match v {
            Value::Ind(n) => self.symbols.get(n).map(|s| s as u64).unwrap_or(u64::MAX),
            Value::Num(x) => num_raw(*x),
        }
    }

    fn term_raw(&self, t: &Term, binds: &[u64]) -> u64 {
        match t {
            Term::Var(v) => binds[v.0 as usize],
            Term::Const(c) => self.const_raw(c),
        }
    }

    /// Runs a plan's join: a nested loop over its steps, kept on an explicit stack of one
    /// cursor per scan entered (a rule of thousands of atoms needs no deep thread stack). A
    /// filter or a computation has one outcome, so it needs no cursor: it runs as it is reached.
    fn join(
        &self,
        site: &Site,
        plan: &Plan,
        binds: &mut [u64],
        premises: &mut [FactRef],
        out: &mut Vec<Pending>,
    ) {
        let mut cursors: Vec<Cursor> = Vec::new();
        let mut from = 0;
        loop {
            // Past the last matched scan: its builtins, then the next scan's first match (the
            // scan is kept only if it has one) or the head.
            if let Some(k) = self.builtins(site.rule, plan, from, binds) {
                match self.cursor(plan, k, binds) {
                    Some(mut cursor) => {
                        if self.advance(&mut cursor, binds, premises) {
                            cursors.push(cursor);
                            from = k + 1;
                            continue;
                        }
                    }
                    None => self.emit(site, binds, premises, out),
                }
            }
            // The next match of the innermost scan that has one left.
            loop {
                let Some(cursor) = cursors.last_mut() else {
                    return;
                };
                if self.advance(cursor, binds, premises) {
                    from = cursor.step + 1;
                    break;
                }
                cursors.pop();
            }
        }
    }

    /// Runs the filters and computations from step `k` up to the next scan; the index of that
    /// scan (or the number of steps) if they all pass.
    fn builtins(&self, r: &Rule, plan: &Plan, mut k: usize, binds: &mut [u64]) -> Option<usize> {
        while let Some(step) = plan.steps.get(k) {
            let passed = match step {
                Step::Scan { .. } => return Some(k),
                Step::Filter { body } => match &r.body[*body] {
                    BodyAtom::Builtin(b) => self.filter(r, b, binds),
                    BodyAtom::Atom(_) => false,
                },
                Step::Compute { body, bind } => self.compute(&r.body[*body], *bind, binds),
            };
            if !passed {
                return None;
            }
            k += 1;
        }
        Some(k)
    }

    /// The rows a scan (step `k`) may match, given the bindings of the steps before it; `None`
    /// past the last step.
    fn cursor<'p>(&'p self, plan: &'p Plan, k: usize, binds: &[u64]) -> Option<Cursor<'p>> {
        let Step::Scan {
            body,
            pred,
            version,
            access,
            args,
        } = plan.steps.get(k)?
        else {
            return None;
        };
        let p = pred.0 as usize;
        let rel = &self.rels[p];
        let (lo, hi) = match version {
            Version::Full => (0, self.end[p]),
            Version::Old => (0, self.start[p]),
            Version::Delta => (self.start[p], self.end[p]),
            Version::Asserted => (0, rel.asserted.min(self.end[p])),
            Version::Derived => (rel.asserted, self.end[p]),
        };
        let rows = match access {
            Access::Lookup => {
                let mut key = [0u64; 2];
                for (c, a) in args.iter().enumerate() {
                    key[c] = self.arg_raw(a, binds);
                }
                let row = rel.find(&key).filter(|&row_id| row_id >= lo && row_id < hi);
                Rows::Range(row.map_or(0..0, |r| r..r + 1))
            }
            Access::Index(c) => {
                let key = self.arg_raw(&args[*c], binds);
                let bucket = match self.idx[p][*c].get(&key) {
                    Some(bucket) => &bucket[bucket.partition_point(|&x| x < lo)..],
                    None => &[],
                };
                Rows::Bucket(bucket.iter(), hi)
            }
            Access::Scan => Rows::Range(lo..hi),
        };
        Some(Cursor {
            step: k,
            body: *body,
            pred: *pred,
            args,
            table: &rel.rows,
            rows,
        })
    }

    /// Moves a scan to its next matching row: binds its variables and premise and returns
    /// true, or returns false when it has none left.
    #[inline(always)]
    fn advance(&self, c: &mut Cursor, binds: &mut [u64], premises: &mut [FactRef]) -> bool {
        for row_id in c.rows.by_ref() {
            if self.matches(c.table[row_id as usize], c.args, binds) {
                premises[c.body] = FactRef {
                    pred: c.pred,
                    row: row_id,
                };
                return true;
            }
        }
        false
    }

    /// A computation `out = op(args)`: binds `out`, or checks it when it is bound already.
    fn compute(&self, atom: &BodyAtom, bind: bool, binds: &mut [u64]) -> bool {
        let BodyAtom::Builtin(Builtin::Arith { op, out, args }) = atom else {
            return false;
        };
        let a = raw_num(self.term_raw(&args[0], binds));
        let b = args
            .get(1)
            .map(|t| raw_num(self.term_raw(t, binds)))
            .unwrap_or(0.0);
        let Some(x) = builtins::arith(*op, a, b) else {
            return false;
        };
        let raw = num_raw(x);
        if bind {
            binds[out.0 as usize] = raw;
            true
        } else {
            binds[out.0 as usize] == raw
        }
    }

    /// Whether a row fits a scan's arguments; binds the variables it binds, left to right.
    fn matches(&self, row: [u64; 2], args: &[Arg], binds: &mut [u64]) -> bool {
        for (c, a) in args.iter().enumerate() {
            match a {
                Arg::Bind(v) => binds[v.0 as usize] = row[c],
                _ => {
                    if self.arg_raw(a, binds) != row[c] {
                        return false;
                    }
                }
            }
        }
        true
    }

    fn arg_raw(&self, a: &Arg, binds: &[u64]) -> u64 {
        match a {
            Arg::Const(c) => self.const_raw(c),
            Arg::Bound(v) | Arg::Bind(v) => binds[v.0 as usize],
        }
    }

    fn filter(&self, r: &Rule, b: &Builtin, binds: &[u64]) -> bool {
        match b {
            Builtin::Compare { op, lhs, rhs, .. } => {
                let (x, y) = (self.term_raw(lhs, binds), self.term_raw(rhs, binds));
                let numeric = crate::analysis::term_sort(r, lhs) == Sort::Number
                    && crate::analysis::term_sort(r, rhs) == Sort::Number;
                builtins::compare_raw(*op, numeric, x, y)
            }
            Builtin::Different(a, c) => self.term_raw(a, binds) != self.term_raw(c, binds),
            Builtin::Same(a, c) => self.term_raw(a, binds) == self.term_raw(c, binds),
            Builtin::Arith { .. } => false,
        }
    }

    fn emit(&self, site: &Site, binds: &[u64], premises: &[FactRef], out: &mut Vec<Pending>) {
        let (r, rule) = (site.rule, site.id);
        let records = self.level >= ProvenanceLevel::FirstPerRule;
        for &h in site.heads {
            let atom = &r.head[h];
            let mut row = [0u64; 2];
            for (c, t) in atom.args.iter().enumerate() {
                row[c] = self.term_raw(t, binds);
            }
            let (prem, bindings) = if records {
                let prem = site.premises.iter().map(|&i| premises[i].row).collect();
                (prem, binds.to_vec())
            } else {
                (Vec::new(), Vec::new())
            };
            out.push(Pending {
                pred: atom.pred,
                row,
                rule,
                premises: prem,
                bindings,
            });
        }
    }

    fn add(&mut self, p: Pending) {
        let pi = p.pred.0 as usize;
        let arity = self.rb.predicates[pi].kind.arity();
        let rel = &mut self.rels[pi];
        // Whether (fact, rule) is a new pair (the first derivation by this rule), and whether
        // it is the fact's first pair (its record is the fact's first derivation).
        let recording = self.level >= ProvenanceLevel::FirstPerRule;
        let (row_id, new_pair, first_pair) = match rel.insert(p.row) {
            Some(row_id) => {
                for c in 0..arity {
                    self.idx[pi][c].entry(p.row[c]).or_default().push(row_id);
                }
                if self.level >= ProvenanceLevel::RulesPerFact {
                    rel.first_rule.push(p.rule.0);
                }
                if recording {
                    rel.first_derivation.push(self.derivations.len() as u32);
                }
                (row_id, true, false)
            }
            None => {
                let row_id = rel.find(&p.row).expect("a row that is not new is stored");
                let (mut new_pair, mut first_pair) = (false, false);
                if self.level >= ProvenanceLevel::RulesPerFact {
                    let first = &mut rel.first_rule[row_id as usize];
                    let fact = FactRef {
                        pred: p.pred,
                        row: row_id,
                    };
                    if *first == NO_RULE {
                        *first = p.rule.0;
                        (new_pair, first_pair) = (true, true);
                    } else if *first != p.rule.0 && self.seen.insert((fact, p.rule)) {
                        new_pair = true;
                        self.extra.push(ExtraPair {
                            fact,
                            rule: p.rule,
                            record: if recording {
                                self.derivations.len() as u32
                            } else {
                                NO_ROW
                            },
                        });
                    }
                }
                (row_id, new_pair, first_pair)
            }
        };
        if self.level == ProvenanceLevel::Full
            || (new_pair && self.level == ProvenanceLevel::FirstPerRule)
        {
            if first_pair {
                rel.first_derivation[row_id as usize] = self.derivations.len() as u32;
            }
            let head = FactRef {
                pred: p.pred,
                row: row_id,
            };
            self.derivations
                .push(head, p.rule, &p.premises, &p.bindings);
        }
    }
}
