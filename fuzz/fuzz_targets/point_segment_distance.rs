//! `PointDistInput` → `checks::check_point_segment_distance`: see fuzz/README.md for the invariants.
#![no_main]

libfuzzer_sys::fuzz_target!(
    |input: checks::PointDistInput| checks::check_point_segment_distance(&input.case())
);
