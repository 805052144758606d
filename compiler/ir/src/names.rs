//! Human words for term names, shared by every stage that writes prose (descriptions, evidence).

/// A readable name for a term without a label: `HardBraking` → "hard braking",
/// `gap_to_lead` → "gap to lead", `lead_vehicle_braking_risk` → "lead vehicle braking risk".
pub fn words_of(name: &str) -> String {
    let mut out = String::new();
    for (i, c) in name.chars().enumerate() {
        if c == '_' {
            out.push(' ');
        } else if c.is_uppercase() {
            if i > 0 && !out.ends_with(' ') {
                out.push(' ');
            }
            out.extend(c.to_lowercase());
        } else {
            out.push(c);
        }
    }
    out
}
