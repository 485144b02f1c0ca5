//! The tensors passed between the pointmap network's graphs: encoder outputs kept per
//! photo, `true_shape` inputs, and a photo's descriptor from its tokens.

use super::*;

/// A split graph's encoder outputs of some photos, by view
/// ([`OnnxPointmapNetwork::encode_and_describe`]).
pub struct EncodedViews(pub(super) BTreeMap<usize, Vec<Blob>>);

/// A photo's descriptor from its encoder outputs: the first floating-point one, either
/// tokens `[1, N, C]` (DUSt3R's `feat`) averaged over its N tokens, or a feature map
/// `[1, C, H, W]` averaged over its H × W positions, as a unit vector.
pub(super) fn token_descriptor(
    blobs: &[Blob],
) -> Option<crate::infer::descriptor::PhotoDescriptor> {
    blobs.iter().find_map(|blob| {
        let Blob::F32(shape, data) = blob else {
            return None;
        };
        let size = |d: i64| usize::try_from(d).ok().filter(|&d| d > 0);
        // (positions, channels, whether channels come last).
        let (positions, channels, channels_last) = match shape.as_slice() {
            [1, n, c] | [n, c] => (size(*n)?, size(*c)?, true),
            [1, c, h, w] => (size(*h)? * size(*w)?, size(*c)?, false),
            _ => return None,
        };
        if data.len() != positions * channels {
            return None;
        }
        let mut mean = vec![0f32; channels];
        if channels_last {
            for token in data.chunks_exact(channels) {
                for (m, x) in mean.iter_mut().zip(token) {
                    *m += x / positions as f32;
                }
            }
        } else {
            for (m, plane) in mean.iter_mut().zip(data.chunks_exact(positions)) {
                *m = plane.iter().sum::<f32>() / positions as f32;
            }
        }
        let norm = mean.iter().map(|x| x * x).sum::<f32>().sqrt();
        if !norm.is_finite() {
            return None;
        }
        if norm > 0.0 {
            for x in &mut mean {
                *x /= norm;
            }
        }
        Some(crate::infer::descriptor::PhotoDescriptor(mean))
    })
}

/// A tensor taken out of a run, kept to feed another model.
#[derive(Clone, Debug)]
pub(super) enum Blob {
    F32(Vec<i64>, Vec<f32>),
    I32(Vec<i64>, Vec<i32>),
    I64(Vec<i64>, Vec<i64>),
}

impl Blob {
    /// Concatenates batch-1 blobs (one per photo) along the batch axis; they must agree in
    /// type and in every other dimension.
    pub(super) fn stack(parts: &[&Blob]) -> Result<Blob> {
        fn join<T: Clone>(parts: Vec<(&Vec<i64>, &Vec<T>)>) -> Result<(Vec<i64>, Vec<T>)> {
            let (first, _) = parts
                .first()
                .ok_or_else(|| Error::Invalid("pointmap encoder: nothing to stack".into()))?;
            if parts
                .iter()
                .any(|(s, _)| s.len() != first.len() || s[1..] != first[1..])
            {
                return Err(Error::Invalid(
                    "pointmap encoder: outputs of different sizes per photo".into(),
                ));
            }
            let mut shape = (*first).clone();
            shape[0] = parts.len() as i64;
            Ok((
                shape,
                parts
                    .into_iter()
                    .flat_map(|(_, d)| d.iter().cloned())
                    .collect(),
            ))
        }
        let mismatch =
            || Error::Invalid("pointmap encoder: outputs of different types per photo".into());
        // Each arm collects the parts of the first part's type.
        macro_rules! stack_as {
            ($variant:ident) => {{
                let typed = parts
                    .iter()
                    .map(|p| match p {
                        Blob::$variant(s, d) => Ok((s, d)),
                        _ => Err(mismatch()),
                    })
                    .collect::<Result<Vec<_>>>()?;
                let (s, d) = join(typed)?;
                Ok(Blob::$variant(s, d))
            }};
        }
        match parts.first() {
            Some(Blob::F32(..)) => stack_as!(F32),
            Some(Blob::I32(..)) => stack_as!(I32),
            Some(Blob::I64(..)) => stack_as!(I64),
            None => Err(Error::Invalid("pointmap encoder: nothing to stack".into())),
        }
    }

    pub(super) fn into_input(self) -> Result<SessionInputValue<'static>> {
        let bad = |e: ort::Error| Error::Invalid(format!("building a model input: {e}"));
        Ok(match self {
            Blob::F32(s, d) => Tensor::from_array((s, d)).map_err(bad)?.into(),
            Blob::I32(s, d) => Tensor::from_array((s, d)).map_err(bad)?.into(),
            Blob::I64(s, d) => Tensor::from_array((s, d)).map_err(bad)?.into(),
        })
    }
}

/// `true_shape` of `count` images of `h × w`, in the model's integer type.
pub(super) fn true_shape(ty: TensorElementType, count: usize, h: u32, w: u32) -> Blob {
    let shape = vec![count as i64, 2];
    match ty {
        TensorElementType::Int32 => Blob::I32(shape, [h as i32, w as i32].repeat(count)),
        _ => Blob::I64(shape, [h as i64, w as i64].repeat(count)),
    }
}
