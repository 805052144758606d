//! The DRKL language server, built on the compiler library (never a second parser).
//!
//! One ordered message loop on `lsp-server` (rust-analyzer's synchronous library): the loop
//! drains every message already waiting before it handles the next one (a forwarding thread
//! queues them as they arrive, since lsp-server's reader hands them over one at a time), so
//! that
//! - a `$/cancelRequest` for a queued request answers it with `RequestCancelled` unhandled;
//! - a request about a document with a later change in the queue answers `ContentModified`
//!   (its positions refer to text that no longer exists);
//! - a burst of changes is analysed once, after the last of them.

pub mod features;
pub mod index;
pub mod line_index;
pub mod server;
pub mod world;

pub use server::{run, server_capabilities};
