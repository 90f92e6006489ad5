//! Domain checks of input values for the hot path.
//!
//! `x.is_finite() && x >= 0.0` is what these test, but this toolchain folds that into a
//! floating-point class test expanded in integer instructions (some 17 on x86-64); two
//! comparisons against the range's ends are 5, and give the same answer for every value
//! (NaN fails both). (The end must be `f64::MAX` inclusive: `x < f64::INFINITY` is folded
//! into the class test again.)

/// `x` is finite and `>= 0` (`-0.0` included).
#[inline(always)]
pub fn non_negative_finite(x: f64) -> bool {
    (0.0..=f64::MAX).contains(&x)
}

/// `x` is finite and `> 0`.
#[inline(always)]
pub fn positive_finite(x: f64) -> bool {
    x > 0.0 && x <= f64::MAX
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_checks_are_the_class_tests_they_replace() {
        let specials = [
            0.0,
            -0.0,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            5e-324,
            -5e-324,
            1.0,
            -1.0,
            f64::MAX,
            f64::MIN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            -f64::NAN,
        ];
        // Every special value and a spread of bit patterns (signs, exponents, NaN payloads).
        let spread = (0..1u64 << 16).map(|k| f64::from_bits(k.wrapping_mul(0x9e37_79b9_7f4a_7c15)));
        for x in specials.into_iter().chain(spread) {
            assert_eq!(non_negative_finite(x), x.is_finite() && x >= 0.0, "{x:e}");
            assert_eq!(positive_finite(x), x.is_finite() && x > 0.0, "{x:e}");
        }
    }
}
