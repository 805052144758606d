//! drkl-lsp
