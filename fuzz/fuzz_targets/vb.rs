//! `VolumeEstInput` → `checks::check_vb`: see fuzz/README.md for the invariants.
#![no_main]

libfuzzer_sys::fuzz_target!(|input: checks::VolumeEstInput| checks::check_vb(&input.case()));
