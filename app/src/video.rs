//! Video files of rendered frames, without a program for the user to install: `.mp4` (H.264 by
//! OpenH264, built from source by the `openh264` crate, in an MP4 container written by the `mp4`
//! crate; plays in browsers and slide software) and `.gif` (the `gif` crate, a palette of 256
//! colours per frame by NeuQuant). Frames are RGBA, 8 bits, all of one size; the file is written
//! atomically when [`VideoWriter::finish`] is called, never half.

use std::io::Cursor;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};

/// Frame rates a video may have.
pub const FPS: std::ops::RangeInclusive<u32> = 1..=60;
/// Sides a video frame may have (pixels; even, as H.264's 4:2:0 chroma needs).
pub const SIDE: std::ops::RangeInclusive<u32> = 64..=3840;

/// The two formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VideoFormat {
    /// H.264 in MP4.
    Mp4,
    /// Animated GIF.
    Gif,
}

impl VideoFormat {
    /// The format named by `path`'s extension (`.mp4` or `.gif`).
    pub fn of(path: &Path) -> Result<Self> {
        match path.extension().and_then(|e| e.to_str()) {
            Some(e) if e.eq_ignore_ascii_case("mp4") => Ok(Self::Mp4),
            Some(e) if e.eq_ignore_ascii_case("gif") => Ok(Self::Gif),
            _ => bail!(
                "{}: a video is .mp4 (H.264) or .gif, chosen by the extension",
                path.display()
            ),
        }
    }
}

/// An error unless `width` x `height` at `fps` is a size and rate a video may have.
pub fn check(width: u32, height: u32, fps: u32) -> Result<()> {
    if !(SIDE.contains(&width) && SIDE.contains(&height)) || width % 2 == 1 || height % 2 == 1 {
        bail!(
            "video size {width}x{height}: width and height must be even, {}-{} pixels",
            SIDE.start(),
            SIDE.end()
        );
    }
    if !FPS.contains(&fps) {
        bail!("--fps {fps}: must be {}-{}", FPS.start(), FPS.end());
    }
    Ok(())
}

enum Encoder {
    Mp4 {
        encoder: Box<openh264::encoder::Encoder>,
        yuv: openh264::formats::YUVBuffer,
        /// Each frame's NAL units (start codes removed) and whether it is a key frame.
        frames: Vec<(Vec<Vec<u8>>, bool)>,
        sps: Option<Vec<u8>>,
        pps: Option<Vec<u8>>,
    },
    Gif {
        encoder: gif::Encoder<Vec<u8>>,
    },
}

/// Frames in, a video file out.
pub struct VideoWriter {
    path: PathBuf,
    width: u32,
    height: u32,
    fps: u32,
    frames: usize,
    encoder: Encoder,
}

impl std::fmt::Debug for VideoWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VideoWriter")
            .field("path", &self.path)
            .field("size", &(self.width, self.height))
            .field("fps", &self.fps)
            .field("frames", &self.frames)
            .finish()
    }
}

/// `nal` without its Annex-B start code (`00 00 01` or `00 00 00 01`).
fn strip_start_code(nal: &[u8]) -> &[u8] {
    if nal.starts_with(&[0, 0, 0, 1]) {
        &nal[4..]
    } else if nal.starts_with(&[0, 0, 1]) {
        &nal[3..]
    } else {
        nal
    }
}

impl VideoWriter {
    /// A video of `width` x `height` frames at `fps`, to be written to `path` (format by its
    /// extension).
    pub fn new(path: &Path, width: u32, height: u32, fps: u32) -> Result<Self> {
        check(width, height, fps)?;
        let encoder = match VideoFormat::of(path)? {
            VideoFormat::Mp4 => {
                use openh264::encoder::{BitRate, EncoderConfig, FrameRate, RateControlMode};
                // About 0.05 bit a pixel a frame (480 kbit/s at 640x320, 30 fps): small files;
                // the views are flat-shaded and mostly still.
                let bps = (f64::from(width * height * fps) * 0.05).max(100_000.0) as u32;
                let config = EncoderConfig::new()
                    .bitrate(BitRate::from_bps(bps))
                    .max_frame_rate(FrameRate::from_hz(fps as f32))
                    .rate_control_mode(RateControlMode::Bitrate)
                    .skip_frames(false);
                let encoder = openh264::encoder::Encoder::with_api_config(
                    openh264::OpenH264API::from_source(),
                    config,
                )
                .map_err(|e| anyhow!("H.264 encoder: {e}"))?;
                Encoder::Mp4 {
                    encoder: Box::new(encoder),
                    yuv: openh264::formats::YUVBuffer::new(width as usize, height as usize),
                    frames: Vec::new(),
                    sps: None,
                    pps: None,
                }
            }
            VideoFormat::Gif => {
                let mut encoder = gif::Encoder::new(Vec::new(), width as u16, height as u16, &[])
                    .map_err(|e| anyhow!("GIF encoder: {e}"))?;
                encoder
                    .set_repeat(gif::Repeat::Infinite)
                    .map_err(|e| anyhow!("GIF encoder: {e}"))?;
                Encoder::Gif { encoder }
            }
        };
        Ok(Self {
            path: path.to_path_buf(),
            width,
            height,
            fps,
            frames: 0,
            encoder,
        })
    }

    /// Frames written so far.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Adds one RGBA frame (`4 width height` bytes).
    pub fn push(&mut self, rgba: &[u8]) -> Result<()> {
        let (w, h) = (self.width as usize, self.height as usize);
        if rgba.len() != 4 * w * h {
            bail!("a video frame of {} bytes is not {w}x{h} RGBA", rgba.len());
        }
        match &mut self.encoder {
            Encoder::Mp4 {
                encoder,
                yuv,
                frames,
                sps,
                pps,
            } => {
                yuv.read_rgba8(openh264::formats::RgbaSliceU8::new(rgba, (w, h)));
                let bits = encoder
                    .encode(&*yuv)
                    .map_err(|e| anyhow!("H.264 encoding: {e}"))?;
                let key = matches!(
                    bits.frame_type(),
                    openh264::encoder::FrameType::IDR | openh264::encoder::FrameType::I
                );
                let mut nals = Vec::new();
                for l in 0..bits.num_layers() {
                    let Some(layer) = bits.layer(l) else { continue };
                    for i in 0..layer.nal_count() {
                        let Some(nal) = layer.nal_unit(i) else {
                            continue;
                        };
                        let nal = strip_start_code(nal);
                        match nal.first().map(|b| b & 0x1f) {
                            Some(7) => *sps = Some(nal.to_vec()),
                            Some(8) => *pps = Some(nal.to_vec()),
                            Some(_) => nals.push(nal.to_vec()),
                            None => {}
                        }
                    }
                }
                if nals.is_empty() {
                    bail!(
                        "the H.264 encoder returned no picture for frame {}",
                        self.frames
                    );
                }
                frames.push((nals, key));
            }
            Encoder::Gif { encoder } => {
                let mut pixels = rgba.to_vec();
                // NeuQuant at speed 10: a good palette at a fraction of the time of speed 1.
                let mut frame = gif::Frame::from_rgba_speed(
                    self.width as u16,
                    self.height as u16,
                    &mut pixels,
                    10,
                );
                // GIF delays are in 1/100 s.
                frame.delay = (100.0 / self.fps as f32).round() as u16;
                encoder
                    .write_frame(&frame)
                    .map_err(|e| anyhow!("GIF encoding: {e}"))?;
            }
        }
        self.frames += 1;
        Ok(())
    }

    /// Writes the file (atomically: a temporary file renamed) and returns its size in bytes.
    pub fn finish(self) -> Result<u64> {
        if self.frames == 0 {
            bail!("a video needs at least one frame");
        }
        let bytes = match self.encoder {
            Encoder::Gif { encoder } => encoder
                .into_inner()
                .map_err(|e| anyhow!("GIF encoding: {e}"))?,
            Encoder::Mp4 {
                frames, sps, pps, ..
            } => mp4_bytes(
                &frames,
                sps.ok_or_else(|| anyhow!("the H.264 encoder wrote no sequence parameter set"))?,
                pps.ok_or_else(|| anyhow!("the H.264 encoder wrote no picture parameter set"))?,
                self.width,
                self.height,
                self.fps,
            )?,
        };
        sim::formats::write_atomic(&self.path, &bytes)
            .with_context(|| format!("{}", self.path.display()))?;
        Ok(bytes.len() as u64)
    }
}

/// An MP4 file of one H.264 track: samples of 4-byte length-prefixed NAL units (AVCC), timescale
/// `1000 fps` so that every frame lasts exactly 1000 ticks.
fn mp4_bytes(
    frames: &[(Vec<Vec<u8>>, bool)],
    sps: Vec<u8>,
    pps: Vec<u8>,
    width: u32,
    height: u32,
    fps: u32,
) -> Result<Vec<u8>> {
    let e = |e: mp4::Error| anyhow!("MP4 container: {e}");
    let timescale = 1000 * fps;
    let config = mp4::Mp4Config {
        major_brand: "isom".parse().map_err(e)?,
        minor_version: 512,
        compatible_brands: vec![
            "isom".parse().map_err(e)?,
            "iso2".parse().map_err(e)?,
            "avc1".parse().map_err(e)?,
            "mp41".parse().map_err(e)?,
        ],
        timescale,
    };
    let mut w = mp4::Mp4Writer::write_start(Cursor::new(Vec::new()), &config).map_err(e)?;
    w.add_track(&mp4::TrackConfig {
        track_type: mp4::TrackType::Video,
        timescale,
        language: "und".into(),
        media_conf: mp4::MediaConfig::AvcConfig(mp4::AvcConfig {
            width: width as u16,
            height: height as u16,
            seq_param_set: sps,
            pic_param_set: pps,
        }),
    })
    .map_err(e)?;
    for (i, (nals, key)) in frames.iter().enumerate() {
        let mut data = Vec::new();
        for n in nals {
            data.extend_from_slice(&(n.len() as u32).to_be_bytes());
            data.extend_from_slice(n);
        }
        w.write_sample(
            1,
            &mp4::Mp4Sample {
                start_time: i as u64 * 1000,
                duration: 1000,
                rendering_offset: 0,
                is_sync: *key,
                bytes: bytes::Bytes::from(data),
            },
        )
        .map_err(e)?;
    }
    w.write_end().map_err(e)?;
    Ok(w.into_writer().into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_rates_and_extensions_are_checked() {
        assert!(check(640, 360, 30).is_ok());
        assert!(check(641, 360, 30).is_err());
        assert!(check(32, 360, 30).is_err());
        assert!(check(640, 360, 0).is_err());
        assert!(check(640, 360, 61).is_err());
        assert!(VideoFormat::of(Path::new("a.avi")).is_err());
        assert_eq!(
            VideoFormat::of(Path::new("a.MP4")).ok(),
            Some(VideoFormat::Mp4)
        );
    }

    #[test]
    fn start_codes_are_removed() {
        assert_eq!(strip_start_code(&[0, 0, 0, 1, 0x67, 9]), &[0x67, 9]);
        assert_eq!(strip_start_code(&[0, 0, 1, 0x68]), &[0x68]);
        assert_eq!(strip_start_code(&[0x65, 1]), &[0x65, 1]);
    }

    #[test]
    fn a_wrong_frame_size_is_refused_and_nothing_is_written() -> Result<()> {
        let dir = std::env::temp_dir().join(format!("physdiff-video-{}", std::process::id()));
        std::fs::create_dir_all(&dir)?;
        for ext in ["mp4", "gif"] {
            let path = dir.join(format!("bad.{ext}"));
            let mut v = VideoWriter::new(&path, 64, 64, 10)?;
            assert!(v.push(&[0u8; 10]).is_err());
            assert!(v.finish().is_err(), "no frames: no file");
            assert!(!path.exists());
        }
        std::fs::remove_dir_all(&dir)?;
        Ok(())
    }
}
