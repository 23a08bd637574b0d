//! The `wingfarm` command line: see `wingfarm --help` and README § "Command line".

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
