fn main() {
    std::process::exit(drkl::main_with(std::env::args_os()));
}
