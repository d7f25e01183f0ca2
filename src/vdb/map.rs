//! Transforms on disk (§8): the map type name and its f64 fields.

use glam::{DMat3, DVec3};

use super::bytes::{ByteReader, ByteWriter};
use super::error::VdbError;
use super::format::*;
use crate::grid::{MapKind, Transform};

/// The 15 fields of the scale maps: scale, voxel size, 1/scale, 1/scale², 1/(2·scale).
fn put_scale_fields(out: &mut Vec<u8>, s: DVec3) {
    let inv = DVec3::ONE / s;
    for v in [s, s.abs(), inv, inv * inv, inv * 0.5] {
        v.to_array().iter().for_each(|c| out.put_f64(*c));
    }
}

/// Appends the transform, as the simplest map type that holds it exactly
/// (ScaleTranslateMap rather than ScaleMap, which vdb-rs cannot read).
pub(super) fn write_transform(out: &mut Vec<u8>, t: &Transform) {
    match (t.kind(), t.axis_scale()) {
        (MapKind::UniformScale, Some(s)) => {
            out.put_str(UNIFORM_SCALE_MAP);
            put_scale_fields(out, s);
        }
        (MapKind::UniformScaleTranslate, Some(s)) => {
            out.put_str(UNIFORM_SCALE_TRANSLATE_MAP);
            t.translation()
                .to_array()
                .iter()
                .for_each(|c| out.put_f64(*c));
            put_scale_fields(out, s);
        }
        (MapKind::ScaleTranslate, Some(s)) => {
            out.put_str(SCALE_TRANSLATE_MAP);
            t.translation()
                .to_array()
                .iter()
                .for_each(|c| out.put_f64(*c));
            put_scale_fields(out, s);
        }
        _ => {
            // Row vectors: rows 0..2 are the images of the index axes, row 3 the translation.
            out.put_str(AFFINE_MAP);
            let l = t.linear();
            for (row, w) in [
                (l.x_axis, 0.0),
                (l.y_axis, 0.0),
                (l.z_axis, 0.0),
                (t.translation(), 1.0),
            ] {
                row.to_array().iter().for_each(|c| out.put_f64(*c));
                out.put_f64(w);
            }
        }
    }
}

fn scale_fields(r: &mut ByteReader<'_>) -> Result<DVec3, VdbError> {
    let scale = r.dvec3("map scale")?;
    // Voxel size, inverse scale, its square and half: derived, read past.
    r.take(12 * 8, "map derived fields")?;
    Ok(scale)
}

/// Reads a transform; returns it with the map type name.
pub(super) fn read_transform(r: &mut ByteReader<'_>) -> Result<(Transform, String), VdbError> {
    let at = r.pos();
    let name = r.string("map type")?;
    let t = match name.as_str() {
        UNIFORM_SCALE_MAP | SCALE_MAP => Transform::scale_translate(scale_fields(r)?, DVec3::ZERO),
        UNIFORM_SCALE_TRANSLATE_MAP | SCALE_TRANSLATE_MAP => {
            let translation = r.dvec3("map translation")?;
            Transform::scale_translate(scale_fields(r)?, translation)
        }
        TRANSLATION_MAP => Transform::scale_translate(DVec3::ONE, r.dvec3("map translation")?),
        AFFINE_MAP => {
            let mut m = [0.0f64; 16];
            for v in m.iter_mut() {
                *v = r.f64("affine matrix")?;
            }
            let row = |i: usize| DVec3::new(m[4 * i], m[4 * i + 1], m[4 * i + 2]);
            Transform::affine(DMat3::from_cols(row(0), row(1), row(2)), row(3))
        }
        other => {
            return Err(VdbError::Unsupported {
                offset: at,
                what: format!("map type `{other}`"),
            });
        }
    };
    let l = t.linear();
    let det = l.determinant();
    if !(det.is_finite() && det != 0.0 && t.translation().is_finite()) {
        return Err(VdbError::Invalid {
            offset: at,
            what: format!("{name} is not an invertible finite transform"),
        });
    }
    Ok((t, name))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_kind_round_trips() {
        for (t, name) in [
            (Transform::uniform(0.1), UNIFORM_SCALE_MAP),
            (
                Transform::scale_translate(DVec3::splat(0.1), DVec3::new(1.0, 2.0, 3.0)),
                UNIFORM_SCALE_TRANSLATE_MAP,
            ),
            (
                Transform::scale_translate(DVec3::new(0.1, 0.2, 0.05), DVec3::new(1.0, -2.0, 3.0)),
                SCALE_TRANSLATE_MAP,
            ),
            (
                Transform::affine(DMat3::from_rotation_y(0.4) * 0.5, DVec3::new(1.0, 0.0, 0.0)),
                AFFINE_MAP,
            ),
        ] {
            let mut bytes = Vec::new();
            write_transform(&mut bytes, &t);
            let (back, n) = read_transform(&mut ByteReader::new(&bytes)).unwrap();
            assert_eq!(n, name);
            let p = DVec3::new(3.0, -4.0, 5.0);
            assert!((back.index_to_world(p) - t.index_to_world(p)).length() < 1e-12);
        }
        // The reference's example: UniformScaleMap 0.1 is 5 × (0.1 | 0.1 | 10 | 100 | 5).
        let mut bytes = Vec::new();
        write_transform(&mut bytes, &Transform::uniform(0.1));
        let f = |i: usize| {
            f64::from_le_bytes(
                bytes[4 + 15 + 8 * i..4 + 15 + 8 * i + 8]
                    .try_into()
                    .unwrap(),
            )
        };
        assert_eq!(
            (f(0), f(3), f(6), f(9), f(12)),
            (0.1, 0.1, 10.0, 100.0, 5.0)
        );
    }
}
