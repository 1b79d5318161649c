//! `Bb1dInput` → `checks::check_bb1d`: see fuzz/README.md for the invariants.
#![no_main]

libfuzzer_sys::fuzz_target!(|input: checks::Bb1dInput| checks::check_bb1d(&input.case()));
