//! The `isopile` binary: see `isopile --help`.

mod cli;

fn main() {
    std::process::exit(cli::run());
}
