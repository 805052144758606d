//! One rule base (examples/starter by default, see build.rs) as an Ascent program and as a
//! generated DRKL reasoner (`--features ascent`), for the side-by-side benchmark
//! `benches/compare.rs`. Ascent's relations `p0, p1, …` follow the rule base's predicates and
//! hold the closure's raw encoding (see drkl_ir::closure), so both engines read the same rows.

#[cfg(feature = "ascent")]
#[allow(non_snake_case, unused, clippy::all)]
pub mod program {
    include!(concat!(env!("OUT_DIR"), "/ascent_program.rs"));
}

#[cfg(feature = "ascent")]
#[allow(non_snake_case, unused, clippy::all)]
pub mod native {
    include!(concat!(env!("OUT_DIR"), "/native.rs"));
}
