//! `PlaneEstInput` → `checks::check_qb1d`: see fuzz/README.md for the invariants.
#![no_main]

libfuzzer_sys::fuzz_target!(|input: checks::PlaneEstInput| checks::check_qb1d(&input.case()));
