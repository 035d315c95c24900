//! AFL++ entry point (coverage-guided, stable Rust through cargo-afl): the target named by
//! the environment variable `DELMESH_FUZZ_TARGET`. Built by `cargo afl build --release
//! --features afl`; scripts/fuzz.sh runs it under `cargo afl fuzz`.
fn main() {
    let name = std::env::var("DELMESH_FUZZ_TARGET").unwrap_or_default();
    let target = delmesh_fuzz::target(&name).unwrap_or_else(|| {
        eprintln!("DELMESH_FUZZ_TARGET must name a target, got '{name}'");
        std::process::exit(2)
    });
    afl::fuzz!(|data: &[u8]| {
        target(data);
    });
}
