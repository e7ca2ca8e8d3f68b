//! Intervals for what the lab reports: the mean of a quantity over seeds with its 95% Student t
//! interval, and the difference of two cases run on the same seeds, seed by seed.

/// A mean and the half-width of its 95% interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    /// Mean over the values.
    pub mean: f64,
    /// Half-width of the two-sided 95% t interval of the mean (NaN below two values).
    pub half: f64,
    /// How many values.
    pub n: usize,
}

impl Interval {
    /// The interval of `values` (NaN mean for none).
    pub fn of(values: &[f64]) -> Self {
        let n = values.len();
        if n == 0 {
            return Self {
                mean: f64::NAN,
                half: f64::NAN,
                n,
            };
        }
        let mean = values.iter().sum::<f64>() / n as f64;
        let half = if n < 2 {
            f64::NAN
        } else {
            let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
            t975(n - 1) * (var / n as f64).sqrt()
        };
        Self { mean, half, n }
    }

    /// Whether the interval leaves out zero: a difference was measured.
    pub fn excludes_zero(&self) -> bool {
        self.half.is_finite() && (self.mean - self.half > 0.0 || self.mean + self.half < 0.0)
    }

    /// `b − a`, seed by seed (the values of one seed at one index), as an interval.
    pub fn paired(a: &[f64], b: &[f64]) -> Self {
        let d: Vec<f64> = a.iter().zip(b).map(|(a, b)| b - a).collect();
        Self::of(&d)
    }
}

/// The 97.5% quantile of Student's t with `df` degrees of freedom: exact to three decimals from
/// a table up to 30, then the Cornish–Fisher expansion about the normal quantile.
pub fn t975(df: usize) -> f64 {
    const TABLE: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
        2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
        2.052, 2.048, 2.045, 2.042,
    ];
    match df {
        0 => f64::NAN,
        1..=30 => TABLE[df - 1],
        _ => {
            let (z, v) = (1.959_963_985_f64, df as f64);
            z + (z.powi(3) + z) / (4.0 * v)
                + (5.0 * z.powi(5) + 16.0 * z.powi(3) + 3.0 * z) / (96.0 * v * v)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_t_interval_is_the_textbook_one() {
        // Mean 5, sample sd √2.5 over 5 values: half-width 2.776 · √(2.5/5).
        let i = Interval::of(&[3.0, 4.0, 5.0, 6.0, 7.0]);
        assert_eq!(i.mean, 5.0);
        assert!((i.half - 2.776 * 0.5f64.sqrt()).abs() < 1e-12);
        assert!(i.excludes_zero());
        assert!(Interval::of(&[1.0]).half.is_nan());
        // Past the table the expansion joins it: 2.021 at 40, 2.000 at 60 (tables).
        assert!((t975(40) - 2.021).abs() < 0.001);
        assert!((t975(60) - 2.000).abs() < 0.001);
        assert!((t975(31) - 2.040).abs() < 0.001);
    }

    #[test]
    fn pairs_take_out_what_the_seeds_share() {
        // Two cases far apart between seeds, always 1 apart within one: the pairs see it.
        let a = [0.0, 10.0, 20.0, 30.0];
        let b = [1.0, 11.0, 21.0, 31.0];
        let d = Interval::paired(&a, &b);
        assert_eq!(d.mean, 1.0);
        assert_eq!(d.half, 0.0);
        assert!(!Interval::of(&b).excludes_zero() || Interval::of(&b).half > 5.0);
    }
}
