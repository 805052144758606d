//! Rule-base-wide names: modules, constants, rules and tests of every file, checked for
//! duplicates (E0701), plus the names of items that failed to parse, which later passes treat
//! as known so that one syntax error does not turn into a cascade of unknown-name errors.

use super::units::{parse_unit, Dim, UNIT_NAMES};
use super::Constant;
use crate::diagnostics::{did_you_mean, Code, Diagnostic};
use crate::source::FileId;
use crate::syntax::ast::{self, Item, Quantity, Span};
use crate::syntax::Parsed;
use std::collections::{BTreeMap, BTreeSet};

/// Where a rule-base item was defined.
#[derive(Debug, Clone, Copy)]
pub struct Def {
    pub file: FileId,
    pub span: Span,
}

#[derive(Debug, Default)]
pub struct Globals {
    pub constants: BTreeMap<String, Constant>,
    pub rules: BTreeMap<String, Def>,
    pub tests: BTreeMap<String, Def>,
    /// Module name of each file.
    pub modules: BTreeMap<FileId, String>,
    /// Names of items that did not parse: uses of them are not reported.
    pub broken_constants: BTreeSet<String>,
    pub broken_rules: BTreeSet<String>,
    /// Constants whose value did not check (unknown unit): uses are silently poisoned.
    pub poisoned_constants: BTreeSet<String>,
    /// Whether some item of some file failed to parse without a recognisable name.
    pub has_anonymous_broken_item: bool,
}

/// A literal's value in SI units and its dimension; an unknown unit is reported (E0104).
pub fn quantity_value(
    file: FileId,
    q: &Quantity,
    diags: &mut Vec<Diagnostic>,
) -> Option<(f64, Dim)> {
    match &q.unit {
        None => Some((q.value, Dim::NONE)),
        Some(u) => match parse_unit(&u.text) {
            Ok(unit) => Some((q.value * unit.factor, unit.dim)),
            Err(e) => {
                let mut d = Diagnostic::new(Code::E0104, format!("unknown unit `{}`", e.factor))
                    .at(file, u.span, "not a unit DRKL knows");
                d = match did_you_mean(&e.factor, UNIT_NAMES.iter().copied()) {
                    Some(s) if !e.factor.is_empty() => d.with_help(format!("did you mean `{s}`?")),
                    _ => d.with_help(
                        "units are products of m, s, kg, rad (and km, cm, h, ms, deg, g) with powers, e.g. `m/s^2`",
                    ),
                };
                diags.push(d);
                None
            }
        },
    }
}

pub fn collect(files: &[(FileId, &Parsed)], diags: &mut Vec<Diagnostic>) -> Globals {
    let mut g = Globals::default();
    for (file, parsed) in files {
        let file = *file;
        for b in &parsed.broken {
            match (b.kind, &b.name) {
                ("const", Some(n)) => {
                    g.broken_constants.insert(n.clone());
                }
                ("rule", Some(n)) => {
                    g.broken_rules.insert(n.clone());
                }
                (_, None) => g.has_anonymous_broken_item = true,
                _ => {}
            }
        }
        check_module_header(file, parsed, diags, &mut g);
        for item in &parsed.ast.items {
            match item {
                Item::Module(_) => {}
                Item::Const(c) => {
                    if let Some(prev) = g.constants.get(&c.name.name) {
                        diags.push(duplicate(
                            "constant",
                            &c.name,
                            Def {
                                file: prev.file,
                                span: prev.span,
                            },
                            file,
                        ));
                        continue;
                    }
                    let value = quantity_value(file, &c.value, diags);
                    if value.is_none() {
                        g.poisoned_constants.insert(c.name.name.clone());
                    }
                    let (value, dim) = value.unwrap_or((0.0, Dim::NONE));
                    g.constants.insert(
                        c.name.name.clone(),
                        Constant {
                            name: c.name.name.clone(),
                            value,
                            dim,
                            source: c.source.as_ref().map(|s| s.value.clone()),
                            doc: c.doc.as_ref().map(|d| d.text.clone()),
                            file,
                            span: c.name.span,
                        },
                    );
                }
                Item::Rule(r) => {
                    if let Some(prev) = g.rules.get(&r.name.name) {
                        diags.push(duplicate("rule", &r.name, *prev, file));
                    } else {
                        g.rules.insert(
                            r.name.name.clone(),
                            Def {
                                file,
                                span: r.name.span,
                            },
                        );
                    }
                }
                Item::Test(t) => {
                    if let Some(prev) = g.tests.get(&t.name.name) {
                        diags.push(duplicate("test", &t.name, *prev, file));
                    } else {
                        g.tests.insert(
                            t.name.name.clone(),
                            Def {
                                file,
                                span: t.name.span,
                            },
                        );
                    }
                }
            }
        }
    }
    g
}

fn check_module_header(
    file: FileId,
    parsed: &Parsed,
    diags: &mut Vec<Diagnostic>,
    g: &mut Globals,
) {
    let mut seen: Option<&ast::ModuleDecl> = None;
    for (i, item) in parsed.ast.items.iter().enumerate() {
        if let Item::Module(m) = item {
            if let Some(first) = seen {
                diags.push(
                    Diagnostic::new(
                        Code::E0001,
                        format!(
                            "second `module` declaration in one file (`{}`)",
                            m.name.name
                        ),
                    )
                    .at(file, m.span, "a file declares one module")
                    .with_secondary(
                        file,
                        first.span,
                        "the module is declared here",
                    ),
                );
            } else {
                if i > 0 {
                    diags.push(
                        Diagnostic::new(Code::E0001, "`module` must be the first item of the file")
                            .at(file, m.span, "move this to the top of the file"),
                    );
                }
                seen = Some(m);
                g.modules.insert(file, m.name.name.clone());
            }
        }
    }
    // A broken first item may be the module line itself; do not report it twice.
    let module_broken = parsed.broken.iter().any(|b| b.kind == "module");
    if seen.is_none() && !module_broken {
        if let Some(first) = parsed.ast.items.first() {
            let s = first.span();
            diags.push(
                Diagnostic::new(Code::E0001, "file does not start with `module NAME`")
                    .at(
                        file,
                        Span::new(s.start, s.start),
                        "expected `module` before this item",
                    )
                    .with_help("start the file with a line like `module vehicle_interaction`"),
            );
        }
    }
}

fn duplicate(what: &str, name: &ast::Ident, prev: Def, file: FileId) -> Diagnostic {
    Diagnostic::new(
        Code::E0701,
        format!("{what} `{}` is defined more than once", name.name),
    )
    .at(
        file,
        name.span,
        format!("second definition of `{}`", name.name),
    )
    .with_secondary(prev.file, prev.span, "first defined here")
    .with_help(format!(
        "every {what} needs a unique name across the rule base; rename one of them"
    ))
}
