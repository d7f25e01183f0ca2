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
    /// How the render's shadow lookups went (all 0 but with shadow tables).
    pub shadow_lookups: ShadowLookups,
}

/// The shadow-table lookups of a render: how many points asked a table for their light,
/// and how many of them traced the ray instead (the table held no value there, or did not
/// trust its interpolation, [`crate::shadow::ShadowTable::transmittance`]). Counted per
/// row and summed, so the same for any number of threads.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ShadowLookups {
    /// Lookups asked of a table.
    pub asked: u64,
    /// Of them, traced instead.
    pub traced: u64,
}

impl ShadowLookups {
    /// The traced share of the lookups (0 when there were none).
    pub fn traced_share(&self) -> f64 {
        if self.asked == 0 {
            0.0
        } else {
            self.traced as f64 / self.asked as f64
        }
    }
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
            shadow_lookups: ShadowLookups::default(),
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
            shadow_lookups: ShadowLookups::default(),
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

/// Encodes `frames` as one looping animated PNG at `fps` ([`ApngWriter`]).
pub fn to_apng(frames: &[Image], fps: f32, exposure: f32) -> Result<Vec<u8>, ImageError> {
    let mut out = Vec::new();
    let mut w = ApngWriter::new(&mut out, frames.len() as u32, fps, exposure);
    for f in frames {
        w.push(f)?;
    }
    w.finish()?;
    Ok(out)
}

/// An animated PNG (APNG) written frame by frame as the frames are made, so a sequence's
/// movie holds one frame in memory, not all of them: sRGB 8-bit frames at `fps`, looping.
/// The number of frames is fixed up front (the format's header states it); the first
/// frame fixes the size.
pub struct ApngWriter<W: std::io::Write> {
    sink: Option<W>,
    writer: Option<png::Writer<W>>,
    frames: u32,
    written: u32,
    fps: f32,
    exposure: f32,
    size: (u32, u32),
}

impl<W: std::io::Write> ApngWriter<W> {
    /// A movie of `frames` frames into `sink`.
    pub fn new(sink: W, frames: u32, fps: f32, exposure: f32) -> Self {
        ApngWriter {
            sink: Some(sink),
            writer: None,
            frames,
            written: 0,
            fps,
            exposure,
            size: (0, 0),
        }
    }

    /// Frames pushed so far.
    pub fn frames_written(&self) -> u32 {
        self.written
    }

    /// Sets the frame rate and the exposure; only before the first frame.
    pub fn set_rate(&mut self, fps: f32, exposure: f32) {
        if self.written == 0 {
            self.fps = fps;
            self.exposure = exposure;
        }
    }

    /// Appends a frame.
    pub fn push(&mut self, frame: &Image) -> Result<(), ImageError> {
        let png = |e: png::EncodingError| ImageError::Png(e.to_string());
        if self.written >= self.frames {
            return Err(ImageError::Png(format!(
                "the animation was declared with {} frames",
                self.frames
            )));
        }
        if let Some(sink) = self.sink.take() {
            self.size = (frame.width, frame.height);
            let mut enc = png::Encoder::new(sink, frame.width, frame.height);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            enc.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
            enc.set_animated(self.frames, 0).map_err(png)?;
            // The delay as a fraction: 1000 / (1000 · fps) seconds.
            let ms = (1000.0 / self.fps.max(1e-3)).round().clamp(1.0, 65_535.0) as u16;
            enc.set_frame_delay(ms, 1000).map_err(png)?;
            self.writer = Some(enc.write_header().map_err(png)?);
        }
        if (frame.width, frame.height) != self.size {
            return Err(ImageError::Png("the frames differ in size".into()));
        }
        let w = self
            .writer
            .as_mut()
            .ok_or_else(|| ImageError::Png("the animation's header failed".into()))?;
        w.write_image_data(&frame.srgb8(self.exposure))
            .map_err(png)?;
        self.written += 1;
        Ok(())
    }

    /// Ends the movie; every declared frame must have been pushed.
    pub fn finish(self) -> Result<(), ImageError> {
        if self.written != self.frames || self.frames == 0 {
            return Err(ImageError::Png(format!(
                "an animation of {} frames received {}",
                self.frames, self.written
            )));
        }
        match self.writer {
            Some(w) => w
                .finish()
                .map_err(|e: png::EncodingError| ImageError::Png(e.to_string())),
            None => Err(ImageError::Png("no frames".into())),
        }
    }
}

/// Linear to 8-bit sRGB.
pub(super) fn to_srgb8(c: f32) -> u8 {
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
