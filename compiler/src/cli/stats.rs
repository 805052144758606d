//! `drklc stats [PATH] [--format json]`: the paper's Table IV for the rule base as its rules
//! are written (`drkl_swrl::stats` counts them on their SWRL form, skipping what the lowering
//! marks as added for the engines).

use super::common::{print_diagnostics, usage_error, write_stdout, ProjectArgs};
use super::{EXIT_ERRORS, EXIT_OK};
use drkl_swrl::stats::{render_table, rule_base_stats};
use std::process::ExitCode;

/// What the table counts, for `--help`.
const DEFINITION: &str = "\
Table IV describes the rules as written. Per risk rule, vars are its distinct variables
(entities, frames, states and values) and atoms its antecedent atoms, except has_state,
at_frame and frame-class atoms (the lowering of `x @ f`) and the `divisor != 0` guard the
compiler puts before a division. A `min` or `max` is one built-in atom with no variables of
its own: the SWRL backend's exact encoding of it, ten swrlb atoms over nine helper variables,
is not counted (docs/owl-backend.md).";

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Format {
    /// A table like the paper's.
    #[default]
    Text,
    /// `{"total_rules", "risk_rules", "risk_types", "categories": [...]}`.
    Json,
}

#[derive(Debug, clap::Args)]
#[command(after_long_help = DEFINITION)]
pub struct Args {
    #[command(flatten)]
    pub project: ProjectArgs,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

pub fn run(args: Args) -> ExitCode {
    let out = match args.project.check() {
        Ok(o) => o,
        Err(code) => return code,
    };
    let Some(rb) = out.rule_base.as_ref().filter(|_| !out.has_errors()) else {
        if let Err(code) = print_diagnostics(&out, args.project.message_format) {
            return code;
        }
        say!("error: no statistics: the rule base has errors (see `drklc check`)");
        return ExitCode::from(EXIT_ERRORS);
    };
    let compiled = match drkl_swrl::compile(&out.vocabulary, rb) {
        Ok(c) => c,
        Err(e) => return usage_error(&format!("cannot express {e} in SWRL")),
    };
    let stats = rule_base_stats(&out.vocabulary, &compiled.rules);
    let text = match args.format {
        Format::Json => match serde_json::to_string(&stats) {
            Ok(json) => json + "\n",
            Err(e) => return usage_error(&format!("cannot write the statistics as JSON: {e}")),
        },
        Format::Text => render_table(&out.vocabulary, &compiled.rules, &stats),
    };
    match write_stdout(&text) {
        Ok(()) => ExitCode::from(EXIT_OK),
        Err(code) => code,
    }
}
