//! `PlaneInput` → `checks::check_parallelogram_hit`: see fuzz/README.md for the invariants.
#![no_main]

libfuzzer_sys::fuzz_target!(|input: checks::PlaneInput| checks::check_parallelogram_hit(
    &input.case()
));
