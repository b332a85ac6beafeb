//! The `snn` command line.

fn main() {
    std::process::exit(snn::cli::main());
}
