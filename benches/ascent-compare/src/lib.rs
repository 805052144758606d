//! The DRKL rule base as an Ascent program (`--features ascent`), for the side-by-side
//! benchmark `benches/compare.rs`. Relations `p0, p1, …` follow the rule base's predicates and
//! hold the closure's raw encoding (see drkl_ir::closure), so both engines read the same rows.

#[cfg(feature = "ascent")]
#[allow(non_snake_case, unused, clippy::all)]
pub mod program {
    include!(concat!(env!("OUT_DIR"), "/ascent_program.rs"));
}
