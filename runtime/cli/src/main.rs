/// mimalloc rather than the system allocator: the per-scene path allocates and frees thousands
/// of small buffers a scene, and glibc returns large freed arrays to the kernel between scenes
/// and faults them in again (docs/runtime.md; the figures are in BENCHMARKS.md, session 9).
#[cfg(feature = "mimalloc")]
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() {
    let args: Vec<std::ffi::OsString> = std::env::args_os().collect();
    let thread = std::thread::Builder::new()
        .name("drkl".into())
        .stack_size(drkl::STACK);
    let code = match thread.spawn({
        let args = args.clone();
        move || drkl::main_with(args)
    }) {
        // A panic has printed its message already; 101 is the status Rust gives it.
        Ok(handle) => handle.join().unwrap_or(101),
        // No room for the big stack (a tight `ulimit -v`): run on this thread.
        Err(_) => drkl::main_with(args),
    };
    std::process::exit(code);
}
