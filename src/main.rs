fn main() {
    std::process::exit(analog::cli::main());
}
