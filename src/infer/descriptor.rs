//! A cheap global descriptor per photo, for choosing which pairs the pointmap network runs
//! on ([`crate::model::PairGraph::Similar`]): computed from the photo's pixels alone, as a
//! place-recognition front end would, never from labels or cameras.
//!
//! The descriptor joins three parts, each L2-normalised and weighted equally: a colour
//! histogram (4 × 4 × 4 RGB bins, soft-assigned, square-rooted: the Hellinger kernel), a
//! histogram of gradient orientations (8 unsigned bins in each cell of a 2 × 2 grid,
//! weighted by gradient magnitude) and a colour layout (the mean colour of each cell of a
//! 6 × 4 grid). The photo is first shrunk to [`THUMBNAIL_WIDTH`] pixels across, so the
//! cost is a few milliseconds a photo whatever its size.
//!
//! [`similarities`] compares a set of descriptors after removing their mean, so what every
//! photo of a room shares (the wall colour, the ceiling) does not make them all alike.

use image::RgbImage;

/// Width, pixels, of the thumbnail the descriptor is computed on (height keeps the aspect).
pub const THUMBNAIL_WIDTH: u32 = 96;
const COLOUR_BINS: usize = 4;
const ORIENTATION_BINS: usize = 8;
const ORIENTATION_CELLS: (usize, usize) = (2, 2);
const LAYOUT_CELLS: (usize, usize) = (6, 4);

/// One photo's descriptor: a unit vector (or all zeros for an empty photo).
#[derive(Clone, Debug, PartialEq)]
pub struct PhotoDescriptor(pub Vec<f32>);

/// The descriptor of `photo` (any size; an empty photo gives zeros).
pub fn describe_photo(photo: &RgbImage) -> PhotoDescriptor {
    let length = COLOUR_BINS.pow(3)
        + ORIENTATION_BINS * ORIENTATION_CELLS.0 * ORIENTATION_CELLS.1
        + 3 * LAYOUT_CELLS.0 * LAYOUT_CELLS.1;
    if photo.width() == 0 || photo.height() == 0 {
        return PhotoDescriptor(vec![0.0; length]);
    }
    let width = THUMBNAIL_WIDTH.min(photo.width());
    let height = ((photo.height() as f64 * width as f64 / photo.width() as f64).round() as u32)
        .clamp(1, photo.height());
    let small =
        image::imageops::resize(photo, width, height, image::imageops::FilterType::Triangle);
    let (w, h) = (width as usize, height as usize);
    let rgb = |x: usize, y: usize| -> [f32; 3] {
        let p = small.get_pixel(x as u32, y as u32).0;
        [
            p[0] as f32 / 255.0,
            p[1] as f32 / 255.0,
            p[2] as f32 / 255.0,
        ]
    };
    // Colour histogram, each channel's weight split between its two nearest bins.
    let mut colour = vec![0f32; COLOUR_BINS.pow(3)];
    let soft = |v: f32| -> [(usize, f32); 2] {
        let t = (v * COLOUR_BINS as f32 - 0.5).clamp(0.0, (COLOUR_BINS - 1) as f32);
        let low = (t.floor() as usize).min(COLOUR_BINS - 1);
        let high = (low + 1).min(COLOUR_BINS - 1);
        let f = t - low as f32;
        [(low, 1.0 - f), (high, f)]
    };
    // Orientation histograms and colour layout.
    let mut orientation = vec![0f32; ORIENTATION_BINS * ORIENTATION_CELLS.0 * ORIENTATION_CELLS.1];
    let mut layout = vec![0f32; 3 * LAYOUT_CELLS.0 * LAYOUT_CELLS.1];
    let mut layout_count = vec![0f32; LAYOUT_CELLS.0 * LAYOUT_CELLS.1];
    let grey = |x: usize, y: usize| {
        let [r, g, b] = rgb(x, y);
        0.299 * r + 0.587 * g + 0.114 * b
    };
    for y in 0..h {
        for x in 0..w {
            let c = rgb(x, y);
            for (r, wr) in soft(c[0]) {
                for (g, wg) in soft(c[1]) {
                    for (b, wb) in soft(c[2]) {
                        colour[(r * COLOUR_BINS + g) * COLOUR_BINS + b] += wr * wg * wb;
                    }
                }
            }
            let cell = (y * LAYOUT_CELLS.1 / h) * LAYOUT_CELLS.0 + x * LAYOUT_CELLS.0 / w;
            for k in 0..3 {
                layout[3 * cell + k] += c[k];
            }
            layout_count[cell] += 1.0;
            if x > 0 && y > 0 && x + 1 < w && y + 1 < h {
                let gx = grey(x + 1, y) - grey(x - 1, y);
                let gy = grey(x, y + 1) - grey(x, y - 1);
                let magnitude = (gx * gx + gy * gy).sqrt();
                if magnitude > 0.0 {
                    let angle = gy.atan2(gx).rem_euclid(std::f32::consts::PI);
                    let bin = ((angle / std::f32::consts::PI * ORIENTATION_BINS as f32) as usize)
                        .min(ORIENTATION_BINS - 1);
                    let cell = (y * ORIENTATION_CELLS.1 / h) * ORIENTATION_CELLS.0
                        + x * ORIENTATION_CELLS.0 / w;
                    orientation[cell * ORIENTATION_BINS + bin] += magnitude;
                }
            }
        }
    }
    for v in &mut colour {
        *v = v.sqrt();
    }
    for (cell, count) in layout_count.iter().enumerate() {
        for k in 0..3 {
            layout[3 * cell + k] /= count.max(1.0);
        }
    }
    let mut out = Vec::with_capacity(length);
    for mut part in [colour, orientation, layout] {
        normalise(&mut part);
        out.extend(part);
    }
    normalise(&mut out);
    PhotoDescriptor(out)
}

fn normalise(v: &mut [f32]) {
    let norm = v.iter().map(|x| x * x).sum::<f32>().sqrt();
    if norm > 0.0 {
        for x in v {
            *x /= norm;
        }
    }
}

/// The cosine similarity of every pair of descriptors after removing their mean, row-major
/// `n × n`, in `[-1, 1]` (1 on the diagonal). Descriptors of different lengths are refused.
pub fn similarities(descriptors: &[PhotoDescriptor]) -> crate::Result<Vec<f32>> {
    let n = descriptors.len();
    let Some(first) = descriptors.first() else {
        return Ok(Vec::new());
    };
    let length = first.0.len();
    if let Some((v, d)) = descriptors
        .iter()
        .enumerate()
        .find(|(_, d)| d.0.len() != length)
    {
        return Err(crate::Error::Invalid(format!(
            "photo {v}: its descriptor has {} values, photo 0's {length}",
            d.0.len()
        )));
    }
    let mut mean = vec![0f32; length];
    for d in descriptors {
        for (m, x) in mean.iter_mut().zip(&d.0) {
            *m += x / n as f32;
        }
    }
    let centred: Vec<Vec<f32>> = descriptors
        .iter()
        .map(|d| {
            let mut c: Vec<f32> = d.0.iter().zip(&mean).map(|(x, m)| x - m).collect();
            normalise(&mut c);
            c
        })
        .collect();
    let mut out = vec![0f32; n * n];
    for i in 0..n {
        out[i * n + i] = 1.0;
        for j in i + 1..n {
            let s: f32 = centred[i].iter().zip(&centred[j]).map(|(a, b)| a * b).sum();
            out[i * n + j] = s;
            out[j * n + i] = s;
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn striped(width: u32, height: u32, colour: [u8; 3], vertical: bool) -> RgbImage {
        RgbImage::from_fn(width, height, |x, y| {
            let on = if vertical {
                x / 8 % 2 == 0
            } else {
                y / 8 % 2 == 0
            };
            if on {
                image::Rgb(colour)
            } else {
                image::Rgb([20, 20, 20])
            }
        })
    }

    #[test]
    fn a_photo_is_most_like_itself_and_its_resized_copy() {
        let a = striped(320, 240, [200, 40, 40], true);
        let a_small = image::imageops::resize(&a, 160, 120, image::imageops::FilterType::Triangle);
        let b = striped(320, 240, [40, 200, 40], false);
        let c = striped(320, 240, [40, 40, 200], true);
        let descriptors: Vec<_> = [&a, &a_small, &b, &c].map(describe_photo).to_vec();
        for d in &descriptors {
            let norm: f32 = d.0.iter().map(|x| x * x).sum::<f32>().sqrt();
            assert!((norm - 1.0).abs() < 1e-4, "unit length, got {norm}");
        }
        let s = similarities(&descriptors).unwrap();
        assert!(s[1] > 0.9, "a and its half-size copy: {}", s[1]);
        assert!(s[1] > s[2] && s[1] > s[3], "{:?}", &s[..4]);
    }

    #[test]
    fn empty_photos_and_mismatched_lengths() {
        let empty = describe_photo(&RgbImage::new(0, 0));
        assert!(empty.0.iter().all(|x| *x == 0.0));
        let bad = similarities(&[empty, PhotoDescriptor(vec![1.0])]).unwrap_err();
        assert!(bad.to_string().contains("photo 1"), "{bad}");
    }
}
