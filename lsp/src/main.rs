//! `drkl-lsp`: the DRKL language server over stdio.

fn main() {
    if std::env::args().any(|a| a == "--help" || a == "-h") {
        println!(
            "drkl-lsp — the DRKL language server\n\n\
             Usage: drkl-lsp [--help] [--version]\n\n\
             Speaks the Language Server Protocol over stdin/stdout. The project is found from the\n\
             client's root folder (a drkl.toml there or above an opened file). Features:\n\
             diagnostics (as `drklc check`), hover, go to definition, find references, completion,\n\
             document symbols, formatting (as `drklc fmt`), semantic tokens, cancellation.\n\n\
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
    let (connection, io_threads) = lsp_server::Connection::stdio();
    let result = drkl_lsp::run(connection);
    // The reader thread stops at the first malformed message (lsp-server cannot find the
    // next one after a framing error), which the loop sees as the client hanging up: its
    // error is the real cause, so it comes first.
    if let Err(e) = io_threads.join() {
        eprintln!("drkl-lsp: protocol error on stdin: {e}");
        std::process::exit(1);
    }
    if let Err(e) = result {
        eprintln!("drkl-lsp: {e}");
        std::process::exit(1);
    }
}
