//! The position transducer Tp as the controller sees it: an incremental
//! scale of fixed resolution (0.025 mm in the paper, section 4).
//!
//! The controller never uses the raw input `y`: every decision works on the
//! count, so that the model cannot be cleverer than the PIC24 was.

/// The count of the transducer for the position `y` [m].
///
/// Assumption (A): round to nearest. A real incremental scale truncates
/// towards the last edge passed, which only shifts the zero by half a count;
/// rounding keeps the quantisation error symmetric (|y - count·res| <= res/2),
/// which the error bands below are reasoned with.
pub fn count(y: f64, resolution: f64) -> i64 {
    // `as` saturates for out-of-range floats and maps NaN to 0: never panics.
    (y / resolution).round() as i64
}

/// The position [m] of a count.
pub fn position(count: i64, resolution: f64) -> f64 {
    count as f64 * resolution
}

#[cfg(test)]
mod tests {
    use super::*;

    const RES: f64 = 0.025e-3;

    #[test]
    fn quantisation_error_is_at_most_half_a_count() {
        for i in 0..10_000 {
            let y = 0.2 + i as f64 * 1.234_567e-6;
            let q = position(count(y, RES), RES);
            assert!(
                (q - y).abs() <= RES / 2.0 * (1.0 + 1e-9),
                "y = {y}: q = {q}"
            );
        }
    }

    #[test]
    fn counts_of_the_paper_positions_are_exact() {
        // 250 mm and 200 mm are whole numbers of 0.025 mm counts.
        assert_eq!(count(0.25, RES), 10_000);
        assert_eq!(count(0.2, RES), 8_000);
        assert_eq!(count(0.25 + 0.4 * RES, RES), 10_000);
        assert_eq!(count(0.25 + 0.6 * RES, RES), 10_001);
        assert_eq!(count(-0.6 * RES, RES), -1);
    }
}
