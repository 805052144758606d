//! DriveReg-style retrieval: rules are grouped into "paragraphs" of similar text; the scene
//! summary is matched against paragraphs by BM25, then against the rules inside the chosen
//! paragraphs; the best `k` rules are returned.

use crate::bm25::Bm25;
use crate::corpus::RuleCorpus;
use crate::query::SceneQuery;
use crate::text::tokenize;
use crate::{Pool, Retriever};
use std::collections::HashMap;

#[derive(Debug, Clone, Copy)]
pub struct DriveRegParams {
    /// TF-IDF cosine to a paragraph's centroid at which a rule joins it.
    pub join_threshold: f64,
    /// Most paragraphs consulted for one query.
    pub max_paragraphs: usize,
}

impl Default for DriveRegParams {
    fn default() -> Self {
        DriveRegParams {
            join_threshold: 0.25,
            max_paragraphs: 3,
        }
    }
}

#[derive(Debug, Clone)]
pub struct DriveRegIndex {
    corpus: RuleCorpus,
    /// Member rule indices of each paragraph, in rule order.
    paragraphs: Vec<Vec<usize>>,
    paragraph_index: Bm25,
    rule_index: Bm25,
    params: DriveRegParams,
}

type Vector = HashMap<String, f64>;

fn tfidf(words: &[String], idf: &HashMap<String, f64>) -> Vector {
    let mut v: Vector = HashMap::new();
    for w in words {
        *v.entry(w.clone()).or_default() += idf.get(w).copied().unwrap_or(0.0);
    }
    let norm = v.values().map(|x| x * x).sum::<f64>().sqrt();
    if norm > 0.0 {
        for x in v.values_mut() {
            *x /= norm;
        }
    }
    v
}

fn cosine(a: &Vector, b: &Vector) -> f64 {
    let (small, large) = if a.len() < b.len() { (a, b) } else { (b, a) };
    let dot: f64 = small
        .iter()
        .map(|(k, x)| x * large.get(k).copied().unwrap_or(0.0))
        .sum();
    let na = a.values().map(|x| x * x).sum::<f64>().sqrt();
    let nb = b.values().map(|x| x * x).sum::<f64>().sqrt();
    if na == 0.0 || nb == 0.0 {
        0.0
    } else {
        dot / (na * nb)
    }
}

impl DriveRegIndex {
    pub fn new(corpus: RuleCorpus, params: DriveRegParams) -> Self {
        let n = corpus.docs.len() as f64;
        let mut df: HashMap<String, usize> = HashMap::new();
        for d in &corpus.docs {
            let mut seen: Vec<&String> = d.words.iter().collect();
            seen.sort();
            seen.dedup();
            for w in seen {
                *df.entry(w.clone()).or_default() += 1;
            }
        }
        let idf: HashMap<String, f64> = df
            .into_iter()
            .map(|(w, d)| (w, (n / d as f64).ln() + 1.0))
            .collect();

        // Greedy single-pass grouping in rule order: deterministic, and rules of one module
        // (which share vocabulary) tend to land together, as sections of a regulation do.
        let mut paragraphs: Vec<Vec<usize>> = Vec::new();
        let mut centroids: Vec<Vector> = Vec::new();
        for (i, d) in corpus.docs.iter().enumerate() {
            let v = tfidf(&d.words, &idf);
            let best = centroids
                .iter()
                .enumerate()
                .map(|(p, c)| (p, cosine(&v, c)))
                .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)));
            match best {
                Some((p, sim)) if sim >= params.join_threshold => {
                    paragraphs[p].push(i);
                    for (w, x) in v {
                        *centroids[p].entry(w).or_default() += x;
                    }
                }
                _ => {
                    paragraphs.push(vec![i]);
                    centroids.push(v);
                }
            }
        }
        let paragraph_texts: Vec<Vec<String>> = paragraphs
            .iter()
            .map(|members| {
                members
                    .iter()
                    .flat_map(|&i| corpus.docs[i].words.iter().cloned())
                    .collect()
            })
            .collect();
        let rule_texts: Vec<Vec<String>> = corpus.docs.iter().map(|d| d.words.clone()).collect();
        DriveRegIndex {
            paragraph_index: Bm25::new(&paragraph_texts),
            rule_index: Bm25::new(&rule_texts),
            corpus,
            paragraphs,
            params,
        }
    }

    pub fn paragraphs(&self) -> &[Vec<usize>] {
        &self.paragraphs
    }
}

impl Retriever for DriveRegIndex {
    fn name(&self) -> &'static str {
        "DriveReg"
    }

    fn retrieve(&self, query: &SceneQuery, k: usize, pool: Pool) -> Vec<String> {
        if k == 0 {
            return Vec::new();
        }
        let q = tokenize(&query.summary);
        let admitted = |i: usize| pool == Pool::AllRules || self.corpus.docs[i].is_risk;
        let mut ranked_paragraphs: Vec<(usize, f64)> = (0..self.paragraphs.len())
            .filter(|&p| self.paragraphs[p].iter().any(|&i| admitted(i)))
            .map(|p| (p, self.paragraph_index.score(p, &q)))
            .filter(|&(_, s)| s > 0.0)
            .collect();
        ranked_paragraphs.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));

        // Consult paragraphs best first until they hold k admissible rules (or the cap).
        let mut candidates: Vec<usize> = Vec::new();
        for &(p, _) in ranked_paragraphs.iter().take(self.params.max_paragraphs) {
            candidates.extend(self.paragraphs[p].iter().copied().filter(|&i| admitted(i)));
            if candidates.len() >= k {
                break;
            }
        }
        let mut scored: Vec<(usize, f64)> = candidates
            .into_iter()
            .map(|i| (i, self.rule_index.score(i, &q)))
            .collect();
        scored.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        scored
            .into_iter()
            .take(k)
            .map(|(i, _)| self.corpus.docs[i].id.clone())
            .collect()
    }
}
