//! CSV text of float64 tables for the co-simulation traces (`python/dlpm_cosim/csvfast.py`
//! calls it through ctypes; its numpy formatter is the fallback when this library is not
//! built, and a test asserts the two write the same bytes).
//!
//! Format, per value: 9 significant digits as `[-]d[.dddddddd]e±XX` with the mantissa's
//! trailing zeros dropped, `0` for ±0; values comma separated, rows ended by `\n`. The digits are
//! found as numpy's formatter finds them, with the same floating-point operations (e from
//! ⌊log10 |v|⌋, corrected once; the mantissa rint(|v|·10^(8−e)) with 10^k from the C library's
//! `pow`, as Python's `10.0**k`), so the text is byte for byte the fallback's. The value it
//! parses back to is the nearest 9-digit decimal except within ~1e-7 of a unit of the 9th digit
//! from a tie.
//!
//! Speed: 1.7 µs per trace row of 63 values (27 ns a value) on a 2-core AMD EPYC VM, against
//! about 150 ns a value for the numpy formatter (docs/engineering/performance.md). The digits go out two at
//! a time and rows are walked as rows: a division per value to find the row's end cost a
//! quarter of the time.

use std::sync::OnceLock;

/// Longest text of one value plus its separator: `-d.dddddddde-XXX,`.
pub const MAX_BYTES_PER_VALUE: usize = 17;

/// Magnitudes outside [1e-290, 1e290] (and non-finite values) are left to the caller's general
/// formatter, as numpy's does.
const MIN_ABS: f64 = 1e-290;
const MAX_ABS: f64 = 1e290;

/// 10^k for k = −308..=300 at index k + 308, from `pow` (Python's `10.0**k`: not always the
/// correctly rounded value, e.g. 10^23, but the same as the fallback's table).
fn powers_of_ten() -> &'static [f64; 609] {
    static P: OnceLock<[f64; 609]> = OnceLock::new();
    P.get_or_init(|| {
        let mut p = [0.0; 609];
        for (i, v) in p.iter_mut().enumerate() {
            *v = 10f64.powf(i as f64 - 308.0);
        }
        p
    })
}

/// "00", "01", …, "99": the decimal digits of 0..100, two bytes each.
const DIGIT_PAIRS: [u8; 200] = {
    let mut t = [0u8; 200];
    let mut i = 0;
    while i < 100 {
        t[2 * i] = b'0' + (i / 10) as u8;
        t[2 * i + 1] = b'0' + (i % 10) as u8;
        i += 1;
    }
    t
};

/// Appends one value (no separator) to `out`; `None` for a value left to the caller.
fn put(v: f64, p10: &[f64; 609], out: &mut [u8]) -> Option<usize> {
    if v == 0.0 {
        out[0] = b'0';
        return Some(1);
    }
    let av = v.abs();
    if !(MIN_ABS..=MAX_ABS).contains(&av) {
        return None; // also NaN
    }
    // ⌊log10 |v|⌋ from the binary exponent: right or one low (log10 of the binary mantissa is
    // in [0, 0.302)); then up until the 9-digit mantissa is below 1e9. That ends at the same
    // (e, mantissa) as numpy's ⌊log10⌋ and one correction: for a given |v| only one e gives a
    // mantissa in [1e8, 1e9) except where rounding carries to 1e9, and both step up there.
    // (78913 / 2^18 ≈ log10 2, the integer form of Ryu; the baseline x86-64 target has no
    // rounding instruction, so `floor` and `round_ties_even` would be library calls.)
    let binary_exponent = ((av.to_bits() >> 52) as i32) - 1023;
    let mut e = (binary_exponent * 78913) >> 18;
    // rint for 0 <= x < 2^52 in the default round-to-nearest-even mode: the mantissa is < 1e10
    let rint = |x: f64| (x + 4503599627370496.0) - 4503599627370496.0;
    let scaled = |e: i32| rint(av * p10[(308 + 8 - e) as usize]);
    let mut mant = scaled(e);
    while mant >= 1e9 {
        e += 1;
        mant = scaled(e);
    }
    if mant < 1e8 {
        // the integer log10 2 is a little low, so for a negative binary exponent the
        // estimate can be one high
        e -= 1;
        mant = scaled(e);
    }
    let q = mant as u32;
    let mut n = 0;
    if v < 0.0 {
        out[n] = b'-';
        n += 1;
    }
    let lead = q / 100_000_000;
    out[n] = b'0' + lead as u8;
    n += 1;
    let rest = q - lead * 100_000_000;
    if rest != 0 {
        out[n] = b'.';
        // all 8 digits, two at a time (the bytes past the last non-zero digit are overwritten
        // by what follows: `out` holds MAX_BYTES_PER_VALUE per value)
        let (hi, lo) = (rest / 10_000, rest % 10_000);
        for (k, pair) in [hi / 100, hi % 100, lo / 100, lo % 100]
            .into_iter()
            .enumerate()
        {
            let i = 2 * pair as usize;
            out[n + 1 + 2 * k..n + 3 + 2 * k].copy_from_slice(&DIGIT_PAIRS[i..i + 2]);
        }
        let mut len = 8;
        let mut r = rest;
        while r.is_multiple_of(10) {
            r /= 10;
            len -= 1;
        }
        n += 1 + len;
    }
    out[n] = b'e';
    out[n + 1] = if e < 0 { b'-' } else { b'+' };
    n += 2;
    let ae = e.unsigned_abs();
    if ae >= 100 {
        out[n] = b'0' + (ae / 100) as u8;
        n += 1;
    }
    let i = 2 * (ae % 100) as usize;
    out[n..n + 2].copy_from_slice(&DIGIT_PAIRS[i..i + 2]);
    Some(n + 2)
}

/// CSV text of the row-major table `data` with `cols` columns into `out` (at least
/// `data.len() · MAX_BYTES_PER_VALUE` bytes). Returns the bytes written, or the index of the
/// first value left to the caller (non-finite, or magnitude outside [1e-290, 1e290]). Panics
/// if `cols` is 0 or does not divide `data.len()`, or `out` is too short (the C entry point
/// checks these first).
pub fn format_rows(data: &[f64], cols: usize, out: &mut [u8]) -> Result<usize, usize> {
    assert!(
        cols > 0
            && data.len().is_multiple_of(cols)
            && out.len() >= data.len() * MAX_BYTES_PER_VALUE
    );
    let p10 = powers_of_ten();
    let mut n = 0;
    // row by row: no division per value to find the row's end
    for (r, row) in data.chunks_exact(cols).enumerate() {
        for (c, &v) in row.iter().enumerate() {
            n += put(v, p10, &mut out[n..]).ok_or(r * cols + c)?;
            out[n] = b',';
            n += 1;
        }
        out[n - 1] = b'\n';
    }
    Ok(n)
}

/// C entry point of [`format_rows`]: `n` values at `data`, `cols` per row, into `out` of `cap`
/// bytes. Returns the bytes written; −1 when a value is left to the caller's general formatter;
/// −2 on bad arguments (null pointers, `cols` 0 or not dividing `n`, `cap` below
/// `n · MAX_BYTES_PER_VALUE`). Never unwinds into the caller.
///
/// # Safety
/// `data` must point to `n` readable f64 and `out` to `cap` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn trace_csv_format_rows(
    data: *const f64,
    n: usize,
    cols: usize,
    out: *mut u8,
    cap: usize,
) -> i64 {
    if data.is_null()
        || out.is_null()
        || cols == 0
        || !n.is_multiple_of(cols)
        || n.checked_mul(MAX_BYTES_PER_VALUE)
            .is_none_or(|need| cap < need)
    {
        return -2;
    }
    // SAFETY: the caller guarantees the extents; checked non-null above.
    let (data, out) = unsafe {
        (
            std::slice::from_raw_parts(data, n),
            std::slice::from_raw_parts_mut(out, cap),
        )
    };
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        format_rows(data, cols, out)
    })) {
        Ok(Ok(written)) => written as i64,
        Ok(Err(_)) => -1,
        Err(_) => -2,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn text(data: &[f64], cols: usize) -> Result<String, usize> {
        let mut out = vec![0u8; data.len() * MAX_BYTES_PER_VALUE];
        let n = format_rows(data, cols, &mut out)?;
        Ok(String::from_utf8(out[..n].to_vec()).unwrap())
    }

    #[test]
    fn values_are_written_with_nine_significant_digits_and_trailing_zeros_dropped() {
        let t = text(
            &[
                0.0,
                -0.0,
                1.0,
                -2.5,
                7.80866963e-3,
                123456789.0,
                1e-300 * 1e10,
                9.9999999996e5,
                1e23,
                1e100,
            ],
            5,
        )
        .unwrap();
        assert_eq!(
            t,
            "0,0,1e+00,-2.5e+00,7.80866963e-03\n1.23456789e+08,1e-290,1e+06,1e+23,1e+100\n"
        );
    }

    #[test]
    fn every_value_parses_back_within_half_a_unit_of_the_ninth_digit() {
        let mut x = 0x2545f4914f6cdd1du64;
        let mut worst = 0.0f64;
        for _ in 0..100_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let mant = (x >> 11) as f64 / (1u64 << 53) as f64 + 0.1;
            let v = mant * 10f64.powi(((x % 61) as i32) - 30) * if x & 1 == 0 { 1.0 } else { -1.0 };
            let s = text(&[v], 1).unwrap();
            let back: f64 = s.trim_end().parse().unwrap();
            let unit = 10f64.powi(v.abs().log10().floor() as i32 - 8);
            worst = worst.max((back - v).abs() / unit);
        }
        println!("worst |parsed − value| = {worst:.6} units of the 9th digit");
        assert!(worst <= 0.5 + 1e-6, "{worst}");
    }

    #[test]
    fn what_the_general_formatter_must_do_is_refused_and_bad_arguments_are_an_error() {
        assert_eq!(text(&[1.0, f64::NAN], 2), Err(1));
        assert_eq!(text(&[f64::INFINITY], 1), Err(0));
        assert_eq!(text(&[1e-300], 1), Err(0));
        let mut out = [0u8; 64];
        let d = [1.0, 2.0, 3.0];
        unsafe {
            assert_eq!(
                trace_csv_format_rows(d.as_ptr(), 3, 2, out.as_mut_ptr(), 64),
                -2
            );
            assert_eq!(
                trace_csv_format_rows(d.as_ptr(), 3, 3, out.as_mut_ptr(), 10),
                -2
            );
            assert_eq!(
                trace_csv_format_rows(std::ptr::null(), 3, 3, out.as_mut_ptr(), 64),
                -2
            );
            assert_eq!(
                trace_csv_format_rows(d.as_ptr(), 3, 3, out.as_mut_ptr(), 64),
                18
            );
        }
        assert_eq!(&out[..18], b"1e+00,2e+00,3e+00\n");
    }
}
