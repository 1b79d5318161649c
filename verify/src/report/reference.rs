//! Reference images: `pt` renders to a stated error, keyed by scene and settings,
//! shipped in the repository for the built-in scenes and cached beside a report.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use serde::{Deserialize, Serialize};

use super::metrics::Metric;
use crate::commands::{EstimatorArgs, settings};
use crate::output::Image;
use crate::render::{self, Budget, DEFAULT_MAX_PRIMITIVES, RenderOptions};
use crate::scene::{self, Scene};

/// The image component a run renders.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Component {
    /// Only light whose last scattering before the camera is in the medium.
    Volume,
    /// Surfaces seen through the medium plus the medium's in-scattering.
    Full,
}

impl Component {
    /// Both, in report order.
    pub const ALL: [Component; 2] = [Component::Volume, Component::Full];

    /// The name used in files and tables.
    pub fn name(self) -> &'static str {
        match self {
            Component::Volume => "volume",
            Component::Full => "full",
        }
    }

    /// Parses `volume` or `full`.
    pub fn parse(s: &str) -> Result<Self, String> {
        match s {
            "volume" => Ok(Component::Volume),
            "full" => Ok(Component::Full),
            _ => Err(format!("unknown component `{s}` (volume, full)")),
        }
    }
}

/// The shipped references: `verify/references/` of the source tree.
pub fn shipped_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("references")
}

/// The path depth limit of every reference and report run.
pub const MAX_DEPTH: u32 = 256;

/// What identifies a reference: the scene's source text, the image size and the
/// component. Changing a built-in scene changes its key, so a stale shipped reference
/// is never used.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Key {
    /// The scene's name.
    pub scene: String,
    /// Image component.
    pub component: Component,
    /// Width and height.
    pub resolution: [u32; 2],
    /// FNV-1a hash (64-bit, hex) of the scene text and the settings above.
    pub hash: String,
}

impl Key {
    /// The key of `scene` (a built-in name or a file path) at `resolution`.
    pub fn new(scene: &str, component: Component, resolution: [u32; 2]) -> Result<Self, String> {
        let text = match scene::builtin_text(scene) {
            Some(t) => t.to_string(),
            None => std::fs::read_to_string(scene)
                .map_err(|e| format!("cannot read scene {scene}: {e}"))?,
        };
        let name = Path::new(scene)
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or(scene)
            .to_string();
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        // `pt` traced every channel of a chromatic medium with the first channel's
        // coefficients before session 6: its cached references are stale, grey ones not.
        let chromatic = scene::file::parse(&text, scene)
            .ok()
            .and_then(|f| f.medium)
            .is_some_and(|m| !scene::is_grey(m.sigma_s.get_ref().rgb(), m.sigma_a.get_ref().rgb()));
        let version = if chromatic { "v2" } else { "v1" };
        let id = format!(
            "{version}|{text}|{}x{}|{}|depth {MAX_DEPTH}",
            resolution[0],
            resolution[1],
            component.name()
        );
        for b in id.bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
        Ok(Self {
            scene: name,
            component,
            resolution,
            hash: format!("{h:016x}"),
        })
    }

    /// The file stem: `SCENE-COMPONENT-WxH-HASH`.
    pub fn stem(&self) -> String {
        format!(
            "{}-{}-{}x{}-{}",
            self.scene,
            self.component.name(),
            self.resolution[0],
            self.resolution[1],
            self.hash
        )
    }
}

/// The sidecar of a reference image.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ReferenceInfo {
    /// The key's hash.
    pub key: String,
    /// Scene name.
    pub scene: String,
    /// Component.
    pub component: Component,
    /// Width and height.
    pub resolution: [u32; 2],
    /// `pt` passes (one path per pixel each).
    pub passes: u64,
    /// Wall-clock seconds it took.
    pub seconds: f64,
    /// Its own expected relMSE, `mean(v / (r² + ε))` from its per-pixel variance `v`
    /// (stored beside it as `STEM-variance.exr`).
    pub relmse: f64,
    /// Its own expected RMSE, `√mean(v)`.
    pub rmse: f64,
    /// The command that regenerates it.
    pub command: String,
}

/// A loaded reference.
#[derive(Clone, Debug)]
pub struct Reference {
    /// The image.
    pub image: Image,
    /// The per-pixel variance of its mean.
    pub variance: Vec<glam::DVec3>,
    /// Its sidecar.
    pub info: ReferenceInfo,
    /// Where it was found or written.
    pub path: PathBuf,
}

/// Looks for the reference of `key` in each of `dirs`, in order.
pub fn find(key: &Key, dirs: &[PathBuf]) -> Result<Option<Reference>, String> {
    for dir in dirs {
        let exr = dir.join(format!("{}.exr", key.stem()));
        let var = dir.join(format!("{}-variance.exr", key.stem()));
        let json = dir.join(format!("{}.json", key.stem()));
        if !(exr.exists() && var.exists() && json.exists()) {
            continue;
        }
        let text = std::fs::read_to_string(&json)
            .map_err(|e| format!("cannot read {}: {e}", json.display()))?;
        let info: ReferenceInfo = serde_json::from_str(&text)
            .map_err(|e| format!("{}: not a reference sidecar: {e}", json.display()))?;
        let image = Image::read_exr(&exr)?;
        let variance = Image::read_exr(&var)?;
        if info.key != key.hash
            || [image.width, image.height] != key.resolution
            || [variance.width, variance.height] != key.resolution
        {
            return Err(format!(
                "{}: key or size does not match its file name; delete it to re-render",
                exr.display()
            ));
        }
        return Ok(Some(Reference {
            image,
            variance: variance.pixels,
            info,
            path: exr,
        }));
    }
    Ok(None)
}

/// How hard to work on a reference.
#[derive(Clone, Copy, Debug)]
pub struct Effort {
    /// Stop when the reference's own expected relMSE is at most this.
    pub relmse: f64,
    /// ... or after this many seconds, whichever comes first.
    pub seconds: f64,
    /// No progress bar.
    pub quiet: bool,
}

/// Renders the reference of `scene` for `key` with `pt` and writes it to `dir`.
pub fn render_reference(
    scene_arg: &str,
    key: &Key,
    effort: Effort,
    dir: &Path,
    stop: &AtomicBool,
) -> Result<Reference, String> {
    let mut scene = Scene::load(scene_arg).map_err(|e| e.to_string())?;
    scene.set_resolution(key.resolution[0], key.resolution[1]);
    let args = EstimatorArgs {
        estimator: "pt".into(),
        photons: 0,
        radius: None,
        alpha: 1.0,
        no_cv: false,
        orders: None,
        volume_only: key.component == Component::Volume,
        // Far from the seeds of report runs (1, 2, ...), so references are independent.
        seed: 0x5eed_0000_7265_6600,
        smooth_kernel: false,
        max_depth: MAX_DEPTH,
    };
    let settings = settings(&scene, &args)?;
    let options = RenderOptions {
        budget: Budget::Seconds(effort.seconds),
        max_primitives: DEFAULT_MAX_PRIMITIVES,
        quiet: effort.quiet,
    };
    // Check the target every 32 passes: the metric over the running mean and variance.
    let rendered = render::render_observed(&scene, &settings, &options, stop, |p| {
        if p.passes < 32 || p.passes % 32 != 0 {
            return true;
        }
        Metric::new(p.mean()).expected(&p.variance_of_mean()).relmse > effort.relmse
    })?;
    if rendered.summary.interrupted {
        // A partial reference must not be cached: the next report would reuse it.
        return Err(format!(
            "interrupted while rendering the reference {}; nothing written",
            key.stem()
        ));
    }
    let metric = Metric::new(rendered.image.pixels.clone());
    let own = metric.expected(&rendered.variance);
    let info = ReferenceInfo {
        key: key.hash.clone(),
        scene: key.scene.clone(),
        component: key.component,
        resolution: key.resolution,
        passes: rendered.summary.passes,
        seconds: rendered.summary.seconds,
        relmse: own.relmse,
        rmse: own.rmse,
        command: format!(
            "photon-verify reference {scene_arg} --resolution {}x{} --components {} --relmse {} --time {} --out {}",
            key.resolution[0],
            key.resolution[1],
            key.component.name(),
            effort.relmse,
            effort.seconds,
            dir.display()
        ),
    };
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let exr = dir.join(format!("{}.exr", key.stem()));
    let var = dir.join(format!("{}-variance.exr", key.stem()));
    let json = dir.join(format!("{}.json", key.stem()));
    rendered.image.write_exr(&exr)?;
    Image {
        pixels: rendered.variance.clone(),
        ..rendered.image.clone()
    }
    .write_exr(&var)?;
    let text = serde_json::to_string_pretty(&info).map_err(|e| e.to_string())?;
    std::fs::write(&json, text + "\n")
        .map_err(|e| format!("cannot write {}: {e}", json.display()))?;
    // What is used is what was written: the f32 EXRs, read back.
    Ok(Reference {
        image: Image::read_exr(&exr)?,
        variance: Image::read_exr(&var)?.pixels,
        info,
        path: exr,
    })
}
