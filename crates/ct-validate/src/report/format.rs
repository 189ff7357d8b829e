//! Numbers as the reports write them (through `ct_types::human`: never `-0.0`).

use ct_types::human;

/// A metric value in the unit its name ends with, scaled for reading: metres as mm, `_deg`
/// in degrees, `_s` in seconds, counts without decimals (the batch summary's format, with
/// two decimals of a millimetre).
pub fn format_value(name: &str, v: f64) -> String {
    ct_episode::summary::format_metric(name, v, 2)
}

/// A p-value: three decimals, or two significant digits below 0.001.
pub fn format_p(p: f64) -> String {
    if p >= 0.001 || p == 0.0 { format!("{p:.3}") } else { format!("{p:.1e}") }
}

/// A rate as a percentage.
pub fn format_rate(r: f64) -> String {
    format!("{} %", human::fixed(100.0 * r, 1))
}

/// An interval of rates as percentages.
pub fn format_rate_interval(i: [f64; 2]) -> String {
    format!("{}–{} %", human::fixed(100.0 * i[0], 1), human::fixed(100.0 * i[1], 1))
}

/// A difference of rates in percentage points, signed.
pub fn format_points(d: f64) -> String {
    format!("{} pts", human::signed(100.0 * d, 1))
}

/// A confidence level as a percentage ("95 %").
pub fn format_confidence(c: f64) -> String {
    let pct = 100.0 * c;
    if (pct - pct.round()).abs() < 1e-9 { format!("{pct:.0} %") } else { format!("{pct} %") }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_by_unit_suffix() {
        assert_eq!(format_value("grasp_position_error_m", 0.0032), "3.20 mm");
        assert_eq!(format_value("normal_error_deg", 1.5), "1.50°");
        assert_eq!(format_value("held_s", 2.0), "2.00 s");
        assert_eq!(format_value("collisions", 2.0), "2");
        assert_eq!(format_value("collisions", -0.0), "0");
        assert_eq!(format_value("recognition_confidence", 0.7617), "0.762");
        assert_eq!(format_p(0.021_484_375), "0.021");
        assert_eq!(format_p(0.000_2), "2.0e-4");
        assert_eq!(format_points(-0.3), "-30.0 pts");
        assert_eq!(format_points(-0.000_01), "+0.0 pts");
        assert_eq!(format_rate_interval([-0.0, 0.5]), "0.0–50.0 %");
        assert_eq!(format_confidence(0.95), "95 %");
        assert_eq!(format_confidence(0.975), "97.5 %");
    }
}
