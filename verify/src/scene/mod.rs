//! Scenes: the runtime representation (camera, triangles with diffuse materials,
//! lights, one homogeneous medium), loading from TOML with errors that name file, line
//! and field, and the built-in scenes.

pub mod bvh;
pub mod file;
mod mesh;

use std::path::Path;

use glam::DVec3;
use photon_kernels::phase::HenyeyGreenstein;

pub use bvh::{Hit, TriangleBvh};
pub use file::{SceneError, SceneFile};

/// The built-in scenes, by name, as TOML text (so `export` writes exactly what is used).
pub const BUILTIN: &[(&str, &str, &str)] = &[
    (
        "cornell-fog",
        "the default: a Cornell box with an area light, filled with isotropic fog",
        include_str!("../../scenes/cornell-fog.toml"),
    ),
    (
        "cornell-fog-hg",
        "the same with Henyey–Greenstein g = 0.9 (supplement Fig. 2)",
        include_str!("../../scenes/cornell-fog-hg.toml"),
    ),
    (
        "searchlight",
        "a narrow spot light in fog above a floor",
        include_str!("../../scenes/searchlight.toml"),
    ),
    (
        "blinds",
        "light through slats: many occluded photon-plane samples",
        include_str!("../../scenes/blinds.toml"),
    ),
    (
        "infinite-point",
        "a point light in an infinite medium (closed-form single scattering)",
        include_str!("../../scenes/infinite-point.toml"),
    ),
];

/// The default scene's name.
pub const DEFAULT_SCENE: &str = "cornell-fog";

/// The TOML text of a built-in scene.
pub fn builtin_text(name: &str) -> Option<&'static str> {
    BUILTIN
        .iter()
        .find(|(n, _, _)| *n == name)
        .map(|(_, _, t)| *t)
}

/// A pinhole camera.
#[derive(Clone, Copy, Debug)]
pub struct Camera {
    /// The eye.
    pub position: DVec3,
    /// Unit view direction.
    pub forward: DVec3,
    /// Right, scaled by `tan(fov/2) · aspect`.
    pub right: DVec3,
    /// Up, scaled by `tan(fov/2)`.
    pub up: DVec3,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
}

impl Camera {
    /// The unit direction through image point `(x, y)` in pixels, `(0, 0)` the top-left
    /// corner of the image.
    pub fn direction(&self, x: f64, y: f64) -> DVec3 {
        let u = 2.0 * x / self.width as f64 - 1.0;
        let v = 1.0 - 2.0 * y / self.height as f64;
        (self.forward + self.right * u + self.up * v).normalize()
    }
}

/// A diffuse material.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Reflectance per channel.
    pub albedo: DVec3,
    /// Emitted radiance per channel, from the front face.
    pub emission: DVec3,
    /// A medium boundary: not a surface, rays pass it (index-matched).
    pub boundary: bool,
}

/// A triangle `p0 + u e1 + v e2`, with its unit geometric normal `e1 × e2 / |e1 × e2|`.
#[derive(Clone, Copy, Debug)]
pub struct Triangle {
    /// First vertex.
    pub p0: DVec3,
    /// `p1 − p0`.
    pub e1: DVec3,
    /// `p2 − p0`.
    pub e2: DVec3,
    /// Unit geometric normal (the emitting side).
    pub normal: DVec3,
    /// Area.
    pub area: f64,
    /// Index into [`Scene::materials`].
    pub material: u32,
}

/// A homogeneous medium, possibly chromatic.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Medium {
    /// Scattering coefficient per channel.
    pub sigma_s: DVec3,
    /// Absorption coefficient per channel.
    pub sigma_a: DVec3,
    /// Henyey–Greenstein `g` (0: isotropic).
    pub g: f64,
    /// Whether a closed boundary mesh bounds it (else it fills space).
    pub bounded: bool,
}

impl Medium {
    /// `σ_t` per channel.
    pub fn sigma_t(&self) -> DVec3 {
        self.sigma_s + self.sigma_a
    }

    /// Whether every channel has the same coefficients (one kernel call serves all).
    pub fn is_grey(&self) -> bool {
        is_grey(self.sigma_s.to_array(), self.sigma_a.to_array())
    }

    /// The phase function, `None` for isotropic.
    pub fn hg(&self) -> Option<HenyeyGreenstein> {
        if self.g == 0.0 {
            None
        } else {
            HenyeyGreenstein::new(self.g)
        }
    }
}

/// Whether coefficients `σ_s`, `σ_a` are the same in every channel.
pub fn is_grey(sigma_s: [f64; 3], sigma_a: [f64; 3]) -> bool {
    sigma_s.iter().all(|&x| x == sigma_s[0]) && sigma_a.iter().all(|&x| x == sigma_a[0])
}

/// `v`'s channel `c` times `scale`, the other channels 0: what a path that carries one
/// colour channel of a chromatic medium contributes.
pub fn only_channel(v: DVec3, c: usize, scale: f64) -> DVec3 {
    let mut out = DVec3::ZERO;
    out[c] = v[c] * scale;
    out
}

/// A light source.
#[derive(Clone, Copy, Debug)]
pub enum Light {
    /// Isotropic point light of radiant intensity `intensity` (W/sr per channel).
    Point {
        /// Where.
        position: DVec3,
        /// Intensity.
        intensity: DVec3,
    },
    /// A spot light: `intensity` inside the cone `w · axis ≥ cos_cone`.
    Spot {
        /// Where.
        position: DVec3,
        /// Unit axis.
        axis: DVec3,
        /// Cosine of the cone's half-angle.
        cos_cone: f64,
        /// Intensity inside the cone.
        intensity: DVec3,
    },
    /// An emissive triangle.
    Area {
        /// Index into [`Scene::triangles`].
        triangle: u32,
    },
}

/// A loaded scene, ready to trace.
pub struct Scene {
    /// For reports.
    pub name: String,
    /// The camera.
    pub camera: Camera,
    /// The medium, if any.
    pub medium: Option<Medium>,
    /// All triangles (surfaces, emitters and medium boundaries).
    pub triangles: Vec<Triangle>,
    /// Materials, indexed by [`Triangle::material`].
    pub materials: Vec<Material>,
    /// Lights, with their emitted power for sampling.
    pub lights: Vec<Light>,
    /// Cumulative emitted power of `lights` (scalar: the channel mean), for sampling.
    pub light_cdf: Vec<f64>,
    /// The closest-hit and any-hit accelerator over `triangles`.
    pub bvh: TriangleBvh,
    /// Camera rays see the medium only up to this distance (a probe's `--max-dist`).
    pub clip_distance: Option<f64>,
}

impl Scene {
    /// Loads a built-in scene by name, or else a TOML file by path.
    pub fn load(name_or_path: &str) -> Result<Scene, SceneError> {
        if let Some(text) = builtin_text(name_or_path) {
            return Self::from_text(text, &format!("builtin:{name_or_path}"), None);
        }
        let path = Path::new(name_or_path);
        let text = std::fs::read_to_string(path).map_err(|e| SceneError {
            file: name_or_path.to_string(),
            position: None,
            field: None,
            message: if path.extension().is_none() && !path.exists() {
                let names: Vec<_> = BUILTIN.iter().map(|(n, _, _)| *n).collect();
                format!(
                    "no such scene file, nor a built-in scene (built-ins: {})",
                    names.join(", ")
                )
            } else {
                format!("cannot read: {e}")
            },
        })?;
        Self::from_text(&text, name_or_path, Some(path))
    }

    /// Builds a scene from TOML text; `file` names it in errors and `path` (if any)
    /// anchors relative mesh paths.
    pub fn from_text(text: &str, file: &str, path: Option<&Path>) -> Result<Scene, SceneError> {
        let parsed = file::parse(text, file)?;
        mesh::build(&parsed, text, file, path).map_err(|e| file::place(e, text))
    }

    /// Changes the image size, keeping the vertical field of view.
    pub fn set_resolution(&mut self, width: u32, height: u32) {
        let c = &mut self.camera;
        c.right = c.right.normalize() * (c.up.length() * width as f64 / height as f64);
        c.width = width;
        c.height = height;
    }

    /// Total emitted power (channel mean), the normalisation of light sampling.
    pub fn total_power(&self) -> f64 {
        self.light_cdf.last().copied().unwrap_or(0.0)
    }

    /// Emitted power of light `i` per channel.
    pub fn light_power(&self, light: &Light) -> DVec3 {
        use std::f64::consts::PI;
        match *light {
            Light::Point { intensity, .. } => intensity * (4.0 * PI),
            Light::Spot {
                cos_cone,
                intensity,
                ..
            } => intensity * (2.0 * PI * (1.0 - cos_cone)),
            Light::Area { triangle } => {
                let t = &self.triangles[triangle as usize];
                self.materials[t.material as usize].emission * (PI * t.area)
            }
        }
    }

    /// The scalar power lights are picked by (the channel mean of
    /// [`light_power`](Self::light_power)): what [`light_cdf`](Self::light_cdf)
    /// accumulates.
    pub fn sampling_power(&self, light: &Light) -> f64 {
        let p = self.light_power(light);
        (p.x + p.y + p.z) / 3.0
    }

    /// Whether the point lies in the medium: always for an unbounded medium; by the
    /// parity of boundary crossings along a fixed ray for a bounded one.
    pub fn in_medium(&self, p: DVec3) -> bool {
        match self.medium {
            None => false,
            Some(m) if !m.bounded => true,
            Some(_) => {
                // An irrational-looking direction avoids edges and vertices of
                // axis-aligned meshes.
                let dir = DVec3::new(0.5773502691896258, 0.6123724356957946, 0.5400617248673217)
                    .normalize();
                let mut crossings = 0;
                self.bvh
                    .for_each_hit(&self.triangles, p, dir, f64::INFINITY, |tri| {
                        if self.materials[self.triangles[tri as usize].material as usize].boundary {
                            crossings += 1;
                        }
                    });
                crossings % 2 == 1
            }
        }
    }

    /// The axis-aligned bounds of all triangles and lights, for photon-map and
    /// infinite-medium limits. `None` for an empty scene with no point lights.
    pub fn bounds(&self) -> Option<(DVec3, DVec3)> {
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        for t in &self.triangles {
            for p in [t.p0, t.p0 + t.e1, t.p0 + t.e2] {
                lo = lo.min(p);
                hi = hi.max(p);
            }
        }
        for l in &self.lights {
            if let Light::Point { position, .. } | Light::Spot { position, .. } = *l {
                lo = lo.min(position);
                hi = hi.max(position);
            }
        }
        lo.is_finite().then_some((lo, hi))
    }
}
