//! The rules a configuration puts on its `[sensing]` table. They live with the configuration's
//! other rules: the model perceives by the table and never refuses one.

use super::ConfigError;
use crate::model::sensing::Sensing;

impl Sensing {
    /// Checks the table against a run of `steps` steps.
    pub fn validate(&self, steps: u64) -> Result<(), ConfigError> {
        for (name, value) in [
            ("sensing.range_m", self.range_m),
            ("sensing.noise_sd_m", self.noise_sd_m),
            ("sensing.loss", self.loss),
            ("sensing.loss_burst_steps", self.loss_burst_steps),
        ] {
            if !value.is_finite() {
                return Err(ConfigError::NotFinite { name, value });
            }
            if value < 0.0 {
                return Err(ConfigError::OutOfRange {
                    name,
                    value,
                    rule: "0 or greater",
                });
            }
        }
        if self.loss >= 1.0 {
            return Err(ConfigError::OutOfRange {
                name: "sensing.loss",
                value: self.loss,
                rule: "below 1 (a robot that never hears a peer has no peer)",
            });
        }
        if self.loss_burst_steps > 0.0 {
            if self.loss == 0.0 {
                return Err(ConfigError::OutOfRange {
                    name: "sensing.loss_burst_steps",
                    value: self.loss_burst_steps,
                    rule: "0 without a loss (set sensing.loss, the share of readings lost)",
                });
            }
            // The chance of entering the bad state, loss / (L (1 − loss)), is at most 1.
            let least = 1f64.max(self.loss / (1.0 - self.loss));
            if self.loss_burst_steps < least {
                return Err(ConfigError::OutOfRange {
                    name: "sensing.loss_burst_steps",
                    value: self.loss_burst_steps,
                    rule: "at least 1, and at least loss / (1 − loss): no shorter bursts give that share of losses",
                });
            }
        }
        if self.delay_steps >= steps {
            return Err(ConfigError::OutOfRange {
                name: "sensing.delay_steps",
                value: self.delay_steps as f64,
                rule: "shorter than the run (steps)",
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn issue_24_a_burst_length_without_a_loss_or_too_short_for_it_is_refused() {
        for (loss, burst, says) in [
            (0.0, 5.0, "without a loss"),
            (0.3, 0.5, "at least 1"),
            (0.8, 3.0, "loss / (1 − loss)"),
            (0.3, -1.0, "0 or greater"),
        ] {
            let s = Sensing {
                loss,
                loss_burst_steps: burst,
                ..Sensing::default()
            };
            let err = s.validate(100).unwrap_err().to_string();
            assert!(err.contains(says), "{loss} {burst}: {err}");
        }
        let fine = Sensing {
            loss: 0.8,
            loss_burst_steps: 4.5,
            ..Sensing::default()
        };
        assert!(fine.validate(100).is_ok());
    }

    #[test]
    fn bad_tables_are_refused_with_their_rule() {
        let bad = [
            Sensing {
                noise_sd_m: -1.0,
                ..Sensing::default()
            },
            Sensing {
                loss: 1.0,
                ..Sensing::default()
            },
            Sensing {
                range_m: f64::NAN,
                ..Sensing::default()
            },
            Sensing {
                delay_steps: 100,
                ..Sensing::default()
            },
        ];
        for s in bad {
            let e = s.validate(100).unwrap_err().to_string();
            assert!(e.starts_with("sensing."), "{e}");
        }
        assert!(Sensing::default().validate(1).is_ok());
    }
}
