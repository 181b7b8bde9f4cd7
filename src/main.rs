fn main() {
    std::process::exit(analog::cli_main());
}
