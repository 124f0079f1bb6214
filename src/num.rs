//! Small numeric helpers shared by the generators and the outputs.

/// `x` rounded to `decimals` decimals: the nearest double to the short decimal, which JSON
/// writes and reads back exactly. A tiny negative value rounds to `-0.0` (the LunarLander set
/// was generated so); add `0.0` to the result where a file must not show "-0.0".
pub fn round_to(x: f64, decimals: i32) -> f64 {
    let f = 10f64.powi(decimals);
    (x * f).round() / f
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounds_to_short_decimals() {
        assert_eq!(round_to(1.234_567, 4), 1.2346);
        assert_eq!(round_to(2.5e-7, 6), 0.0);
        assert_eq!(round_to(-0.000_01, 4).to_bits(), (-0f64).to_bits());
        assert_eq!((round_to(-0.000_01, 4) + 0.0).to_bits(), 0f64.to_bits());
    }
}
