//! Rendered images and their files: OpenEXR (linear float RGBA, plus a depth channel when
//! there is one) and PNG (sRGB, 8-bit, with an exposure).

use std::io::Cursor;

/// A rendered image: linear RGBA per pixel, rows from the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `[r, g, b, a]` per pixel; a = 1 − transmittance.
    pub rgba: Vec<[f32; 4]>,
    /// Distance to the first surface per pixel (∞ where none), when surfaces were rendered.
    pub depth: Option<Vec<f32>>,
}

/// Why an image could not be encoded or decoded.
#[derive(Debug, thiserror::Error)]
pub enum ImageError {
    /// The EXR library failed.
    #[error("EXR: {0}")]
    Exr(String),
    /// The PNG library failed.
    #[error("PNG: {0}")]
    Png(String),
    /// The file has no R, G and B channels of the same size.
    #[error("{0}")]
    Invalid(String),
}

impl Image {
    /// A black, transparent image.
    pub fn new(width: u32, height: u32) -> Self {
        Self {
            width,
            height,
            rgba: vec![[0.0; 4]; (width * height) as usize],
            depth: None,
        }
    }

    /// The pixel at `(x, y)`.
    pub fn pixel(&self, x: u32, y: u32) -> [f32; 4] {
        self.rgba[(y * self.width + x) as usize]
    }

    /// The EXR file's bytes: channels R, G, B, A (and Z with a depth), 32-bit float, ZIP.
    pub fn to_exr(&self) -> Result<Vec<u8>, ImageError> {
        use exr::prelude::*;
        let size = (self.width as usize, self.height as usize);
        let channel = |name: &str, c: usize| {
            AnyChannel::new(
                name,
                FlatSamples::F32(self.rgba.iter().map(|p| p[c]).collect()),
            )
        };
        let mut channels = vec![
            channel("R", 0),
            channel("G", 1),
            channel("B", 2),
            channel("A", 3),
        ];
        if let Some(depth) = &self.depth {
            channels.push(AnyChannel::new("Z", FlatSamples::F32(depth.clone())));
        }
        let layer = Layer::new(
            size,
            LayerAttributes::named("gasvdb"),
            Encoding::SMALL_LOSSLESS,
            AnyChannels::sort(SmallVec::from_vec(channels)),
        );
        let mut out = Cursor::new(Vec::new());
        exr::image::Image::from_layer(layer)
            .write()
            .to_buffered(&mut out)
            .map_err(|e| ImageError::Exr(e.to_string()))?;
        Ok(out.into_inner())
    }

    /// Reads the R, G, B (and A, Z if present) channels of an EXR file.
    pub fn from_exr(bytes: &[u8]) -> Result<Self, ImageError> {
        use exr::prelude::*;
        let image = read()
            .no_deep_data()
            .largest_resolution_level()
            .all_channels()
            .first_valid_layer()
            .all_attributes()
            .from_buffered(Cursor::new(bytes))
            .map_err(|e| ImageError::Exr(e.to_string()))?;
        let layer = image.layer_data;
        let (w, h) = (layer.size.width(), layer.size.height());
        let get = |name: &str| {
            layer
                .channel_data
                .list
                .iter()
                .find(|c| c.name.to_string() == name)
                .map(|c| c.sample_data.values_as_f32().collect::<Vec<f32>>())
        };
        let (Some(r), Some(g), Some(b)) = (get("R"), get("G"), get("B")) else {
            return Err(ImageError::Invalid(
                "the EXR has no R, G and B channels".into(),
            ));
        };
        let a = get("A").unwrap_or_else(|| vec![1.0; w * h]);
        let rgba = (0..w * h).map(|i| [r[i], g[i], b[i], a[i]]).collect();
        Ok(Self {
            width: w as u32,
            height: h as u32,
            rgba,
            depth: get("Z"),
        })
    }

    /// The PNG file's bytes: RGB scaled by `2^exposure`, sRGB-encoded, 8 bits.
    pub fn to_png(&self, exposure: f32) -> Result<Vec<u8>, ImageError> {
        let data = self.srgb8(exposure);
        let mut out = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut out, self.width, self.height);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            enc.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
            let mut w = enc
                .write_header()
                .map_err(|e| ImageError::Png(e.to_string()))?;
            w.write_image_data(&data)
                .map_err(|e| ImageError::Png(e.to_string()))?;
        }
        Ok(out)
    }

    /// The image as 8-bit sRGB RGB bytes, scaled by `2^exposure`.
    fn srgb8(&self, exposure: f32) -> Vec<u8> {
        let scale = exposure.exp2();
        self.rgba
            .iter()
            .flat_map(|p| [p[0], p[1], p[2]].map(|c| to_srgb8(c * scale)))
            .collect()
    }
}

/// Frames of one size as an animated PNG (APNG) that loops forever, at `fps` frames per
/// second; browsers and GitHub show it as a movie, other viewers its first frame.
pub fn to_apng(frames: &[Image], fps: f32, exposure: f32) -> Result<Vec<u8>, ImageError> {
    let Some(first) = frames.first() else {
        return Err(ImageError::Png(
            "an animation needs at least one frame".into(),
        ));
    };
    if frames
        .iter()
        .any(|f| (f.width, f.height) != (first.width, first.height))
    {
        return Err(ImageError::Png("the frames differ in size".into()));
    }
    let png = |e: png::EncodingError| ImageError::Png(e.to_string());
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, first.width, first.height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
        enc.set_animated(frames.len() as u32, 0).map_err(png)?;
        // The delay as a fraction: 1000 / (1000 · fps) seconds.
        let ms = (1000.0 / fps.max(1e-3)).round().clamp(1.0, 65_535.0) as u16;
        enc.set_frame_delay(ms, 1000).map_err(png)?;
        let mut w = enc.write_header().map_err(png)?;
        for f in frames {
            w.write_image_data(&f.srgb8(exposure)).map_err(png)?;
        }
        w.finish().map_err(png)?;
    }
    Ok(out)
}

/// Linear to 8-bit sRGB.
pub fn to_srgb8(c: f32) -> u8 {
    let c = if c.is_finite() {
        c.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let s = if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0 + 0.5) as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exr_round_trip_and_png() {
        let mut img = Image::new(3, 2);
        img.rgba[4] = [0.5, 1.5, 2.0, 0.25];
        img.depth = Some(vec![1.0, 2.0, f32::INFINITY, 4.0, 5.0, 6.0]);
        let back = Image::from_exr(&img.to_exr().unwrap()).unwrap();
        assert_eq!(back, img);
        let png = img.to_png(0.0).unwrap();
        assert_eq!(&png[1..4], b"PNG");
        assert_eq!(to_srgb8(1.0), 255);
        assert_eq!(to_srgb8(0.0), 0);
        assert_eq!(to_srgb8(0.5), 188);
    }
}
