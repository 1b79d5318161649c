//! The sidecar's counts of work left out: visibility where nothing can occlude, phase
//! evaluations in an isotropic medium.

mod support_render;

use std::sync::atomic::AtomicBool;

use photon_verify::integrator::Estimator;
use photon_verify::render::{Budget, RenderOptions, Summary, render};
use support_render::{scene, settings};

fn summary(name: &str, estimator: Estimator) -> Summary {
    let options = RenderOptions {
        budget: Budget::Passes(1),
        max_primitives: photon_verify::render::DEFAULT_MAX_PRIMITIVES,
        quiet: true,
    };
    let s = settings(estimator, 300, 0.05, (1, u32::MAX), 801);
    render(&scene(name, 16), &s, &options, &AtomicBool::new(false))
        .unwrap_or_else(|e| panic!("{name}: {e}"))
        .summary
}

/// `infinite-point` has no geometry, so no plane or volume sample can be occluded
/// (route: the scene file): every plane and volume is marked visibility-free, no
/// shadow ray is traced and every visibility query is counted as skipped.
/// `cornell-fog`'s walls can occlude, so it traces shadow rays.
#[test]
fn no_shadow_ray_where_nothing_can_occlude() {
    for estimator in [Estimator::Qb1d, Estimator::Vb] {
        let free = summary("infinite-point", estimator);
        let t = &free.totals;
        assert!(t.trace.planes_and_volumes > 0, "{estimator:?}: no planes");
        assert_eq!(
            t.trace.visibility_free, t.trace.planes_and_volumes,
            "{estimator:?}"
        );
        assert_eq!(t.shadow_rays, 0, "{estimator:?}");
        assert!(t.shadow_rays_skipped > 0, "{estimator:?}: no query counted");
        let walled = summary("cornell-fog", estimator);
        assert!(
            walled.totals.shadow_rays > 0,
            "{estimator:?}: walls, no shadow ray"
        );
    }
}

/// An isotropic medium forms every contribution with the constant phase, so all of
/// them count as skipped phase evaluations; `cornell-fog-hg` (g = 0.9) skips none. (The
/// first is the count's definition: this guards what reaches the sidecar, and that
/// the contributions are some but not all of the evaluations, since some camera
/// segments miss the planes' slabs or are occluded.)
#[test]
fn phase_evaluations_are_skipped_only_in_isotropic_media() {
    let iso = summary("cornell-fog", Estimator::Qb1d);
    let t = &iso.totals;
    assert!(
        0 < t.contributions && t.contributions <= t.evaluations,
        "{t:?}"
    );
    assert_eq!(iso.phase_evaluations_skipped, t.contributions);
    let hg = summary("cornell-fog-hg", Estimator::Qb1d);
    assert!(hg.totals.contributions > 0);
    assert_eq!(hg.phase_evaluations_skipped, 0);
}
