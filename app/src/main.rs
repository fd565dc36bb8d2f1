//! The `physdiff` binary: everything is in the library ([`physdiff_app::main`]).

fn main() -> std::process::ExitCode {
    physdiff_app::main()
}
