//! `PlaneEstInput` → `checks::check_qb0d`: see fuzz/README.md for the invariants.
#![no_main]

libfuzzer_sys::fuzz_target!(|input: checks::PlaneEstInput| checks::check_qb0d(&input.case()));
