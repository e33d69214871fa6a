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

    /// Adds `other`'s times (another level's), its effects by name.
    pub fn add(&mut self, other: &Timers) {
        self.neighbour_list += other.neighbour_list;
        self.interactions += other.interactions;
        self.boundary += other.boundary;
        self.integration += other.integration;
        self.checks += other.checks;
        self.output += other.output;
        self.evaluations = self.evaluations.max(other.evaluations);
        for (name, d) in &other.effects {
            match self.effects.iter_mut().find(|e| &e.0 == name) {
                Some(e) => e.1 += *d,
                None => self.effects.push((name.clone(), *d)),
            }
        }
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

/// This process's peak resident memory [bytes] (VmHWM of /proc/self/status; None where the
/// system has no /proc).
pub fn peak_rss_bytes() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024.0)
}

/// Today's date (UTC) as YYYY-MM-DD.
pub fn today() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let (y, m, d) = civil_from_days((secs / 86_400) as i64);
    format!("{y:04}-{m:02}-{d:02}")
}

/// The proleptic Gregorian date of a day count from 1970-01-01 (H. Hinnant's algorithm).
fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let y = yoe + era * 400 + i64::from(m <= 2);
    (y, m, d)
}

#[cfg(test)]
mod date_tests {
    #[test]
    fn days_map_to_their_dates() {
        assert_eq!(super::civil_from_days(0), (1970, 1, 1));
        assert_eq!(super::civil_from_days(11_016), (2000, 2, 29));
        assert_eq!(super::civil_from_days(20_804), (2026, 12, 17));
    }
}
