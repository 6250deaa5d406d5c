//! The command line's grammar and number parsing on arbitrary arguments.
#![no_main]
use clap::Parser;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    // Arguments separated by NUL; the first few bytes also feed the number parser directly.
    let args: Vec<&str> = std::iter::once("flexjoint").chain(text.split('\0')).collect();
    let _ = flexjoint_cli::args::Cli::try_parse_from(&args);
    for n in 0..4 {
        let _ = flexjoint_cli::numbers::list("--q", &text, n);
    }
    let _ = flexjoint_codegen::scaffold::Support::parse(&text);
});
