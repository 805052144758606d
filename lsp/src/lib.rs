//! The DRKL language server, built on the compiler library (never a second parser).
//!
//! One ordered message loop on `lsp-server` (rust-analyzer's synchronous library), over our
//! own stdio transport ([`transport`], which answers a request with a non-string `method`
//! rather than passing it on as a response): the loop drains every message already waiting
//! before it handles the next one (a forwarding thread queues them as they arrive, since a
//! connection's reader may hand them over one at a time), so that
//! - a `$/cancelRequest` for a queued request answers it with `RequestCancelled` unhandled;
//! - a request about a document with a later change in the queue answers `ContentModified`
//!   (its positions refer to text that no longer exists);
//! - a burst of changes is analysed once, after the last of them.
//!
//! The rule base's tests run on a thread of their own ([`test_runs`]): the loop waits on the
//! client's messages and on finished runs together, and places a run's failures only in files
//! still at the revision it read.
//!
//! A change to the project's `drkl.toml` (watched on disk, or edited, saved or closed in the
//! client) loads the project afresh; the client's open documents keep their texts.

pub mod actions;
pub mod features;
pub mod index;
pub mod line_index;
pub mod ofn;
pub mod rename;
pub mod server;
pub mod test_runs;
pub mod transport;
pub mod world;

pub use server::{run, server_capabilities};
