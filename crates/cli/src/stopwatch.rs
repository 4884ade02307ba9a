//! Wall-clock breakdown of one command run: named laps in the order they ran, so the summary
//! can show where the time a user waits for went (loading, planning, each output, writing) and
//! how much of the whole run the named parts account for.

use std::time::Instant;

/// Laps since the stopwatch started (each lap ends where the next begins).
#[derive(Debug)]
pub struct Stopwatch {
    start: Instant,
    last: Instant,
    laps: Vec<(String, f64)>,
    /// Parts that ran inside a lap on another thread: shown, not added.
    within: Vec<(String, f64)>,
}

impl Default for Stopwatch {
    fn default() -> Self {
        Stopwatch::new()
    }
}

impl Stopwatch {
    /// Starts now.
    pub fn new() -> Stopwatch {
        let now = Instant::now();
        Stopwatch {
            start: now,
            last: now,
            laps: Vec::new(),
            within: Vec::new(),
        }
    }

    /// Ends the current lap under `name`; returns its length in milliseconds. Laps of one
    /// name add up.
    pub fn lap(&mut self, name: &str) -> f64 {
        let now = Instant::now();
        let ms = (now - self.last).as_secs_f64() * 1e3;
        self.last = now;
        match self.laps.iter_mut().find(|(n, _)| n == name) {
            Some((_, t)) => *t += ms,
            None => self.laps.push((name.to_string(), ms)),
        }
        ms
    }

    /// Records that `name` took `ms` inside a lap (on another thread, in parallel with the
    /// rest of it): shown in the summary line, not counted twice.
    pub fn within(&mut self, name: &str, ms: f64) {
        self.within.push((name.to_string(), ms));
    }

    /// Milliseconds since the start.
    pub fn elapsed_ms(&self) -> f64 {
        self.start.elapsed().as_secs_f64() * 1e3
    }

    /// One summary line: the wall time, then every lap (those of 0.05 ms or more) and the
    /// parts recorded [`within`](Self::within), then the share the laps account for together.
    pub fn line(&self) -> String {
        let wall = self.elapsed_ms();
        let accounted: f64 = self.laps.iter().map(|(_, t)| t).sum();
        let parts: Vec<String> = self
            .laps
            .iter()
            .filter(|(_, t)| *t >= 0.05)
            .map(|(n, t)| format!("{n} {t:.1}"))
            .collect();
        let within: Vec<String> = self
            .within
            .iter()
            .map(|(n, t)| format!("{n} {t:.1}"))
            .collect();
        format!(
            "wall {wall:.1} ms: {} ms{}; {:.1} % accounted for",
            parts.join(", "),
            if within.is_empty() {
                String::new()
            } else {
                format!(" (in parallel: {} ms)", within.join(", "))
            },
            if wall > 0.0 {
                100.0 * accounted / wall
            } else {
                100.0
            }
        )
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn laps_add_up_by_name_and_account_for_the_wall_time() {
        let mut s = Stopwatch::new();
        std::thread::sleep(std::time::Duration::from_millis(3));
        s.lap("a");
        std::thread::sleep(std::time::Duration::from_millis(2));
        s.lap("b");
        std::thread::sleep(std::time::Duration::from_millis(2));
        s.lap("a");
        s.within("c", 1.5);
        let get = |name: &str| s.laps.iter().find(|(n, _)| n == name).map(|(_, t)| *t);
        assert_eq!(s.laps.len(), 2, "{:?}", s.laps);
        assert!(get("a").unwrap() >= 5.0, "{:?}", s.laps);
        assert!(get("b").unwrap() >= 2.0);
        let sum: f64 = s.laps.iter().map(|(_, t)| t).sum();
        assert!(sum <= s.elapsed_ms());
        let line = s.line();
        assert!(line.starts_with("wall "), "{line}");
        assert!(line.contains("a ") && line.contains("b "), "{line}");
        assert!(line.contains("(in parallel: c 1.5 ms)"), "{line}");
        assert!(line.ends_with(" % accounted for"), "{line}");
    }
}
