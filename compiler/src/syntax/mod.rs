//! Stage 1: text → AST (`ast`), by a pest grammar (`grammar.pest`) applied item by item.

pub mod ast;
pub mod keywords;
pub mod lexical;
pub mod parser;

pub use keywords::{is_identifier, KEYWORDS};
pub use parser::{parse, BrokenItem, Parsed};
