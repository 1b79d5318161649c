//! Images out: linear float EXR, a tone-mapped PNG, and reading EXR back (references).

use std::path::Path;

use glam::DVec3;

/// An RGB image, linear, row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Pixels, row-major from the top.
    pub pixels: Vec<DVec3>,
}

impl Image {
    /// Writes a 32-bit float EXR.
    pub fn write_exr(&self, path: &Path) -> Result<(), String> {
        let w = self.width as usize;
        exr::prelude::write_rgb_file(path, w, self.height as usize, |x, y| {
            let p = self.pixels[y * w + x];
            (p.x as f32, p.y as f32, p.z as f32)
        })
        .map_err(|e| format!("cannot write {}: {e}", path.display()))
    }

    /// Reads an RGB(A) EXR written by [`write_exr`](Self::write_exr) or any tool.
    pub fn read_exr(path: &Path) -> Result<Image, String> {
        use exr::prelude::*;
        let image = read_first_rgba_layer_from_file(
            path,
            |resolution, _| {
                (
                    resolution.width(),
                    vec![DVec3::ZERO; resolution.width() * resolution.height()],
                )
            },
            |(w, pixels), pos, (r, g, b, _a): (f32, f32, f32, f32)| {
                pixels[pos.y() * *w + pos.x()] = DVec3::new(r as f64, g as f64, b as f64);
            },
        )
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        let size = image.layer_data.size;
        let (_, pixels) = image.layer_data.channel_data.pixels;
        Ok(Self {
            width: size.width() as u32,
            height: size.height() as u32,
            pixels,
        })
    }

    /// Writes an 8-bit sRGB PNG, exposure-scaled so that the 99th percentile of
    /// luminance maps to 1, with the sRGB transfer curve.
    pub fn write_png(&self, path: &Path) -> Result<(), String> {
        self.write_png_exposed(self.exposure(), path)
    }

    /// Writes an 8-bit sRGB PNG of the pixels scaled by `exposure` (another image's,
    /// so that images of one scene compare at a glance).
    pub fn write_png_exposed(&self, exposure: f64, path: &Path) -> Result<(), String> {
        let bytes: Vec<u8> = self
            .pixels
            .iter()
            .flat_map(|p| [p.x, p.y, p.z])
            .map(|c| (srgb(c * exposure) * 255.0 + 0.5) as u8)
            .collect();
        save_rgb8(path, self.width, self.height, &bytes)
    }

    /// The exposure that maps the 99th percentile of luminance to 1.
    pub fn exposure(&self) -> f64 {
        let mut lum: Vec<f64> = self
            .pixels
            .iter()
            .map(|p| luminance(*p))
            .filter(|l| l.is_finite())
            .collect();
        if lum.is_empty() {
            return 1.0;
        }
        let k = (lum.len() * 99 / 100).min(lum.len() - 1);
        let (_, p99, _) = lum.select_nth_unstable_by(k, f64::total_cmp);
        if *p99 > 0.0 { 1.0 / *p99 } else { 1.0 }
    }
}

/// Writes 8-bit RGB bytes, row-major from the top, as a PNG.
pub fn save_rgb8(path: &Path, width: u32, height: u32, bytes: &[u8]) -> Result<(), String> {
    image::save_buffer(path, bytes, width, height, image::ColorType::Rgb8)
        .map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// Rec. 709 luminance.
pub fn luminance(c: DVec3) -> f64 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

/// The sRGB transfer function of a linear value, clamped to `[0, 1]`.
pub fn srgb(x: f64) -> f64 {
    let x = if x.is_finite() {
        x.clamp(0.0, 1.0)
    } else {
        0.0
    };
    if x <= 0.0031308 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    }
}
