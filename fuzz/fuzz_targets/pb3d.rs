//! `Pb3dInput` → `checks::check_pb3d`: see fuzz/README.md for the invariants.
#![no_main]

libfuzzer_sys::fuzz_target!(|input: checks::Pb3dInput| checks::check_pb3d(&input.case()));
