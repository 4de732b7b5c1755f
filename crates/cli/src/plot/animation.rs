//! Animated GIFs of side views. The frames are rendered in parallel (rayon), a chunk at a
//! time, into one fixed palette (a colour cube, a grey ramp and the pictures' own colours: no
//! per-frame colour quantisation), each frame reduced to the rectangle that changed since the
//! previous one with the unchanged pixels transparent, and compressed in parallel; only the
//! writing is sequential.

use std::io::Write;
use std::path::Path;

use plotters::prelude::*;
use rayon::prelude::*;

use super::view::{FAR_PART, FORCE, LIFTED, PART, ViewPicture, WHEEL};
use super::{FRAME, Picture, draw_err};

/// Frames rendered at a time (bounds the memory: a frame is 1.2 MB as RGB).
const CHUNK: usize = 24;
/// The transparent index of the palette.
const CLEAR: u8 = 255;
/// Levels of the colour cube per channel.
const LEVELS: usize = 6;
/// Steps of the grey ramp (black and white are in the cube).
const GREYS: usize = 30;
/// The pictures' own colours, kept exact.
const OWN: [RGBColor; 8] = [
    PART,
    FAR_PART,
    WHEEL,
    LIFTED,
    FORCE,
    FRAME,
    RGBColor(120, 90, 50),
    RGBColor(200, 175, 140),
];

/// The palette: `LEVELS^3` cube colours, the grey ramp, the own colours, padded to 256 with the
/// transparent entry last.
fn palette() -> Vec<u8> {
    let step = 255 / (LEVELS - 1);
    let mut p = Vec::with_capacity(768);
    for r in 0..LEVELS {
        for g in 0..LEVELS {
            for b in 0..LEVELS {
                p.extend([(r * step) as u8, (g * step) as u8, (b * step) as u8]);
            }
        }
    }
    for k in 1..=GREYS {
        let v = (k * 255 / (GREYS + 1)) as u8;
        p.extend([v, v, v]);
    }
    for c in OWN {
        p.extend([c.0, c.1, c.2]);
    }
    p.resize(768, 255);
    p
}

/// The palette index nearest `(r, g, b)`: an own colour when close, a grey for a grey, else
/// the cube's.
fn index(r: u8, g: u8, b: u8) -> u8 {
    let cube = LEVELS * LEVELS * LEVELS;
    for (k, c) in OWN.iter().enumerate() {
        let d = |a: u8, b: u8| (i32::from(a) - i32::from(b)).pow(2);
        if d(r, c.0) + d(g, c.1) + d(b, c.2) <= 3 * 12 * 12 {
            return (cube + GREYS + k) as u8;
        }
    }
    let (lo, hi) = (r.min(g).min(b), r.max(g).max(b));
    if hi - lo <= 10 {
        let mean = (u32::from(r) + u32::from(g) + u32::from(b)) / 3;
        let k = ((mean as usize * (GREYS + 1) + 127) / 255).min(GREYS + 1);
        return match k {
            0 => 0,
            k if k > GREYS => (cube - 1) as u8,
            k => (cube + k - 1) as u8,
        };
    }
    let level = |v: u8| (usize::from(v) * (LEVELS - 1) + 127) / 255;
    (level(r) * LEVELS * LEVELS + level(g) * LEVELS + level(b)) as u8
}

/// Renders `view` into palette indices, `w * h` of them.
fn render(view: &ViewPicture<'_>, (w, h): (u32, u32)) -> Result<Vec<u8>, String> {
    let mut rgb = vec![0u8; 3 * w as usize * h as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        view.draw(&root)?;
        root.present().map_err(draw_err)?;
    }
    Ok(rgb
        .chunks_exact(3)
        .map(|p| index(p[0], p[1], p[2]))
        .collect())
}

/// Frame `cur` as a GIF frame over `prev`: the rectangle of changed pixels, the unchanged
/// ones in it transparent, compressed.
fn frame(cur: &[u8], prev: Option<&[u8]>, (w, h): (u32, u32), delay: u16) -> gif::Frame<'static> {
    let (w, h) = (w as usize, h as usize);
    let changed = |i: usize| prev.is_none_or(|p| p[i] != cur[i]);
    let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
    for y in 0..h {
        for x in 0..w {
            if changed(y * w + x) {
                x0 = x0.min(x);
                x1 = x1.max(x + 1);
                y0 = y0.min(y);
                y1 = y1.max(y + 1);
            }
        }
    }
    if x0 >= x1 {
        // Nothing changed: one transparent pixel carries the delay.
        (x0, y0, x1, y1) = (0, 0, 1, 1);
    }
    let mut pixels = Vec::with_capacity((x1 - x0) * (y1 - y0));
    for y in y0..y1 {
        for x in x0..x1 {
            let i = y * w + x;
            pixels.push(if changed(i) { cur[i] } else { CLEAR });
        }
    }
    // The sizes fit: a picture is at most a few thousand pixels wide.
    let mut f = gif::Frame::from_indexed_pixels(
        (x1 - x0) as u16,
        (y1 - y0) as u16,
        &pixels,
        prev.map(|_| CLEAR),
    );
    f.left = x0 as u16;
    f.top = y0 as u16;
    f.delay = delay;
    f.dispose = gif::DisposalMethod::Keep;
    f.make_lzw_pre_encoded();
    f
}

/// Writes `views` as an animated GIF to `path`, `delay_ms` between frames; `tick` is called
/// once per frame rendered (from any thread).
pub(super) fn write_gif(
    views: &[ViewPicture<'_>],
    path: &Path,
    delay_ms: u32,
    tick: &(dyn Fn() + Sync),
) -> Result<(), String> {
    let Some(first) = views.first() else {
        return Err("the animation has no frame".into());
    };
    let size = first.size();
    let (w, h) = (
        u16::try_from(size.0).map_err(|_| "the picture is too wide for a GIF")?,
        u16::try_from(size.1).map_err(|_| "the picture is too high for a GIF")?,
    );
    let delay = u16::try_from(delay_ms.div_ceil(10)).unwrap_or(u16::MAX);
    let file = std::fs::OpenOptions::new()
        .write(true)
        .truncate(true)
        .open(path)
        .map_err(|e| e.to_string())?;
    let mut encoder = gif::Encoder::new(std::io::BufWriter::new(file), w, h, &palette())
        .map_err(|e| e.to_string())?;
    encoder
        .set_repeat(gif::Repeat::Infinite)
        .map_err(|e| e.to_string())?;
    let mut last: Option<Vec<u8>> = None;
    for chunk in views.chunks(CHUNK) {
        let indexed = chunk
            .par_iter()
            .map(|v| {
                let r = render(v, size);
                tick();
                r
            })
            .collect::<Result<Vec<_>, _>>()?;
        let frames: Vec<gif::Frame<'static>> = (0..indexed.len())
            .into_par_iter()
            .map(|k| {
                let prev = match k {
                    0 => last.as_deref(),
                    k => Some(indexed[k - 1].as_slice()),
                };
                frame(&indexed[k], prev, size, delay)
            })
            .collect();
        for f in &frames {
            encoder
                .write_lzw_pre_encoded_frame(f)
                .map_err(|e| e.to_string())?;
        }
        last = indexed.into_iter().last();
    }
    let mut out = encoder.into_inner().map_err(|e| e.to_string())?;
    out.flush().map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plot_palette_keeps_the_pictures_colours_and_greys() {
        let p = palette();
        assert_eq!(p.len(), 768);
        let rgb = |i: u8| {
            let i = 3 * usize::from(i);
            (p[i], p[i + 1], p[i + 2])
        };
        assert_eq!(rgb(index(255, 255, 255)), (255, 255, 255));
        assert_eq!(rgb(index(0, 0, 0)), (0, 0, 0));
        assert_eq!(
            rgb(index(WHEEL.0, WHEEL.1, WHEEL.2)),
            (WHEEL.0, WHEEL.1, WHEEL.2)
        );
        let (r, g, b) = rgb(index(128, 129, 127));
        assert!(r == g && g == b && (i32::from(r) - 128).abs() <= 5);
        assert_ne!(index(10, 200, 10), CLEAR);
    }

    #[test]
    fn plot_frames_keep_only_what_changed() {
        let size = (4, 3);
        let a = vec![1u8; 12];
        let mut b = a.clone();
        b[5] = 7;
        let f = frame(&b, Some(&a), size, 8);
        assert_eq!((f.left, f.top, f.width, f.height), (1, 1, 1, 1));
        assert_eq!(f.transparent, Some(CLEAR));
        let same = frame(&a, Some(&a), size, 8);
        assert_eq!((same.width, same.height), (1, 1));
        let full = frame(&a, None, size, 8);
        assert_eq!((full.width, full.height, full.transparent), (4, 3, None));
    }
}
