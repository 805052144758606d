/// mimalloc rather than the system allocator: the per-scene path allocates and frees thousands
/// of small buffers a scene, and glibc returns large freed arrays to the kernel between scenes
/// and faults them in again (docs/runtime.md; the figures are in BENCHMARKS.md, session 9).
#[cfg(feature = "mimalloc")]
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() {
    std::process::exit(drkl::main_with(std::env::args_os()));
}
