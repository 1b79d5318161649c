//! A `no_std` probe: links photon-kernels with default features off into a crate that
//! defines its own `#[panic_handler]`. If anything in the dependency tree pulled in
//! `std`, its `panic_impl` lang item would clash with this one (E0152) and the build
//! would fail. Building it is the test; `.ci/run` does.
#![no_std]

use core::panic::PanicInfo;

use photon_kernels::control_variate::control_variate;
use photon_kernels::geometry::Chord;
use photon_kernels::transmittance::chord_integral;

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    loop {}
}

/// Calls into the kernels so that they are compiled and linked, not only parsed.
#[unsafe(no_mangle)]
pub extern "C" fn probe(sigma_t: f64, s0: f64, s1: f64) -> f64 {
    let chord = Chord { s_minus: s0, s_plus: s1 };
    let cv = control_variate(sigma_t, chord, &[0.5], |s| s < 1.0).map_or(-1.0, |e| e.value);
    chord_integral(sigma_t, s0, s1).unwrap_or(-1.0) + cv
}
