//! `drkl-lsp`: the DRKL language server over stdio.

fn main() {
    if std::env::args().any(|a| a == "--help" || a == "-h") {
        println!(
            "drkl-lsp — the DRKL language server\n\n\
             Usage: drkl-lsp [--help] [--version]\n\n\
             Speaks the Language Server Protocol over stdin/stdout. The project is found from the\n\
             client's root folder (a drkl.toml there or above an opened file), and loaded afresh\n\
             when that drkl.toml changes (on disk, or edited or saved in the client). Features:\n\
             diagnostics (as `drklc check`), hover (terms, rules, constants, variables, test\n\
             individuals), go to definition, find references (`describe` placeholders and the\n\
             ontology declaration included), completion (placeholders inside `describe`),\n\
             document symbols, formatting (as `drklc fmt`, line ends kept), semantic tokens,\n\
             cancellation. A request whose `method` is not a string is answered InvalidRequest.\n\n\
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
