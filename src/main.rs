//! The `drumdrive` command: a thin front end over the library (see `drumdrive::cli`).

fn main() -> std::process::ExitCode {
    drumdrive::cli::main()
}
