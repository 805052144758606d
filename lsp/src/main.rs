//! `drkl-lsp`: the DRKL language server over stdio.

fn main() {
    if std::env::args().any(|a| a == "--help" || a == "-h") {
        println!(
            "drkl-lsp — the DRKL language server\n\n\
             Usage: drkl-lsp [--help] [--version]\n\n\
             Speaks the Language Server Protocol over stdin/stdout. The project is found from the\n\
             client's root folder (a drkl.toml there or above an opened file), and loaded afresh\n\
             when that drkl.toml changes (on disk, or edited or saved in the client). Features:\n\
             diagnostics (as `drklc check`), quick fixes (the diagnostic's `did you mean`, the\n\
             unit that fits a bare number, a spaced `name (`, a state term for an entity, a\n\
             `///` line for W0103), hover (terms, rules, constants, variables, test individuals;\n\
             a term's name in an .ofn file too), go to definition, find references (`describe`\n\
             placeholders and the ontology declaration included), document highlights (writes:\n\
             declarations, definitions, rule-head conclusions), rename with prepareRename\n\
             (variables with their placeholders, constants, rules, ontology terms in every rule\n\
             file and in the .ofn files; refused with a message for an invalid, miscased, taken\n\
             or built-in name, or while a rule file has a syntax error; the edit also brings\n\
             descriptions/ and a renamed term's join-statistics key in step, so `drklc check`\n\
             stays clean), completion (placeholders inside `describe`), document symbols,\n\
             workspace symbols (rules, constants, terms; case-insensitive substring or\n\
             subsequence), formatting (as `drklc fmt`, line ends kept), semantic tokens,\n\
             cancellation; the rule base's tests (as `drklc test`, in the background: at the\n\
             start, on each save or change on disk, and on the `drkl.runTests` command), each\n\
             failure an error at its `expect` with where the rule stops matching, each test's\n\
             result a code lens (initializationOptions {{\"runTests\": \"onCommand\"}} keeps runs\n\
             to the command). A request whose `method` is not a string is answered InvalidRequest;\n\
             a refused rename, RequestFailed with the reason.\n\n\
             Exit status: 0 when the session ends (`shutdown` then `exit`, or the client closes\n\
             the stream); 1 for `exit` before `shutdown`, or an I/O or protocol error (printed on\n\
             stderr)."
        );
        return;
    }
    if std::env::args().any(|a| a == "--version" || a == "-V") {
        println!("drkl-lsp {}", env!("CARGO_PKG_VERSION"));
        return;
    }
    let (connection, io_threads) = drkl_lsp::transport::stdio();
    let result = drkl_lsp::run(connection);
    // The reader thread stops at the first message that is not a JSON-RPC message at all
    // (src/transport.rs), which the loop sees as the client hanging up: its error is the
    // real cause, so it comes first. (A request with a bad `method` is answered instead.)
    if let Err(e) = io_threads.join() {
        eprintln!("drkl-lsp: protocol error on stdin: {e}");
        std::process::exit(1);
    }
    if let Err(e) = result {
        eprintln!("drkl-lsp: {e}");
        std::process::exit(1);
    }
}
