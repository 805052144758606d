//! Okapi BM25 over token bags: the text similarity of the DriveReg-style baseline.

use std::collections::HashMap;

/// A BM25 index over a fixed set of documents.
#[derive(Debug, Clone)]
pub struct Bm25 {
    docs: Vec<HashMap<String, f64>>,
    lengths: Vec<f64>,
    avg_len: f64,
    doc_freq: HashMap<String, usize>,
    k1: f64,
    b: f64,
}

impl Bm25 {
    /// Standard parameters k1 = 1.2, b = 0.75.
    pub fn new(docs: &[Vec<String>]) -> Self {
        let mut doc_freq: HashMap<String, usize> = HashMap::new();
        let mut bags = Vec::with_capacity(docs.len());
        for doc in docs {
            let mut bag: HashMap<String, f64> = HashMap::new();
            for t in doc {
                *bag.entry(t.clone()).or_default() += 1.0;
            }
            for t in bag.keys() {
                *doc_freq.entry(t.clone()).or_default() += 1;
            }
            bags.push(bag);
        }
        let lengths: Vec<f64> = docs.iter().map(|d| d.len() as f64).collect();
        let avg_len = if lengths.is_empty() {
            0.0
        } else {
            lengths.iter().sum::<f64>() / lengths.len() as f64
        };
        Bm25 {
            docs: bags,
            lengths,
            avg_len,
            doc_freq,
            k1: 1.2,
            b: 0.75,
        }
    }

    fn idf(&self, term: &str) -> f64 {
        let n = self.docs.len() as f64;
        let df = *self.doc_freq.get(term).unwrap_or(&0) as f64;
        ((n - df + 0.5) / (df + 0.5) + 1.0).ln()
    }

    /// The BM25 score of document `doc` for `query`.
    pub fn score(&self, doc: usize, query: &[String]) -> f64 {
        let bag = &self.docs[doc];
        let norm = if self.avg_len > 0.0 {
            1.0 - self.b + self.b * self.lengths[doc] / self.avg_len
        } else {
            1.0
        };
        let mut seen = Vec::new();
        let mut total = 0.0;
        for term in query {
            if seen.contains(&term) {
                continue;
            }
            seen.push(term);
            let tf = *bag.get(term).unwrap_or(&0.0);
            if tf > 0.0 {
                total += self.idf(term) * tf * (self.k1 + 1.0) / (tf + self.k1 * norm);
            }
        }
        total
    }

    pub fn len(&self) -> usize {
        self.docs.len()
    }

    pub fn is_empty(&self) -> bool {
        self.docs.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn doc(s: &str) -> Vec<String> {
        s.split_whitespace().map(str::to_string).collect()
    }

    #[test]
    fn matching_terms_score_higher_and_rare_terms_weigh_more() {
        let idx = Bm25::new(&[
            doc("lead brak hard"),
            doc("pedestrian cross"),
            doc("lead slow"),
        ]);
        let q = doc("lead brak");
        assert!(idx.score(0, &q) > idx.score(2, &q));
        assert_eq!(idx.score(1, &q), 0.0);
        // "brak" is in one document, "lead" in two: the rarer term is worth more.
        assert!(idx.score(0, &doc("brak")) > idx.score(0, &doc("lead")));
    }
}
