//! EXT_meshopt_compression's filters, undone in place on decoded vertex data: OCTAHEDRAL
//! (unit vectors as two 8- or 16-bit octahedral coordinates), QUATERNION (unit quaternions as
//! three 16-bit components plus the dropped one's index) and EXPONENTIAL (floats as a 24-bit
//! mantissa and an 8-bit exponent). The arithmetic follows the spec's reference decoders in
//! `f32`, so results match meshoptimizer's scalar code.

/// A filter named by a compressed buffer view.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Filter {
    None,
    Octahedral,
    Quaternion,
    Exponential,
}

impl Filter {
    /// The name the extension uses, e.g. `OCTAHEDRAL`.
    pub fn name(self) -> &'static str {
        match self {
            Self::None => "NONE",
            Self::Octahedral => "OCTAHEDRAL",
            Self::Quaternion => "QUATERNION",
            Self::Exponential => "EXPONENTIAL",
        }
    }
}

/// The strides each filter allows (the decoder works on whole elements of that size).
pub(super) fn check_stride(filter: Filter, stride: usize) -> Result<(), String> {
    let ok = match filter {
        Filter::None => true,
        Filter::Octahedral => stride == 4 || stride == 8,
        Filter::Quaternion => stride == 8,
        Filter::Exponential => stride > 0 && stride.is_multiple_of(4),
    };
    if ok {
        Ok(())
    } else {
        Err(format!("uses filter {} with byteStride {stride}, which it does not allow", filter.name()))
    }
}

/// Undoes `filter` on `data`, elements of `stride` bytes; a trailing partial element is left
/// as it is. The stride must have passed [`check_stride`].
pub(super) fn apply(filter: Filter, data: &mut [u8], stride: usize) {
    match (filter, stride) {
        (Filter::None, _) => {}
        (Filter::Octahedral, 4) => data.chunks_exact_mut(4).for_each(octahedral_8),
        (Filter::Octahedral, _) => data.chunks_exact_mut(8).for_each(octahedral_16),
        (Filter::Quaternion, _) => data.chunks_exact_mut(8).for_each(quaternion),
        (Filter::Exponential, _) => data.chunks_exact_mut(4).for_each(exponential),
    }
}

/// Rounds half away from zero and converts as C's `int(x)` does for in-range values (Rust's
/// `as` saturates, and NaN gives 0, where C is undefined).
#[allow(clippy::cast_possible_truncation, reason = "the value is a rounded, scaled unit component")]
fn round_to_int(value: f32) -> i32 {
    (value + if value >= 0.0 { 0.5 } else { -0.5 }) as i32
}

/// Octahedral decoding of (x, y, z-encodes-one, w) with components of `max` full scale.
fn octahedral(x: f32, y: f32, one: f32, max: f32) -> [i32; 3] {
    let (mut x, mut y) = (x, y);
    let z = one - x.abs() - y.abs();
    // Fix up the coordinates of the lower hemisphere.
    let t = z.min(0.0);
    x += if x >= 0.0 { t } else { -t };
    y += if y >= 0.0 { t } else { -t };
    let scale = max / (x * x + y * y + z * z).sqrt();
    [round_to_int(x * scale), round_to_int(y * scale), round_to_int(z * scale)]
}

fn octahedral_8(element: &mut [u8]) {
    let c = |i: usize| f32::from(element.get(i).map_or(0, |&b| b.cast_signed()));
    let decoded = octahedral(c(0), c(1), c(2), 127.0);
    for (slot, value) in element.iter_mut().zip(decoded) {
        #[allow(clippy::cast_possible_truncation, reason = "C's conversion to int8_t keeps the low byte")]
        let byte = value as i8;
        *slot = byte.cast_unsigned();
    }
}

fn read_i16(element: &[u8], i: usize) -> i16 {
    let at = i * 2;
    element.get(at..at + 2).map_or(0, |b| i16::from_le_bytes([b[0], b[1]]))
}

fn write_i16(element: &mut [u8], i: usize, value: i32) {
    let at = i * 2;
    if let Some(slot) = element.get_mut(at..at + 2) {
        #[allow(clippy::cast_possible_truncation, reason = "C's conversion to int16_t keeps the low bits")]
        slot.copy_from_slice(&(value as i16).to_le_bytes());
    }
}

fn octahedral_16(element: &mut [u8]) {
    let c = |i: usize| f32::from(read_i16(element, i));
    let decoded = octahedral(c(0), c(1), c(2), 32767.0);
    for (i, value) in decoded.into_iter().enumerate() {
        write_i16(element, i, value);
    }
}

fn quaternion(element: &mut [u8]) {
    let last = read_i16(element, 3);
    // The fourth component holds the scale in its high bits and the dropped component's index
    // in its low two bits.
    let scale = std::f32::consts::FRAC_1_SQRT_2 / f32::from(last | 3);
    let [x, y, z] = [0, 1, 2].map(|i| f32::from(read_i16(element, i)) * scale);
    let w = (1.0 - x * x - y * y - z * z).max(0.0).sqrt();
    let dropped = usize::from(last.cast_unsigned() & 3);
    let values = [round_to_int(x * 32767.0), round_to_int(y * 32767.0), round_to_int(z * 32767.0)];
    for (k, value) in values.into_iter().enumerate() {
        write_i16(element, (dropped + 1 + k) & 3, value);
    }
    write_i16(element, dropped, round_to_int(w * 32767.0));
}

fn exponential(element: &mut [u8]) {
    let Ok(bytes) = <[u8; 4]>::try_from(&*element) else { return };
    let v = u32::from_le_bytes(bytes);
    let mantissa = (v << 8).cast_signed() >> 8;
    let exponent = v.cast_signed() >> 24;
    // ldexp(mantissa, exponent), exact in f64 and rounded once to f32.
    #[allow(clippy::cast_possible_truncation, reason = "the spec's result is an f32")]
    let value = (f64::from(mantissa) * 2f64.powi(exponent)) as f32;
    element.copy_from_slice(&value.to_le_bytes());
}

#[cfg(test)]
mod tests {
    use super::*;

    fn i16s(values: [i16; 4]) -> Vec<u8> {
        values.iter().flat_map(|v| v.to_le_bytes()).collect()
    }

    fn to_i16s(bytes: &[u8]) -> Vec<i16> {
        bytes.chunks_exact(2).map(|b| i16::from_le_bytes([b[0], b[1]])).collect()
    }

    /// The spec's octahedral encoding of a unit vector into `bits`-bit components.
    fn encode_octahedral(v: [f32; 3], bits: u32) -> [i32; 3] {
        let max = ((1 << (bits - 1)) - 1) as f32;
        let n = v[0].abs() + v[1].abs() + v[2].abs();
        let (mut x, mut y) = (v[0] / n, v[1] / n);
        if v[2] < 0.0 {
            let (ox, oy) = (x, y);
            x = (1.0 - oy.abs()) * if ox >= 0.0 { 1.0 } else { -1.0 };
            y = (1.0 - ox.abs()) * if oy >= 0.0 { 1.0 } else { -1.0 };
        }
        [round_to_int(x * max), round_to_int(y * max), max as i32]
    }

    #[test]
    fn octahedral_decodes_unit_vectors() {
        let vectors = [[0.0, 0.0, 1.0], [0.0, 0.0, -1.0], [0.6, -0.8, 0.0], [0.48, 0.6, -0.64], [-1.0, 0.0, 0.0]];
        for v in vectors {
            let [x, y, z] = encode_octahedral(v, 16);
            let mut data = i16s([x as i16, y as i16, z as i16, 1234]);
            apply(Filter::Octahedral, &mut data, 8);
            let out = to_i16s(&data);
            for (k, &expected) in v.iter().enumerate() {
                assert!((f32::from(out[k]) / 32767.0 - expected).abs() < 1e-3, "{v:?} -> {out:?}");
            }
            assert_eq!(out[3], 1234, "the fourth component is kept");

            let [x, y, z] = encode_octahedral(v, 8);
            let mut data: Vec<u8> = [x, y, z, -5].iter().map(|&c| (c as i8).cast_unsigned()).collect();
            apply(Filter::Octahedral, &mut data, 4);
            for (k, &expected) in v.iter().enumerate() {
                let got = f32::from(data[k].cast_signed()) / 127.0;
                assert!((got - expected).abs() < 0.02, "{v:?} -> {data:?}");
            }
            assert_eq!(data[3].cast_signed(), -5);
        }
    }

    #[test]
    fn quaternion_restores_the_dropped_component() {
        // (x, y, z, w) = (0.5, -0.5, 0.5, 0.5) with w dropped (index 3): the stored components
        // are the next three in order, scaled by sqrt(2) into the 16-bit range of `scale`.
        let scale: i16 = 32_763; // any value; its low two bits are overwritten below
        let component = |q: f32| (q * std::f32::consts::SQRT_2 * f32::from(scale | 3)).round() as i16;
        let dropped = 3_i16;
        let stored = [component(0.5), component(-0.5), component(0.5), (scale & !3) | dropped];
        let mut data = i16s(stored);
        apply(Filter::Quaternion, &mut data, 8);
        let out = to_i16s(&data);
        // Output order: index (dropped+1)&3 = 0 gets the first stored value, ..., index 3 gets w.
        let expected = [0.5, -0.5, 0.5, 0.5];
        for (k, e) in expected.iter().enumerate() {
            assert!((f32::from(out[k]) / 32767.0 - e).abs() < 1e-3, "{out:?}");
        }
        // Dropping index 1 rotates the order: stored x goes to 2, y to 3, z to 0, w to 1.
        let mut data = i16s([component(0.5), component(0.5), component(-0.5), (scale & !3) | 1]);
        apply(Filter::Quaternion, &mut data, 8);
        let out = to_i16s(&data);
        for (k, e) in [-0.5, 0.5, 0.5, 0.5].iter().enumerate() {
            assert!((f32::from(out[k]) / 32767.0 - e).abs() < 1e-3, "{out:?}");
        }
    }

    #[test]
    fn exponential_is_mantissa_times_two_to_the_exponent() {
        let encode = |mantissa: i32, exponent: i8| -> [u8; 4] {
            ((u32::from(exponent.cast_unsigned()) << 24) | (mantissa.cast_unsigned() & 0x00ff_ffff)).to_le_bytes()
        };
        let cases = [(3, -2, 0.75_f32), (-5, 1, -10.0), (0, 100, 0.0), (8_388_607, -23, 8_388_607.0 / 8_388_608.0)];
        let mut data: Vec<u8> = cases.iter().flat_map(|&(m, e, _)| encode(m, e)).collect();
        apply(Filter::Exponential, &mut data, 8);
        let out: Vec<f32> = data.chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect();
        let expected: Vec<f32> = cases.iter().map(|c| c.2).collect();
        assert_eq!(out, expected);
    }

    #[test]
    fn strides_are_checked_and_bad_values_do_not_panic() {
        assert!(check_stride(Filter::Octahedral, 12).is_err());
        assert!(check_stride(Filter::Quaternion, 4).is_err());
        assert!(check_stride(Filter::Exponential, 6).is_err());
        assert!(check_stride(Filter::Exponential, 12).is_ok());
        // Zero vectors (0/0 in the octahedral filter) and extreme exponents give values, not panics.
        let mut zeros = vec![0_u8; 16];
        apply(Filter::Octahedral, &mut zeros, 8);
        apply(Filter::Quaternion, &mut zeros, 8);
        let mut extreme = vec![0xff_u8; 14];
        apply(Filter::Octahedral, &mut extreme, 4);
        apply(Filter::Exponential, &mut extreme, 4);
        assert_eq!(extreme.get(12..), Some(&[0xff_u8, 0xff][..]), "a partial element is left alone");
    }
}
