//! `ApproachInput` → `checks::check_closest_approach`: see fuzz/README.md for the invariants.
#![no_main]

libfuzzer_sys::fuzz_target!(
    |input: checks::ApproachInput| checks::check_closest_approach(&input.case())
);
