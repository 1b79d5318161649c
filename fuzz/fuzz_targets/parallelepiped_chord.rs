//! `BoxInput` → `checks::check_parallelepiped_chord`: see fuzz/README.md for the invariants.
#![no_main]

libfuzzer_sys::fuzz_target!(
    |input: checks::BoxInput| checks::check_parallelepiped_chord(&input.case())
);
