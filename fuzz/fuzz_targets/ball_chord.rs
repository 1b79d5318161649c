//! `BallInput` → `checks::check_ball_chord`: see fuzz/README.md for the invariants.
#![no_main]

libfuzzer_sys::fuzz_target!(|input: checks::BallInput| checks::check_ball_chord(&input.case()));
