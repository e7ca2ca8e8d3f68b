//! Wall-clock pacing of the ticks, and the pause and pace a monitor can change at run time.

use std::time::{Duration, Instant};

/// When the next tick is due.
#[derive(Clone, Debug)]
pub struct Pace {
    rate_hz: Option<f64>,
    /// The pace is counted from here, so sleep overshoot does not add up; reset on any change.
    origin: (Instant, u64),
    paused_since: Option<Instant>,
    paused_total: Duration,
}

/// The fastest pace that can be set (a monitor's 0 means unpaced).
pub const MAX_RATE_HZ: f64 = 100_000.0;

/// The slowest pace that can be set: one tick every 100 s.
pub const MIN_RATE_HZ: f64 = 0.01;

/// Checks a pace where it enters (a flag, a control message): finite and within
/// [`MIN_RATE_HZ`]..=[`MAX_RATE_HZ`], or a one-line reason naming the value and the range.
pub fn check_rate(what: &str, rate_hz: f64) -> Result<f64, String> {
    if rate_hz.is_finite() && (MIN_RATE_HZ..=MAX_RATE_HZ).contains(&rate_hz) {
        Ok(rate_hz)
    } else {
        Err(format!(
            "{what} {rate_hz:?}: the pace must be between {MIN_RATE_HZ} and {MAX_RATE_HZ} steps per second"
        ))
    }
}

impl Pace {
    /// Ticks at `rate_hz` per second (`None`: as fast as possible), from tick `step` on.
    pub fn new(rate_hz: Option<f64>, step: u64) -> Self {
        Self {
            rate_hz,
            origin: (Instant::now(), step),
            paused_since: None,
            paused_total: Duration::ZERO,
        }
    }

    /// The pace, ticks per second (`None`: unpaced).
    pub fn rate_hz(&self) -> Option<f64> {
        self.rate_hz
    }

    /// Whether a monitor paused the run.
    pub fn is_paused(&self) -> bool {
        self.paused_since.is_some()
    }

    /// Time spent paused so far.
    pub fn paused_total(&self) -> Duration {
        self.paused_total + self.paused_since.map_or(Duration::ZERO, |t| t.elapsed())
    }

    /// Changes the pace from tick `step` on; 0 means unpaced. Any other rate outside
    /// [`check_rate`]'s range is refused and the pace stays as it was.
    pub fn set_rate(&mut self, rate_hz: f64, step: u64) -> Result<(), String> {
        self.rate_hz = if rate_hz == 0.0 {
            None
        } else {
            Some(check_rate("a pace of", rate_hz)?)
        };
        self.origin = (Instant::now(), step);
        Ok(())
    }

    /// Pauses (idempotent).
    pub fn pause(&mut self) {
        self.paused_since.get_or_insert_with(Instant::now);
    }

    /// Resumes at tick `step` (idempotent).
    pub fn resume(&mut self, step: u64) {
        if let Some(t) = self.paused_since.take() {
            self.paused_total += t.elapsed();
            self.origin = (Instant::now(), step);
        }
    }

    /// How long until tick `step` is due (zero if it is, or if unpaced).
    pub fn wait_for(&self, step: u64) -> Duration {
        let Some(hz) = self.rate_hz else {
            return Duration::ZERO;
        };
        let due = Duration::try_from_secs_f64(step.saturating_sub(self.origin.1) as f64 / hz)
            .unwrap_or(Duration::MAX);
        due.saturating_sub(self.origin.0.elapsed())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unpaced_never_waits_and_a_rate_spaces_ticks() {
        let p = Pace::new(None, 0);
        assert_eq!(p.wait_for(1_000), Duration::ZERO);
        let p = Pace::new(Some(10.0), 0);
        let w = p.wait_for(5);
        assert!(
            w > Duration::from_millis(400) && w <= Duration::from_millis(500),
            "{w:?}"
        );
    }

    #[test]
    fn changing_the_rate_restarts_the_count_from_that_tick() {
        let mut p = Pace::new(Some(1.0), 0);
        p.set_rate(1000.0, 50).unwrap();
        assert!(p.wait_for(51) <= Duration::from_millis(1));
        p.set_rate(0.0, 51).unwrap();
        assert_eq!(p.rate_hz(), None);
        p.set_rate(10.0, 51).unwrap();
        assert_eq!(p.rate_hz(), Some(10.0));
    }

    #[test]
    fn issue_11_a_pace_out_of_range_is_refused_and_never_panics() {
        let mut p = Pace::new(Some(10.0), 0);
        for bad in [f64::NAN, f64::INFINITY, -1.0, 1e-20, 1e-300, 1e9] {
            let err = p.set_rate(bad, 5).unwrap_err();
            assert!(err.contains("between"), "{err}");
            assert_eq!(p.rate_hz(), Some(10.0), "{bad} changed the pace");
        }
        assert!(check_rate("--rate", 1e-20).is_err());
        // The smallest pace allowed, far in the future: no overflow.
        let p = Pace::new(Some(MIN_RATE_HZ), 0);
        assert!(p.wait_for(u64::MAX) > Duration::from_secs(1_000_000));
    }

    #[test]
    fn pause_and_resume_account_the_paused_time() {
        let mut p = Pace::new(Some(100.0), 0);
        p.pause();
        p.pause();
        assert!(p.is_paused());
        p.resume(10);
        assert!(!p.is_paused());
        assert!(p.wait_for(10) <= Duration::from_millis(1));
    }
}

/// The refused requests of monitors, said the first few times and then counted: a process that
/// asks in a loop (4,000 lines in 8 s) must not fill the log.
#[derive(Debug)]
pub struct Refusals {
    /// Who says it (`swarm-world: 'NAME'`, `swarm-world: replay`).
    who: String,
    count: u64,
}

impl Refusals {
    /// How many refusals the log shows before it only counts them.
    pub const SHOWN: u64 = 5;

    /// None yet, said as `who`.
    pub fn new(who: impl Into<String>) -> Self {
        Self {
            who: who.into(),
            count: 0,
        }
    }

    /// A request refused, and why.
    pub fn refuse(&mut self, why: &dyn std::fmt::Display) {
        self.count += 1;
        if self.count <= Self::SHOWN {
            swarm_common::eline!(
                "{}: a monitor asked for {why}; ignored{}",
                self.who,
                if self.count == Self::SHOWN {
                    " (further refusals are counted, not shown)"
                } else {
                    ""
                }
            );
        }
    }

    /// The count, once more were refused than were shown.
    pub fn sum_up(&self) {
        if self.count > Self::SHOWN {
            swarm_common::eline!(
                "{}: refused {} control requests in all",
                self.who,
                self.count
            );
        }
    }
}
