//! `CylinderInput` → `checks::check_cylinder_chord`: see fuzz/README.md for the invariants.
#![no_main]

libfuzzer_sys::fuzz_target!(|input: checks::CylinderInput| checks::check_cylinder_chord(
    &input.case()
));
