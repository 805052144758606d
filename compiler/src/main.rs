fn main() -> std::process::ExitCode {
    drklc::cli::main()
}
