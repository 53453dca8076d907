#![no_main]
// The wad parser (tools/fuzz_entry.rs holds the entry the suite replays too).
libfuzzer_sys::fuzz_target!(|data: &[u8]| sightline_tools::fuzz_entry::run("wad", data));
