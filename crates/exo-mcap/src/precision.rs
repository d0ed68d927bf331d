//! How precisely a recording stores the per-step values.

use crate::choice::parse_choice;

/// The storage of the per-step values: every joint array and scalar of the per-step topics
/// (the time `t` of each message stays an f64, and `/tf`, `/exo/status` and `/exo/extra` are
/// not affected).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Precision {
    /// f64 (the default): the run's values bit for bit.
    #[default]
    Float64,
    /// f32: 24 significant bits, a relative rounding of at most 2⁻²⁴ ≈ 6·10⁻⁸ (0.06 µrad at
    /// 1 rad, 100 times finer than a 20-bit encoder's step; 4 µN·m at 60 N·m). Values beyond
    /// ±3.4·10³⁸ become ±inf. About a third fewer bytes per step (docs/performance.md).
    Float32,
}

impl Precision {
    /// Every precision, the default first.
    pub const ALL: [Self; 2] = [Self::Float64, Self::Float32];

    /// The precision called `name` (`"float64"` or `"float32"`); the error names the argument.
    pub fn parse(name: &str) -> Result<Self, String> {
        parse_choice("precision", name, &Self::ALL, Self::name)
    }

    /// Its name (`"float64"`, `"float32"`), as the `exo.run` metadata entry `precision` records it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Float64 => "float64",
            Self::Float32 => "float32",
        }
    }

    /// `x` as stored: itself in f64, rounded to the nearest f32 in f32.
    pub fn round(self, x: f64) -> f64 {
        match self {
            Self::Float64 => x,
            Self::Float32 => f64::from(x as f32),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_back_and_a_bad_one_is_named() {
        assert_eq!(Precision::ALL[0], Precision::default());
        for p in Precision::ALL {
            assert_eq!(Precision::parse(p.name()), Ok(p));
        }
        let e = Precision::parse("f16").err().unwrap_or_default();
        assert!(e.contains("precision") && e.contains("\"f16\""), "{e}");
    }

    #[test]
    fn float32_rounds_within_its_resolution() {
        let x = 0.123_456_789_012_345_f64;
        assert_eq!(Precision::Float64.round(x), x);
        let r = Precision::Float32.round(x);
        assert!(r != x && ((r - x) / x).abs() <= f64::from(f32::EPSILON) / 2.0);
        assert_eq!(Precision::Float32.round(r), r);
        assert!(Precision::Float32.round(1e300).is_infinite());
    }
}
