fn main() {
    std::process::exit(granconv::cli::main());
}
