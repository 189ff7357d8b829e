//! Numbers as people read them, in the text a command prints: fixed decimals suited to the
//! unit, never `-0.0`, significant digits for values of any size, counts with their noun.
//! Machine output (JSON, CSV) keeps full precision and does not go through here.

use std::fmt::Write as _;

/// `v` with `decimals` decimals; a value that rounds to zero has no sign (`-0.00001` → `0.00`).
pub fn fixed(v: f64, decimals: usize) -> String {
    unsigned_zero(format!("{v:.decimals$}"))
}

/// `v` with `decimals` decimals and its sign always written (`+0.120`, `-0.031`); a value
/// that rounds to zero is written `+0.000`.
pub fn signed(v: f64, decimals: usize) -> String {
    let text = fixed(v, decimals);
    if text.starts_with('-') { text } else { format!("+{text}") }
}

/// `v` with `digits` significant digits (at least one), without trailing zeros and without
/// an exponent between 1e-4 and 1e9: `1.2000000000000002` → `1.2`, `0.000123456` → `0.000123`,
/// `1.9999999999999953` → `2`. Outside that range the exponent form (`1.2e-7`).
pub fn significant(v: f64, digits: usize) -> String {
    let digits = digits.max(1);
    if !v.is_finite() {
        return format!("{v}");
    }
    if v == 0.0 {
        return "0".to_string();
    }
    let magnitude = v.abs().log10().floor() as i32;
    if !(-4..9).contains(&magnitude) {
        let text = format!("{:.*e}", digits - 1, v);
        // `1.50e-7` → `1.5e-7`
        return match text.split_once('e') {
            Some((mantissa, exp)) => format!("{}e{exp}", trim_zeros(mantissa)),
            None => text,
        };
    }
    let decimals = (digits as i32 - 1 - magnitude).max(0) as usize;
    let text = fixed(v, decimals);
    // Rounding may carry into a new digit (9.96 at 2 digits is 10.0): still fine to trim.
    unsigned_zero(trim_zeros(&text).to_string())
}

/// A list of values with `decimals` decimals each, in brackets: `[0, 0, -9.81]` is
/// `[0.00, 0.00, -9.81]` at two decimals.
pub fn list(values: &[f64], decimals: usize) -> String {
    let mut s = String::from("[");
    for (i, v) in values.iter().enumerate() {
        if i > 0 {
            s.push_str(", ");
        }
        s.push_str(&fixed(*v, decimals));
    }
    s.push(']');
    s
}

/// A point or vector with signed coordinates in parentheses: `(+0.137, +0.000, +1.528)`.
pub fn point(values: &[f64], decimals: usize) -> String {
    let mut s = String::from("(");
    for (i, v) in values.iter().enumerate() {
        if i > 0 {
            s.push_str(", ");
        }
        let _ = write!(s, "{}", signed(*v, decimals));
    }
    s.push(')');
    s
}

/// `n` and its noun, in the plural unless `n` is one: `count(1, "episode")` is `1 episode`,
/// `count(3, "episode")` `3 episodes` (nouns that take `-s`).
pub fn count(n: usize, noun: &str) -> String {
    if n == 1 { format!("1 {noun}") } else { format!("{n} {noun}s") }
}

/// A metric value in the unit its name ends with, scaled for reading: metres (`_m`) as mm
/// with `mm_decimals` decimals, `_deg` in degrees and `_s` in seconds with two decimals,
/// whole numbers without decimals, anything else with three decimals; never `-0`.
pub fn metric(name: &str, v: f64, mm_decimals: usize) -> String {
    if name.ends_with("_m") {
        format!("{} mm", fixed(v * 1000.0, mm_decimals))
    } else if name.ends_with("_deg") {
        format!("{}°", fixed(v, 2))
    } else if name.ends_with("_s") {
        format!("{} s", fixed(v, 2))
    } else if v.fract() == 0.0 && v.abs() < 1e9 {
        fixed(v, 0)
    } else {
        fixed(v, 3)
    }
}

/// A metric's number without its unit, as [`metric`] writes it (`-2.1` for `-0.0021` m),
/// and the unit it is written in (`mm`, `°`, `s` or nothing), for ranges that name the unit once.
pub fn metric_parts(name: &str, v: f64, mm_decimals: usize) -> (String, &'static str) {
    let text = metric(name, v, mm_decimals);
    for unit in [" mm", "°", " s"] {
        if let Some(number) = text.strip_suffix(unit) {
            return (number.to_string(), unit);
        }
    }
    (text, "")
}

/// A range of a metric from `min` to `max` with the unit written once (`-2.1 to 0.4 mm`), or
/// `None` when both ends print the same (a range of one value says nothing more).
pub fn metric_range(name: &str, min: f64, max: f64, mm_decimals: usize) -> Option<String> {
    let (lo, unit) = metric_parts(name, min, mm_decimals);
    let (hi, _) = metric_parts(name, max, mm_decimals);
    (lo != hi).then(|| format!("{lo} to {hi}{unit}"))
}

/// `-0`, `-0.00`: the sign dropped from a number that printed as zero.
fn unsigned_zero(text: String) -> String {
    match text.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
        _ => text,
    }
}

/// `1.500` → `1.5`, `2.000` → `2`, `120` stays.
fn trim_zeros(text: &str) -> &str {
    if text.contains('.') { text.trim_end_matches('0').trim_end_matches('.') } else { text }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_never_has_a_sign() {
        assert_eq!(fixed(-0.0, 1), "0.0");
        assert_eq!(fixed(-0.00001, 3), "0.000");
        assert_eq!(fixed(-0.0021, 3), "-0.002");
        assert_eq!(fixed(-0.4, 0), "0");
        assert_eq!(fixed(-0.6, 0), "-1");
        assert_eq!(signed(-0.0, 3), "+0.000");
        assert_eq!(signed(-0.0001, 3), "+0.000");
        assert_eq!(signed(-0.031, 3), "-0.031");
        assert_eq!(signed(0.12, 3), "+0.120");
        assert_eq!(significant(-0.0, 3), "0");
    }

    #[test]
    fn significant_digits_drop_float_noise() {
        assert_eq!(significant(1.999_999_999_999_995_3, 4), "2");
        assert_eq!(significant(1.200_000_000_000_000_2, 4), "1.2");
        assert_eq!(significant(0.000_123_456, 3), "0.000123");
        assert_eq!(significant(123_456.0, 3), "123456");
        assert_eq!(significant(9.96, 2), "10");
        assert_eq!(significant(-0.031_25, 2), "-0.031");
        assert_eq!(significant(1.5e-7, 3), "1.5e-7");
        assert_eq!(significant(2.5e12, 2), "2.5e12");
        assert_eq!(significant(f64::INFINITY, 3), "inf");
        assert_eq!(significant(7.0, 0), "7");
    }

    #[test]
    fn lists_points_and_counts() {
        assert_eq!(list(&[0.0, -0.0, -9.81], 2), "[0.00, 0.00, -9.81]");
        assert_eq!(point(&[0.137, -0.000_01, 1.528], 3), "(+0.137, +0.000, +1.528)");
        assert_eq!(count(0, "episode"), "0 episodes");
        assert_eq!(count(1, "episode"), "1 episode");
        assert_eq!(count(2, "episode"), "2 episodes");
    }

    #[test]
    fn metrics_by_unit_suffix() {
        assert_eq!(metric("grasp_error_z_m", -0.000_01, 1), "0.0 mm");
        assert_eq!(metric("grasp_error_z_m", -0.0021, 1), "-2.1 mm");
        assert_eq!(metric("tilt_deg", -0.001, 1), "0.00°");
        assert_eq!(metric("held_s", 1.999_999_999_999_995_3, 1), "2.00 s");
        assert_eq!(metric("count", -0.0, 1), "0");
        assert_eq!(metric("recognition_confidence", 0.7617, 1), "0.762");
        assert_eq!(metric_range("grasp_error_y_m", -0.0021, -0.0021, 1), None);
        assert_eq!(metric_range("grasp_error_y_m", -0.0021, 0.0004, 1).as_deref(), Some("-2.1 to 0.4 mm"));
        assert_eq!(metric_range("held_s", 1.999_999_999_999_995_3, 2.0, 1), None);
        assert_eq!(metric_range("objects_seen", 2.0, 3.0, 1).as_deref(), Some("2 to 3"));
    }
}
