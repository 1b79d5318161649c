//! The TOML scene format: what a file may say, and the checks that turn it into a
//! [`Scene`](super::Scene) or into an error naming file, line and field.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use toml::Spanned;

/// A scene file, as written.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// A name for reports.
    #[serde(default)]
    pub name: Option<String>,
    /// The pinhole camera.
    pub camera: CameraFile,
    /// The homogeneous medium; a scene without one is a vacuum.
    #[serde(default)]
    pub medium: Option<MediumFile>,
    /// Surfaces.
    #[serde(default, rename = "shape")]
    pub shapes: Vec<ShapeFile>,
    /// Point and spot lights (area lights are shapes with `emission`).
    #[serde(default, rename = "light")]
    pub lights: Vec<Spanned<LightFile>>,
}

/// `[camera]`.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CameraFile {
    /// Eye position.
    pub position: [f64; 3],
    /// A point the camera looks at.
    pub look_at: [f64; 3],
    /// The up direction (need not be orthogonal to the view direction).
    #[serde(default = "default_up")]
    pub up: [f64; 3],
    /// Vertical field of view in degrees.
    pub fov: Spanned<f64>,
    /// Width and height in pixels.
    pub resolution: Spanned<[u32; 2]>,
}

fn default_up() -> [f64; 3] {
    [0.0, 1.0, 0.0]
}

/// A scalar or an RGB triple.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(untagged)]
pub enum Spectrum {
    /// The same value in every channel.
    Grey(f64),
    /// Red, green, blue.
    Rgb([f64; 3]),
}

impl Spectrum {
    /// As three channels.
    pub fn rgb(self) -> [f64; 3] {
        match self {
            Spectrum::Grey(v) => [v; 3],
            Spectrum::Rgb(c) => c,
        }
    }
}

/// `[medium]`.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MediumFile {
    /// Scattering coefficient per unit length, scalar or RGB.
    pub sigma_s: Spanned<Spectrum>,
    /// Absorption coefficient per unit length, scalar or RGB.
    pub sigma_a: Spanned<Spectrum>,
    /// Henyey–Greenstein mean cosine; 0 (the default) is isotropic.
    #[serde(default)]
    pub g: Option<Spanned<f64>>,
    /// The name of a closed shape that bounds the medium (index-matched); without it the
    /// medium fills space.
    #[serde(default)]
    pub bounded_by: Option<Spanned<String>>,
}

/// `[[shape]]`: a surface with a diffuse material. (Unknown keys are refused by the
/// flattened geometry, which sees every key this struct does not take.)
#[derive(Clone, Debug, Deserialize, Serialize)]
pub struct ShapeFile {
    /// A name, for `bounded_by` and for messages.
    #[serde(default)]
    pub name: Option<String>,
    /// The geometry.
    #[serde(flatten)]
    pub geometry: GeometryFile,
    /// Diffuse reflectance per channel, in `[0, 1]`.
    #[serde(default)]
    pub albedo: Option<Spanned<[f64; 3]>>,
    /// Emitted radiance (one-sided, along the geometric normal); non-zero makes the shape
    /// an area light.
    #[serde(default)]
    pub emission: Option<Spanned<[f64; 3]>>,
}

/// The geometry of a shape, by `type`.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
pub enum GeometryFile {
    /// The parallelogram `origin + u edge_a + v edge_b`, normal along `edge_a × edge_b`.
    Quad {
        /// A corner.
        origin: [f64; 3],
        /// The first edge.
        edge_a: [f64; 3],
        /// The second edge.
        edge_b: [f64; 3],
    },
    /// An axis-aligned box, normals outward.
    Box {
        /// The low corner.
        min: [f64; 3],
        /// The high corner.
        max: [f64; 3],
    },
    /// A sphere, tessellated as a subdivided icosahedron, normals outward.
    Sphere {
        /// The centre.
        centre: [f64; 3],
        /// The radius. (Plain values here: `Spanned` does not survive serde's flatten.)
        radius: f64,
        /// Subdivision levels (default 3: 1280 triangles).
        #[serde(default)]
        subdivisions: Option<u32>,
    },
    /// A Wavefront OBJ mesh, the path relative to the scene file.
    Obj {
        /// The mesh file.
        path: PathBuf,
    },
}

/// `[[light]]`.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
pub enum LightFile {
    /// An isotropic point light.
    Point {
        /// Where.
        position: [f64; 3],
        /// Radiant intensity per channel (W/sr).
        intensity: [f64; 3],
    },
    /// A spot light with a hard cone.
    Spot {
        /// Where.
        position: [f64; 3],
        /// The cone's axis.
        direction: [f64; 3],
        /// The cone's half-angle in degrees. (A plain value: `Spanned` does not survive
        /// serde's internally tagged enums; errors point at the light's table.)
        cone_angle: f64,
        /// Radiant intensity inside the cone, per channel (W/sr).
        intensity: [f64; 3],
    },
}

/// A scene error that names where it is.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneError {
    /// The file (or `builtin:NAME`).
    pub file: String,
    /// 1-based line and column, where known.
    pub position: Option<(usize, usize)>,
    /// The offending field, where known.
    pub field: Option<String>,
    /// What is wrong.
    pub message: String,
}

impl std::fmt::Display for SceneError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some((line, col)) = self.position {
            write!(f, ":{line}:{col}")?;
        }
        if let Some(field) = &self.field {
            write!(f, ": field `{field}`")?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for SceneError {}

/// Where a byte offset lies, as 1-based line and column.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before
        .rfind('\n')
        .map_or(before.len(), |i| before.len() - i - 1)
        + 1;
    (line, col)
}

/// Parses scene text; `file` names it in errors.
pub fn parse(text: &str, file: &str) -> Result<SceneFile, SceneError> {
    toml::from_str::<SceneFile>(text).map_err(|e| {
        // An unknown key inside a flattened or tagged table is reported at the table's
        // header: look the key up in that table.
        let at = e.span().map(|s| {
            let unknown = e.message().strip_prefix("unknown field `");
            let key = unknown.and_then(|rest| rest.split('`').next());
            key.and_then(|k| key_in_table(text, s.start, k))
                .unwrap_or(s.start)
        });
        let position = at.map(|o| line_col(text, o));
        // toml's message names the key path; keep only its first line (the rest repeats
        // the source excerpt we summarise as line:column).
        let message = e
            .message()
            .lines()
            .next()
            .unwrap_or("invalid scene")
            .to_string();
        let field = at.and_then(|o| field_at(text, o));
        SceneError {
            file: file.to_string(),
            position,
            field,
            message,
        }
    })
}

/// The dotted name (`table.key`) of the `key = value` line holding byte `offset`, with
/// the nearest `[table]` or `[[table]]` header above it; `None` off such a line.
fn field_at(text: &str, offset: usize) -> Option<String> {
    let start = line_start(text, offset);
    let line = text[start..].lines().next()?;
    let key = line.split_once('=')?.0.trim();
    if key.is_empty() || key.starts_with('[') || key.starts_with('#') {
        return None;
    }
    let table = text[..start]
        .lines()
        .rev()
        .find_map(header)
        .map(|(_, name)| name);
    Some(match table {
        Some(t) => format!("{t}.{key}"),
        None => key.to_string(),
    })
}

/// Error helper for a field with a span. A span that is a whole table (a light: its
/// keys keep no spans of their own) is narrowed to the field's key in it.
pub fn field_error<T>(
    text: &str,
    file: &str,
    field: &str,
    spanned: &Spanned<T>,
    message: impl Into<String>,
) -> SceneError {
    let start = spanned.span().start;
    let key = field.rsplit('.').next().unwrap_or(field);
    let at = key_in_table(text, start, key).unwrap_or(start);
    SceneError {
        file: file.to_string(),
        position: Some(line_col(text, at)),
        field: Some(field.to_string()),
        message: message.into(),
    }
}

/// Gives an error that names a field but no place (a light's keys keep no spans, nor do
/// checks across fields) the line of that field in `text`, where its name finds it:
/// `camera.look_at`, `medium.g`, `light[2].intensity`; else its table's header line.
pub fn place(err: SceneError, text: &str) -> SceneError {
    let header = err.field.as_deref().and_then(|field| {
        let table = field.rsplit_once('.').map_or(field, |(table, _)| table);
        match table.split_once('[') {
            Some((array, index)) => {
                let n: usize = index.strip_suffix(']')?.parse().ok()?;
                headers(text, true, array).nth(n)
            }
            None if table == "camera" || table == "medium" => headers(text, false, table).next(),
            None => None,
        }
    });
    place_under(err, text, header)
}

/// As [`place`] for an error in the `index`-th `[[array]]` table (a shape's flattened
/// geometry keeps no spans).
pub fn place_in(err: SceneError, text: &str, array: &str, index: usize) -> SceneError {
    let header = headers(text, true, array).nth(index);
    place_under(err, text, header)
}

/// `err`, unless it has a position already, at the line of its field's last key in the
/// table whose header line starts at byte `header`, else at the header.
fn place_under(mut err: SceneError, text: &str, header: Option<usize>) -> SceneError {
    if err.position.is_none() {
        let key = err
            .field
            .as_deref()
            .and_then(|f| f.rsplit('.').next())
            .unwrap_or("");
        let at = header.map(|h| key_in_table(text, h, key).unwrap_or(h));
        err.position = at.map(|o| line_col(text, o));
    }
    err
}

/// The table a header line names: `(true, name)` for `[[name]]`, `(false, name)` for
/// `[name]`, spaces inside the brackets and a trailing comment allowed.
fn header(line: &str) -> Option<(bool, &str)> {
    let line = line.split('#').next().unwrap_or("").trim();
    if let Some(inner) = line.strip_prefix("[[").and_then(|l| l.strip_suffix("]]")) {
        Some((true, inner.trim()))
    } else {
        let inner = line.strip_prefix('[').and_then(|l| l.strip_suffix(']'))?;
        Some((false, inner.trim()))
    }
}

/// The byte offsets of the header lines of the tables `name` (`[[name]]` where
/// `array`, else `[name]`).
fn headers<'a>(text: &'a str, array: bool, name: &'a str) -> impl Iterator<Item = usize> + 'a {
    line_starts(text)
        .filter(move |&o| text[o..].lines().next().and_then(header) == Some((array, name)))
}

/// The byte offset of the start of the line holding byte `offset`.
fn line_start(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())]
        .rfind('\n')
        .map_or(0, |i| i + 1)
}

/// The byte offset of each line of `text`.
fn line_starts(text: &str) -> impl Iterator<Item = usize> + '_ {
    std::iter::once(0).chain(
        text.match_indices('\n')
            .map(|(i, _)| i + 1)
            .filter(move |&i| i < text.len()),
    )
}

/// The byte offset of the line `key = …` (the key bare or quoted) in the table whose
/// header line holds byte `table`, up to the next header; `None` if `table` is not on a
/// header line or the table has no such key.
fn key_in_table(text: &str, table: usize, key: &str) -> Option<usize> {
    let start = line_start(text, table);
    let mut lines = line_starts(text)
        .skip_while(|&o| o < start)
        .map(|o| (o, text[o..].lines().next().unwrap_or("")));
    header(lines.next()?.1)?;
    lines
        .take_while(|(_, l)| header(l).is_none())
        .find(|(_, l)| {
            l.split_once('=')
                .is_some_and(|(k, _)| k.trim().trim_matches(['"', '\'']) == key)
        })
        .map(|(o, _)| o)
}

/// Resolves a mesh path relative to the directory of the scene file.
pub fn resolve(scene_path: Option<&Path>, mesh: &Path) -> PathBuf {
    match scene_path.and_then(Path::parent) {
        Some(dir) if mesh.is_relative() => dir.join(mesh),
        _ => mesh.to_path_buf(),
    }
}
