//! Text normalisation shared by both retrievers: identifiers split into words, lower case,
//! stop words dropped, a light suffix stemmer so that "braking" and "brakes" meet.

/// Words that carry no retrieval signal in rule texts and scene summaries.
const STOP_WORDS: &[&str] = &[
    "a", "an", "the", "of", "to", "in", "on", "at", "and", "or", "is", "are", "be", "by", "for",
    "with", "from", "its", "it", "this", "that", "than", "as", "has", "have", "into", "onto",
    "under", "over", "while", "when", "which", "who", "whose", "s", "m", "per", "there", "their",
    "scene", "rule", "state", "frame", "current", "ego",
];

/// Splits identifiers and prose into normalised word stems.
///
/// `HardBraking` → `hard`, `brak`; `poses_risk_to` → `pose`, `risk`; `"Lead brakes"` → `lead`,
/// `brak`. `ego` is a stop word: every rule and every scene mention it.
pub fn tokenize(text: &str) -> Vec<String> {
    let mut words = Vec::new();
    for chunk in text.split(|c: char| !c.is_alphanumeric()) {
        for word in split_camel(chunk) {
            let lower = word.to_lowercase();
            if lower.len() < 2 || lower.chars().all(|c| c.is_ascii_digit()) {
                continue;
            }
            if STOP_WORDS.contains(&lower.as_str()) {
                continue;
            }
            words.push(stem(&lower));
        }
    }
    words
}

/// `LeadVehicleBraking` → [`Lead`, `Vehicle`, `Braking`]; `VRUAhead` → [`VRU`, `Ahead`].
fn split_camel(s: &str) -> Vec<&str> {
    let chars: Vec<(usize, char)> = s.char_indices().collect();
    let mut out = Vec::new();
    let mut start = 0;
    for i in 1..chars.len() {
        let (pos, c) = chars[i];
        let prev = chars[i - 1].1;
        let next_lower = chars.get(i + 1).is_some_and(|(_, n)| n.is_lowercase());
        let boundary = (c.is_uppercase() && prev.is_lowercase())
            || (c.is_uppercase() && prev.is_uppercase() && next_lower)
            || (c.is_ascii_digit() != prev.is_ascii_digit());
        if boundary {
            out.push(&s[start..pos]);
            start = pos;
        }
    }
    if start < s.len() {
        out.push(&s[start..]);
    }
    out
}

/// A deliberately small suffix stemmer: enough to conflate the inflections that rule names and
/// descriptions use, and deterministic.
pub fn stem(word: &str) -> String {
    let w = word;
    for suffix in ["ings", "ing", "ies", "ied", "ers", "er", "es", "ed", "s"] {
        if let Some(base) = w.strip_suffix(suffix) {
            if base.len() >= 3 {
                let base = match suffix {
                    "ies" | "ied" => format!("{base}y"),
                    _ => base.to_string(),
                };
                return strip_trailing_e(base);
            }
        }
    }
    strip_trailing_e(w.to_string())
}

fn strip_trailing_e(mut w: String) -> String {
    if w.len() > 3 && w.ends_with('e') {
        w.pop();
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splits_identifiers_and_stems() {
        assert_eq!(tokenize("HardBraking"), vec!["hard", "brak"]);
        assert_eq!(tokenize("poses_risk_to"), vec!["pos", "risk"]);
        assert_eq!(
            tokenize("the lead brakes hard"),
            vec!["lead", "brak", "hard"]
        );
        assert_eq!(tokenize("VRUAhead"), vec!["vru", "ahead"]);
        assert!(tokenize("ego @ f0 12.5").is_empty());
    }

    #[test]
    fn conflates_inflections() {
        assert_eq!(stem("crossing"), stem("crosses"));
        assert_eq!(stem("vehicles"), stem("vehicle"));
        assert_eq!(stem("pedestrians"), stem("pedestrian"));
    }
}
