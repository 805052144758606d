//! KnowVal-style retrieval: each rule is a node carrying keywords; nodes whose keyword sets are
//! similar are linked. Scene keywords select seed nodes, which are expanded by their neighbours;
//! the best `k` nodes are returned.

use crate::corpus::RuleCorpus;
use crate::query::SceneQuery;
use crate::{Pool, Retriever};
use std::collections::{BTreeSet, HashMap};

/// Parameters of the keyword graph. The defaults are fixed (not tuned on the evaluation
/// scenes) so that the baseline stays a baseline.
#[derive(Debug, Clone, Copy)]
pub struct KnowValParams {
    /// Jaccard similarity of two rules' keyword sets at which they are linked.
    pub link_threshold: f64,
    /// Fraction of `k` taken as seeds (at least one).
    pub seed_fraction: f64,
    /// A neighbour's score is its seed's score × link similarity × this decay.
    pub expansion_decay: f64,
}

impl Default for KnowValParams {
    fn default() -> Self {
        KnowValParams {
            link_threshold: 0.3,
            seed_fraction: 0.5,
            expansion_decay: 0.8,
        }
    }
}

#[derive(Debug, Clone)]
pub struct KnowValIndex {
    corpus: RuleCorpus,
    keyword_sets: Vec<BTreeSet<String>>,
    /// Neighbours of each node with their link similarity, most similar first.
    neighbours: Vec<Vec<(usize, f64)>>,
    idf: HashMap<String, f64>,
    params: KnowValParams,
}

fn jaccard(a: &BTreeSet<String>, b: &BTreeSet<String>) -> f64 {
    let inter = a.intersection(b).count() as f64;
    let union = a.union(b).count() as f64;
    if union == 0.0 {
        0.0
    } else {
        inter / union
    }
}

impl KnowValIndex {
    pub fn new(corpus: RuleCorpus, params: KnowValParams) -> Self {
        let keyword_sets: Vec<BTreeSet<String>> = corpus
            .docs
            .iter()
            .map(|d| d.keywords.iter().cloned().collect())
            .collect();
        let n = keyword_sets.len();
        let mut neighbours = vec![Vec::new(); n];
        for i in 0..n {
            for j in (i + 1)..n {
                let sim = jaccard(&keyword_sets[i], &keyword_sets[j]);
                if sim >= params.link_threshold {
                    neighbours[i].push((j, sim));
                    neighbours[j].push((i, sim));
                }
            }
        }
        for list in &mut neighbours {
            list.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        }
        let mut df: HashMap<String, usize> = HashMap::new();
        for set in &keyword_sets {
            for kw in set {
                *df.entry(kw.clone()).or_default() += 1;
            }
        }
        let idf = df
            .into_iter()
            .map(|(kw, d)| (kw, ((n as f64 + 1.0) / (d as f64 + 0.5)).ln()))
            .collect();
        KnowValIndex {
            corpus,
            keyword_sets,
            neighbours,
            idf,
            params,
        }
    }

    /// Number of links in the keyword graph (each counted once).
    pub fn edge_count(&self) -> usize {
        self.neighbours.iter().map(Vec::len).sum::<usize>() / 2
    }
}

impl Retriever for KnowValIndex {
    fn name(&self) -> &'static str {
        "KnowVal"
    }

    fn retrieve(&self, query: &SceneQuery, k: usize, pool: Pool) -> Vec<String> {
        if k == 0 {
            return Vec::new();
        }
        let in_pool: Vec<bool> = {
            let mut v = vec![false; self.corpus.docs.len()];
            for i in self.corpus.in_pool(pool) {
                v[i] = true;
            }
            v
        };
        let query_set: BTreeSet<&String> = query.keywords.iter().collect();
        // Seeds are matched over the whole graph: a node outside the pool (an event rule when
        // only risk rules are returned) can still lead, through its links, to pool nodes. Walk
        // down the ranking until `n_seeds` pool nodes are seeds.
        let mut ranked_all: Vec<(usize, f64)> = (0..self.keyword_sets.len())
            .map(|i| {
                let score: f64 = self.keyword_sets[i]
                    .iter()
                    .filter(|kw| query_set.contains(kw))
                    .map(|kw| self.idf.get(kw).copied().unwrap_or(0.0))
                    .sum();
                (i, score)
            })
            .filter(|&(_, s)| s > 0.0)
            .collect();
        ranked_all.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        let n_seeds = ((k as f64 * self.params.seed_fraction).ceil() as usize).max(1);
        let mut seeds: Vec<(usize, f64)> = Vec::new();
        let mut pool_seeds = 0;
        for (i, s) in ranked_all {
            if pool_seeds == n_seeds {
                break;
            }
            if in_pool[i] {
                pool_seeds += 1;
            }
            seeds.push((i, s));
        }

        let mut scores: HashMap<usize, f64> =
            seeds.iter().copied().filter(|&(i, _)| in_pool[i]).collect();
        for &(seed, seed_score) in &seeds {
            for &(nb, sim) in &self.neighbours[seed] {
                if !in_pool[nb] {
                    continue;
                }
                let s = seed_score * sim * self.params.expansion_decay;
                let e = scores.entry(nb).or_insert(0.0);
                if s > *e {
                    *e = s;
                }
            }
        }
        let mut ranked: Vec<(usize, f64)> = scores.into_iter().collect();
        ranked.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        ranked
            .into_iter()
            .take(k)
            .map(|(i, _)| self.corpus.docs[i].id.clone())
            .collect()
    }
}
