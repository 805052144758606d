//! Stage 1: text → AST (`ast`), by a pest grammar (`grammar.pest`) applied item by item.

pub mod ast;
pub mod lexical;
pub mod parser;

pub use parser::{parse, BrokenItem, Parsed};
