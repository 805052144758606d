//! Both baselines over one rule base, built once, and named the way tables and the command line
//! name them (`KnowVal@5`, `drivereg@16`). This is the entry point for callers that only want the
//! rule ids a baseline retrieves for a scene, e.g. the prompt's retrieved-rules mode.

use crate::corpus::RuleCorpus;
use crate::drivereg::DriveRegIndex;
use crate::knowval::KnowValIndex;
use crate::query::SceneQuery;
use crate::{Pool, Retriever};
use drkl_ir::{Fact, RuleBase};
use std::fmt;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Method {
    KnowVal,
    DriveReg,
}

/// A baseline at a depth: `KnowVal@5`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct MethodAt {
    pub method: Method,
    pub k: usize,
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Method::KnowVal => "KnowVal",
            Method::DriveReg => "DriveReg",
        })
    }
}

impl fmt::Display for MethodAt {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}@{}", self.method, self.k)
    }
}

impl MethodAt {
    /// Parses `knowval@5`, `DriveReg@16` (case-insensitive); the error says what is accepted.
    pub fn parse(spec: &str) -> Result<Self, String> {
        let bad = || {
            format!("`{spec}`: expected METHOD@K with METHOD knowval or drivereg and K > 0, e.g. knowval@5")
        };
        let (m, k) = spec.trim().split_once('@').ok_or_else(bad)?;
        let method = match m.to_ascii_lowercase().as_str() {
            "knowval" => Method::KnowVal,
            "drivereg" => Method::DriveReg,
            _ => return Err(bad()),
        };
        let k: usize = k.parse().map_err(|_| bad())?;
        if k == 0 {
            return Err(bad());
        }
        Ok(MethodAt { method, k })
    }
}

/// The KnowVal- and DriveReg-style indices of one rule base, with their default parameters.
#[derive(Debug, Clone)]
pub struct Baselines {
    pub knowval: KnowValIndex,
    pub drivereg: DriveRegIndex,
}

impl Baselines {
    pub fn new(rb: &RuleBase) -> Self {
        let corpus = RuleCorpus::from_rule_base(rb);
        Baselines {
            knowval: KnowValIndex::new(corpus.clone(), Default::default()),
            drivereg: DriveRegIndex::new(corpus, Default::default()),
        }
    }

    pub fn retriever(&self, method: Method) -> &dyn Retriever {
        match method {
            Method::KnowVal => &self.knowval,
            Method::DriveReg => &self.drivereg,
        }
    }

    /// The risk-rule ids a baseline retrieves for a scene from its initial facts F_s (the
    /// structured-perception query), best first: the input of the prompt's retrieved mode
    /// (`drkl_evidence::prompt::prompt(.., Mode::Retrieved, .., &ids, ..)`). Risk rules only,
    /// as in the planning comparison, whose prompt lists retrieved *risk* rules.
    pub fn risk_rules_for(&self, at: MethodAt, rb: &RuleBase, facts: &[Fact]) -> Vec<String> {
        let query = SceneQuery::from_facts(rb, facts);
        self.retriever(at.method)
            .retrieve(&query, at.k, Pool::RiskRules)
    }
}
