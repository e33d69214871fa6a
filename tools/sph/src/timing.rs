//! Wall-clock time of each part of the step, for the run log and the benchmark.

use std::time::{Duration, Instant};

#[derive(Debug, Default, Clone)]
pub struct Timers {
    pub neighbour_list: Duration,
    pub interactions: Duration,
    /// mDBC's ghost nodes (zero without mDBC).
    pub boundary: Duration,
    pub integration: Duration,
    pub checks: Duration,
    /// Per effect, in the order of the effects list.
    pub effects: Vec<(String, Duration)>,
    pub output: Duration,
    pub evaluations: u64,
}

impl Timers {
    pub fn start(&self) -> Instant {
        Instant::now()
    }

    pub fn total(&self) -> Duration {
        self.neighbour_list
            + self.interactions
            + self.boundary
            + self.integration
            + self.checks
            + self.output
            + self.effects.iter().map(|e| e.1).sum::<Duration>()
    }

    /// (name, seconds, share of the total) of every part.
    pub fn breakdown(&self) -> Vec<(String, f64, f64)> {
        let total = self.total().as_secs_f64().max(1e-12);
        let mut v = vec![
            ("neighbour_list".to_string(), self.neighbour_list),
            ("interactions".to_string(), self.interactions),
            ("boundary_mdbc".to_string(), self.boundary),
            ("integration".to_string(), self.integration),
            ("checks".to_string(), self.checks),
            ("output".to_string(), self.output),
        ];
        v.extend(
            self.effects
                .iter()
                .map(|(n, d)| (format!("effect_{n}"), *d)),
        );
        v.into_iter()
            .map(|(n, d)| (n, d.as_secs_f64(), d.as_secs_f64() / total))
            .collect()
    }
}
