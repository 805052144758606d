//! A recorded derivation's variable bindings, and where an engine keeps them.
//!
//! Every variable of a body atom holds the value in that atom's matched row (raw encoding:
//! joins compare raw values, so every occurrence holds the same bits). An engine can therefore
//! record only the values no premise row holds (numbers computed by built-ins, and variables
//! of atoms it does not record as premises) and read the others back from the premises' rows
//! when a derivation is asked for. The generated reasoner does, so it writes less per derivation
//! (the interpreter stores them all). [`binding_sources`] says which is which, for the engine and
//! the closure alike.

use crate::closure::{Premises, Relation};
use crate::ir::{BodyAtom, Rule, Term, VarId};
use std::fmt;
use std::hash::{Hash, Hasher};

/// Where a recorded derivation keeps the value of one rule variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BindingSource {
    /// In column `col` of the row of premise `premise` (its index in the derivation's
    /// premises).
    Premise { premise: u16, col: u8 },
    /// The `n`-th of the values stored with the derivation.
    Stored(u16),
}

/// Each variable's [`BindingSource`] (in `Rule::vars` order) for a derivation of `rule` that
/// records the body atoms `premises` (ascending body indexes, `StratumRule::premises`): the
/// first premise that has the variable, else the next stored value.
pub fn binding_sources(rule: &Rule, premises: &[usize]) -> Vec<BindingSource> {
    let mut stored = 0u16;
    (0..rule.vars.len() as u32)
        .map(|v| {
            let var = Term::Var(VarId(v));
            let found = premises
                .iter()
                .enumerate()
                .find_map(|(k, &i)| match &rule.body[i] {
                    BodyAtom::Atom(a) => a.args.iter().position(|t| *t == var).map(|col| (k, col)),
                    BodyAtom::Builtin(_) => None,
                });
            match found {
                Some((premise, col)) if premise <= u16::MAX as usize && col < 2 => {
                    BindingSource::Premise {
                        premise: premise as u16,
                        col: col as u8,
                    }
                }
                _ => {
                    stored += 1;
                    BindingSource::Stored(stored - 1)
                }
            }
        })
        .collect()
}

/// How many of a rule's values [`binding_sources`] leaves to be stored.
pub fn stored_count(sources: &[BindingSource]) -> usize {
    sources
        .iter()
        .filter(|s| matches!(s, BindingSource::Stored(_)))
        .count()
}

/// The values of a derivation's rule variables (raw encoding, `Rule::vars` order): as
/// recorded, or partly read from the premises' rows where the engine stored only the rest.
#[derive(Clone, Copy)]
pub struct Bindings<'a> {
    stored: &'a [u64],
    from_premises: Option<FromPremises<'a>>,
}

#[derive(Clone, Copy)]
struct FromPremises<'a> {
    sources: &'a [BindingSource],
    premises: Premises<'a>,
    relations: &'a [Relation],
}

impl<'a> Bindings<'a> {
    /// Every value, as recorded.
    pub fn stored(values: &'a [u64]) -> Self {
        Bindings {
            stored: values,
            from_premises: None,
        }
    }

    /// The values `sources` describe: `stored` holds the [`BindingSource::Stored`] ones, the
    /// others are read from the rows of `premises` in `relations`.
    pub fn from_premises(
        stored: &'a [u64],
        sources: &'a [BindingSource],
        premises: Premises<'a>,
        relations: &'a [Relation],
    ) -> Self {
        Bindings {
            stored,
            from_premises: Some(FromPremises {
                sources,
                premises,
                relations,
            }),
        }
    }

    /// The values as stored: all of them, or only the [`BindingSource::Stored`] ones.
    pub fn stored_values(&self) -> &'a [u64] {
        self.stored
    }

    pub fn len(&self) -> usize {
        match &self.from_premises {
            Some(p) => p.sources.len(),
            None => self.stored.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The value of variable `i`; `None` past the last, or where the premise it is read from
    /// is not in the closure.
    pub fn get(&self, i: usize) -> Option<u64> {
        let Some(p) = &self.from_premises else {
            return self.stored.get(i).copied();
        };
        match *p.sources.get(i)? {
            BindingSource::Stored(n) => self.stored.get(n as usize).copied(),
            BindingSource::Premise { premise, col } => {
                let f = p.premises.get(premise as usize)?;
                let row = p
                    .relations
                    .get(f.pred.0 as usize)?
                    .rows
                    .get(f.row as usize)?;
                Some(row[col as usize])
            }
        }
    }

    pub fn iter(&self) -> BindingsIter<'a> {
        BindingsIter {
            bindings: *self,
            next: 0,
        }
    }

    pub fn to_vec(&self) -> Vec<u64> {
        self.iter().collect()
    }
}

/// The values of [`Bindings`], in variable order.
pub struct BindingsIter<'a> {
    bindings: Bindings<'a>,
    next: usize,
}

impl Iterator for BindingsIter<'_> {
    type Item = u64;

    fn next(&mut self) -> Option<u64> {
        if self.next >= self.bindings.len() {
            return None;
        }
        self.next += 1;
        // A premise outside the closure cannot come from an engine; 0 keeps the length.
        Some(self.bindings.get(self.next - 1).unwrap_or(0))
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let n = self.bindings.len() - self.next;
        (n, Some(n))
    }
}

impl ExactSizeIterator for BindingsIter<'_> {}

impl<'a> IntoIterator for Bindings<'a> {
    type Item = u64;
    type IntoIter = BindingsIter<'a>;

    fn into_iter(self) -> BindingsIter<'a> {
        self.iter()
    }
}

/// Equal when the values are, however each is kept.
impl PartialEq for Bindings<'_> {
    fn eq(&self, other: &Self) -> bool {
        self.len() == other.len() && self.iter().eq(other.iter())
    }
}

impl Eq for Bindings<'_> {}

impl Hash for Bindings<'_> {
    fn hash<H: Hasher>(&self, state: &mut H) {
        self.len().hash(state);
        for v in self.iter() {
            v.hash(state);
        }
    }
}

impl fmt::Debug for Bindings<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::closure::RowIndex;
    use crate::text::parse_rule_base;

    #[test]
    fn premises_give_their_variables_and_the_rest_is_stored() {
        let rb = parse_rule_base(
            "class Fast
object at
data speed
rule fast: speed(?s, ?v), at(?s, ?f), ?w = mul(?v, 2.0), ?w > 1.0 => Fast(?s)",
        )
        .unwrap();
        let rule = &rb.rules[0];
        let var = |name: &str| rule.vars.iter().position(|v| v.name == name).unwrap();
        let sources = binding_sources(rule, &[0, 1]);
        // `s` is in both premises: the first one gives it.
        assert_eq!(
            sources[var("s")],
            BindingSource::Premise { premise: 0, col: 0 }
        );
        assert_eq!(
            sources[var("v")],
            BindingSource::Premise { premise: 0, col: 1 }
        );
        assert_eq!(
            sources[var("f")],
            BindingSource::Premise { premise: 1, col: 1 }
        );
        assert_eq!(sources[var("w")], BindingSource::Stored(0));
        assert_eq!(stored_count(&sources), 1);
        // Without `at` among the premises, `f` is stored too.
        let fewer = binding_sources(rule, &[0]);
        assert_eq!(stored_count(&fewer), 2);

        // Read back: the premises' rows, then the stored value.
        let relation = |rows: Vec<[u64; 2]>| Relation {
            rows,
            index: RowIndex::default(),
            asserted: 0,
            first_rule: vec![],
            first_derivation: vec![],
        };
        let (speed, at) = (
            rb.pred_by_name("speed").unwrap(),
            rb.pred_by_name("at").unwrap(),
        );
        let mut relations: Vec<Relation> =
            (0..rb.predicates.len()).map(|_| relation(vec![])).collect();
        relations[speed.0 as usize] = relation(vec![[9, 0], [7, 30]]);
        relations[at.0 as usize] = relation(vec![[7, 4]]);
        let (preds, rows) = ([speed, at], [1, 0]);
        let premises = Premises::new(&preds, &rows);
        let b = Bindings::from_premises(&[60], &sources, premises, &relations);
        let mut want = vec![0; rule.vars.len()];
        want[var("s")] = 7;
        want[var("v")] = 30;
        want[var("f")] = 4;
        want[var("w")] = 60;
        assert_eq!(b.to_vec(), want);
        assert_eq!(b, Bindings::stored(&want));
        assert_eq!(b.get(rule.vars.len()), None);
        // A premise outside the closure gives no value.
        let (preds, rows) = ([speed], [5]);
        let missing = Premises::new(&preds, &rows);
        let b = Bindings::from_premises(&[], &sources[..1], missing, &relations);
        assert_eq!(b.get(0), None);
    }
}
