//! Quantiles of the standard normal distribution, for intervals at any confidence level.

/// The standard normal quantile: `z` with `Φ(z) = p`, for `p` in (0, 1).
///
/// Wichura's algorithm AS 241 (`PPND16`), accurate to about 1e-16 relative; `p` outside
/// (0, 1) gives ±∞ (and NaN for NaN).
#[expect(clippy::inconsistent_digit_grouping, reason = "AS 241's coefficients, integer parts as published, decimals grouped by three")]
pub fn z_quantile(p: f64) -> f64 {
    if p.is_nan() {
        return f64::NAN;
    }
    if p <= 0.0 {
        return f64::NEG_INFINITY;
    }
    if p >= 1.0 {
        return f64::INFINITY;
    }
    let q = p - 0.5;
    if q.abs() <= 0.425 {
        let r = 0.180625 - q * q;
        let num = ((((((r * 2509.080_928_730_122_7 + 33430.575_583_588_13) * r + 67265.770_927_008_7) * r + 45921.953_931_549_87) * r + 13731.693_765_509_46) * r + 1971.590_950_306_551_4) * r
            + 133.141_667_891_784_38)
            * r
            + 3.387_132_872_796_366_5;
        let den = ((((((r * 5226.495_278_852_546 + 28729.085_735_721_943) * r + 39307.895_800_092_71) * r + 21213.794_301_586_597) * r + 5394.196_021_424_751) * r + 687.187_007_492_057_9) * r
            + 42.313_330_701_600_91)
            * r
            + 1.0;
        return q * num / den;
    }
    let tail = if q < 0.0 { p } else { 1.0 - p };
    let mut r = (-tail.ln()).sqrt();
    let value = if r <= 5.0 {
        r -= 1.6;
        let num = ((((((r * 7.745_450_142_783_414e-4 + 0.022_723_844_989_269_184) * r + 0.241_780_725_177_450_6) * r + 1.270_458_252_452_368_4) * r + 3.647_848_324_763_204_5) * r + 5.769_497_221_460_691)
            * r
            + 4.630_337_846_156_545)
            * r
            + 1.423_437_110_749_683_5;
        let den = ((((((r * 1.050_750_071_644_416_9e-9 + 5.475_938_084_995_345e-4) * r + 0.015_198_666_563_616_457) * r + 0.148_103_976_427_480_08) * r + 0.689_767_334_985_1) * r + 1.676_384_830_183_803_8)
            * r
            + 2.053_191_626_637_759)
            * r
            + 1.0;
        num / den
    } else {
        r -= 5.0;
        let num = ((((((r * 2.010_334_399_292_288_1e-7 + 2.711_555_568_743_487_6e-5) * r + 0.001_242_660_947_388_078_4) * r + 0.026_532_189_526_576_124) * r + 0.296_560_571_828_504_9) * r
            + 1.784_826_539_917_291_3)
            * r
            + 5.463_784_911_164_114)
            * r
            + 6.657_904_643_501_103;
        let den = ((((((r * 2.044_263_103_389_939_7e-15 + 1.421_511_758_316_446e-7) * r + 1.846_318_317_510_054_8e-5) * r + 7.868_691_311_456_133e-4) * r + 0.014_875_361_290_850_615) * r
            + 0.136_929_880_922_735_8)
            * r
            + 0.599_832_206_555_888)
            * r
            + 1.0;
        num / den
    };
    if q < 0.0 { -value } else { value }
}

/// The `z` of a two-sided interval at `confidence` (0.95 → 1.959964).
pub fn two_sided_z(confidence: f64) -> f64 {
    z_quantile(1.0 - (1.0 - confidence) / 2.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(p: f64, expected: f64) {
        let z = z_quantile(p);
        assert!((z - expected).abs() <= 1e-12 * expected.abs().max(1.0), "z_quantile({p}) = {z}, expected {expected}");
    }

    #[test]
    fn matches_reference_quantiles() {
        check(0.5, 0.0);
        check(0.975, 1.959_963_984_540_054);
        check(0.025, -1.959_963_984_540_054);
        check(0.995, 2.575_829_303_548_901);
        check(0.95, 1.644_853_626_951_472_2);
        check(0.841_344_746_068_542_9, 1.0);
        check(1e-10, -6.361_340_902_404_056);
    }

    #[test]
    fn two_sided_z_of_95_percent_is_the_familiar_one() {
        assert!((two_sided_z(0.95) - 1.959_963_984_540_054).abs() < 1e-12);
        assert_eq!(z_quantile(0.0), f64::NEG_INFINITY);
        assert_eq!(z_quantile(1.0), f64::INFINITY);
    }
}
