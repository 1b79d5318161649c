//! From a parsed scene file to triangles, materials and lights, with every check that
//! needs a reason: non-physical media, bad shapes, missing meshes.

use std::path::Path;

use glam::DVec3;

use super::file::{GeometryFile, LightFile, SceneFile, field_error, resolve};
use super::{Camera, Light, Material, Medium, Scene, SceneError, Triangle, TriangleBvh};

fn v3(a: [f64; 3]) -> DVec3 {
    DVec3::from_array(a)
}

pub(super) fn build(
    parsed: &SceneFile,
    text: &str,
    file: &str,
    path: Option<&Path>,
) -> Result<Scene, SceneError> {
    let plain = |field: &str, message: String| SceneError {
        file: file.to_string(),
        position: None,
        field: Some(field.to_string()),
        message,
    };

    // Camera.
    let cam = &parsed.camera;
    let fov = *cam.fov.get_ref();
    if !(fov > 0.0 && fov < 180.0) {
        return Err(field_error(
            text,
            file,
            "camera.fov",
            &cam.fov,
            format!("must be in (0, 180) degrees, got {fov}"),
        ));
    }
    let [width, height] = *cam.resolution.get_ref();
    if width == 0 || height == 0 || width > 16384 || height > 16384 {
        return Err(field_error(
            text,
            file,
            "camera.resolution",
            &cam.resolution,
            format!("each side must be in 1..=16384, got {width}×{height}"),
        ));
    }
    let position = v3(cam.position);
    let forward = (v3(cam.look_at) - position)
        .try_normalize()
        .ok_or_else(|| plain("camera.look_at", "must differ from camera.position".into()))?;
    let right = forward.cross(v3(cam.up)).try_normalize().ok_or_else(|| {
        plain(
            "camera.up",
            "must not be parallel to the view direction".into(),
        )
    })?;
    let up = right.cross(forward);
    let tan = (fov.to_radians() * 0.5).tan();
    let camera = Camera {
        position,
        forward,
        right: right * (tan * width as f64 / height as f64),
        up: up * tan,
        width,
        height,
    };

    // Medium.
    let medium = match &parsed.medium {
        None => None,
        Some(m) => {
            let check = |name: &str, s: &toml::Spanned<super::file::Spectrum>| {
                let c = s.get_ref().rgb();
                if c.iter().all(|x| x.is_finite() && *x >= 0.0) {
                    Ok(v3(c))
                } else {
                    Err(field_error(
                        text,
                        file,
                        name,
                        s,
                        format!("non-physical: coefficients must be finite and ≥ 0, got {c:?}"),
                    ))
                }
            };
            let sigma_s = check("medium.sigma_s", &m.sigma_s)?;
            let sigma_a = check("medium.sigma_a", &m.sigma_a)?;
            let g = match &m.g {
                None => 0.0,
                Some(g) => {
                    let v = *g.get_ref();
                    if !(v.abs() < 1.0) {
                        return Err(field_error(
                            text,
                            file,
                            "medium.g",
                            g,
                            format!("non-physical: Henyey–Greenstein needs |g| < 1, got {v}"),
                        ));
                    }
                    v
                }
            };
            Some(Medium {
                sigma_s,
                sigma_a,
                g,
                bounded: m.bounded_by.is_some(),
            })
        }
    };
    let boundary_name = parsed.medium.as_ref().and_then(|m| m.bounded_by.as_ref());

    // Shapes.
    let mut triangles = Vec::new();
    let mut materials = Vec::new();
    let mut lights = Vec::new();
    let mut found_boundary = false;
    for (i, shape) in parsed.shapes.iter().enumerate() {
        let label = shape.name.clone().unwrap_or_else(|| format!("shape[{i}]"));
        let field = |f: &str| format!("{label}.{f}");
        let is_boundary =
            boundary_name.is_some_and(|b| shape.name.as_deref() == Some(b.get_ref().as_str()));
        found_boundary |= is_boundary;
        let albedo = match &shape.albedo {
            None => DVec3::splat(if is_boundary { 0.0 } else { 0.5 }),
            Some(a) => {
                let c = *a.get_ref();
                if !c.iter().all(|x| (0.0..=1.0).contains(x)) {
                    return Err(field_error(
                        text,
                        file,
                        &field("albedo"),
                        a,
                        format!("each channel must be in [0, 1], got {c:?}"),
                    ));
                }
                v3(c)
            }
        };
        let emission = match &shape.emission {
            None => DVec3::ZERO,
            Some(e) => {
                let c = *e.get_ref();
                if !c.iter().all(|x| x.is_finite() && *x >= 0.0) {
                    return Err(field_error(
                        text,
                        file,
                        &field("emission"),
                        e,
                        format!("must be finite and ≥ 0, got {c:?}"),
                    ));
                }
                v3(c)
            }
        };
        let material = materials.len() as u32;
        materials.push(Material {
            albedo,
            emission,
            boundary: is_boundary,
        });
        let first = triangles.len();
        let corners = tessellate(&shape.geometry, file, &label, path)
            .map_err(|e| super::file::place_in(e, text, "shape", i))?;
        for [p0, p1, p2] in corners {
            let (e1, e2) = (p1 - p0, p2 - p0);
            let n = e1.cross(e2);
            let area = 0.5 * n.length();
            if !(area > 0.0 && area.is_finite()) {
                continue; // Degenerate triangles of a mesh carry no area: skip them.
            }
            triangles.push(Triangle {
                p0,
                e1,
                e2,
                normal: n / (2.0 * area),
                area,
                material,
            });
        }
        if triangles.len() == first {
            return Err(plain(
                &field("type"),
                "the shape has no area (degenerate geometry)".into(),
            ));
        }
        if emission != DVec3::ZERO && !is_boundary {
            lights.extend((first..triangles.len()).map(|t| Light::Area { triangle: t as u32 }));
        }
    }
    if let (Some(b), false) = (boundary_name, found_boundary) {
        return Err(field_error(
            text,
            file,
            "medium.bounded_by",
            b,
            format!("no shape is named `{}`", b.get_ref()),
        ));
    }

    for (i, spanned) in parsed.lights.iter().enumerate() {
        match spanned.get_ref() {
            LightFile::Point {
                position,
                intensity,
            } => {
                check_intensity(intensity, &format!("light[{i}].intensity"), &plain)?;
                lights.push(Light::Point {
                    position: v3(*position),
                    intensity: v3(*intensity),
                });
            }
            LightFile::Spot {
                position,
                direction,
                cone_angle,
                intensity,
            } => {
                check_intensity(intensity, &format!("light[{i}].intensity"), &plain)?;
                let angle = *cone_angle;
                if !(angle > 0.0 && angle <= 90.0) {
                    return Err(field_error(
                        text,
                        file,
                        &format!("light[{i}].cone_angle"),
                        spanned,
                        format!("must be in (0, 90] degrees, got {angle}"),
                    ));
                }
                let axis = v3(*direction).try_normalize().ok_or_else(|| {
                    plain(&format!("light[{i}].direction"), "must be non-zero".into())
                })?;
                lights.push(Light::Spot {
                    position: v3(*position),
                    axis,
                    cos_cone: angle.to_radians().cos(),
                    intensity: v3(*intensity),
                });
            }
        }
    }
    if lights.is_empty() {
        return Err(plain(
            "light",
            "the scene has no light (no [[light]] and no emissive shape)".into(),
        ));
    }

    let bvh = TriangleBvh::build(&triangles);
    let mut scene = Scene {
        name: parsed.name.clone().unwrap_or_else(|| file.to_string()),
        camera,
        medium,
        triangles,
        materials,
        lights,
        light_cdf: Vec::new(),
        bvh,
        clip_distance: None,
    };
    let mut acc = 0.0;
    let cdf: Vec<f64> = scene
        .lights
        .iter()
        .map(|l| {
            acc += scene.sampling_power(l);
            acc
        })
        .collect();
    if !(acc > 0.0 && acc.is_finite()) {
        return Err(plain("light", "the lights emit no power".into()));
    }
    scene.light_cdf = cdf;
    Ok(scene)
}

fn check_intensity(
    c: &[f64; 3],
    field: &str,
    plain: &impl Fn(&str, String) -> SceneError,
) -> Result<(), SceneError> {
    if c.iter().all(|x| x.is_finite() && *x >= 0.0) {
        Ok(())
    } else {
        Err(plain(field, format!("must be finite and ≥ 0, got {c:?}")))
    }
}

/// The triangles of a shape, as corner triples.
fn tessellate(
    g: &GeometryFile,
    file: &str,
    label: &str,
    scene_path: Option<&Path>,
) -> Result<Vec<[DVec3; 3]>, SceneError> {
    Ok(match g {
        GeometryFile::Quad {
            origin,
            edge_a,
            edge_b,
        } => {
            let (o, a, b) = (v3(*origin), v3(*edge_a), v3(*edge_b));
            vec![[o, o + a, o + a + b], [o, o + a + b, o + b]]
        }
        GeometryFile::Box { min, max } => {
            let (lo, hi) = (v3(*min), v3(*max));
            let d = hi - lo;
            let (x, y, z) = (DVec3::X * d.x, DVec3::Y * d.y, DVec3::Z * d.z);
            // Six faces as (corner, edge, edge) with outward normals edge_a × edge_b.
            let faces = [
                (lo, y, x),     // z = min, normal −z
                (lo + z, x, y), // z = max, normal +z
                (lo, z, y),     // x = min, normal −x
                (lo + x, y, z), // x = max, normal +x
                (lo, x, z),     // y = min, normal −y
                (lo + y, z, x), // y = max, normal +y
            ];
            faces
                .iter()
                .flat_map(|&(o, a, b)| [[o, o + a, o + a + b], [o, o + a + b, o + b]])
                .collect()
        }
        GeometryFile::Sphere {
            centre,
            radius,
            subdivisions,
        } => {
            let r = *radius;
            if !(r > 0.0 && r.is_finite()) {
                return Err(shape_error(
                    file,
                    &format!("{label}.radius"),
                    format!("must be > 0, got {r}"),
                ));
            }
            icosphere(subdivisions.unwrap_or(3).min(7))
                .into_iter()
                .map(|t| t.map(|p| v3(*centre) + p * r))
                .collect()
        }
        GeometryFile::Obj { path } => {
            let full = resolve(scene_path, path);
            if !full.is_file() {
                return Err(shape_error(
                    file,
                    &format!("{label}.path"),
                    format!("mesh not found: {}", full.display()),
                ));
            }
            let opts = tobj::LoadOptions {
                triangulate: true,
                single_index: true,
                ..Default::default()
            };
            let (models, _) = tobj::load_obj(&full, &opts).map_err(|e| {
                shape_error(
                    file,
                    &format!("{label}.path"),
                    format!("cannot load mesh {}: {e}", full.display()),
                )
            })?;
            let mut tris = Vec::new();
            for m in models {
                let p = &m.mesh.positions;
                let vertex = |i: u32| {
                    let i = i as usize * 3;
                    DVec3::new(p[i] as f64, p[i + 1] as f64, p[i + 2] as f64)
                };
                for f in m.mesh.indices.chunks_exact(3) {
                    tris.push([vertex(f[0]), vertex(f[1]), vertex(f[2])]);
                }
            }
            tris
        }
    })
}

/// A unit icosphere: the icosahedron with each face split `levels` times, vertices
/// pushed to the sphere, counter-clockwise seen from outside.
fn icosphere(levels: u32) -> Vec<[DVec3; 3]> {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let v: Vec<DVec3> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .iter()
    .map(|&p| v3(p).normalize())
    .collect();
    let faces: [[usize; 3]; 20] = [
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    let mut tris: Vec<[DVec3; 3]> = faces.iter().map(|f| [v[f[0]], v[f[1]], v[f[2]]]).collect();
    for _ in 0..levels {
        tris = tris
            .iter()
            .flat_map(|&[a, b, c]| {
                let (ab, bc, ca) = (
                    (a + b).normalize(),
                    (b + c).normalize(),
                    (c + a).normalize(),
                );
                [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
            })
            .collect();
    }
    tris
}

/// An error in a shape's geometry, named by field (the line is not known: serde's
/// flatten, which the shape table uses, does not keep spans).
fn shape_error(file: &str, field: &str, message: String) -> SceneError {
    SceneError {
        file: file.to_string(),
        position: None,
        field: Some(field.to_string()),
        message,
    }
}
