//! The fuzz corpora (`fuzz/corpus/TARGET/`: the seeds and what `cargo fuzz` found worth keeping)
//! replayed through the same entries the fuzz targets call, on every run: a parser that starts
//! panicking on any input the fuzzer once reached fails here, without nightly or cargo-fuzz.

use super::helpers::root;

#[test]
fn every_fuzz_corpus_replays_without_a_panic() {
    let targets = sightline_tools::fuzz_entry::TARGETS;
    // Every target has its fuzz_targets file and a corpus; every fuzz_targets file is a target.
    let dir = root().join("fuzz/fuzz_targets");
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .expect("fuzz/fuzz_targets")
        .map(|e| e.expect("entry").path().file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    files.sort();
    let mut names: Vec<String> = targets.iter().map(ToString::to_string).collect();
    names.sort();
    assert_eq!(files, names, "fuzz/fuzz_targets/ and fuzz_entry::TARGETS disagree");
    let mut failures = Vec::new();
    let mut replayed = 0;
    for t in targets {
        let corpus = root().join("fuzz/corpus").join(t);
        let inputs: Vec<_> = std::fs::read_dir(&corpus)
            .unwrap_or_else(|e| panic!("{}: {e}", corpus.display()))
            .map(|e| e.expect("entry").path())
            .collect();
        assert!(!inputs.is_empty(), "{}: an empty corpus tests nothing", corpus.display());
        for p in inputs {
            let data = std::fs::read(&p).unwrap();
            if std::panic::catch_unwind(|| sightline_tools::fuzz_entry::run(t, &data)).is_err() {
                failures.push(p.display().to_string());
            }
            replayed += 1;
        }
    }
    eprintln!("replayed {replayed} corpus inputs over {} targets", targets.len());
    assert!(failures.is_empty(), "these corpus inputs panic: {failures:?}");
}
