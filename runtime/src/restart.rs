//! Restart policy: at most `max_restarts` restarts of one stage within a
//! sliding `window`; the n-th restart in the window waits
//! `backoff_initial * 2^(n-1)` (capped at `backoff_max`) before the respawn.

use std::collections::VecDeque;
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

use crate::config::millis;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RestartPolicy {
    pub max_restarts: usize,
    #[serde(with = "millis")]
    pub window: Duration,
    #[serde(with = "millis")]
    pub backoff_initial: Duration,
    #[serde(with = "millis")]
    pub backoff_max: Duration,
}

impl Default for RestartPolicy {
    fn default() -> Self {
        Self { max_restarts: 5, window: Duration::from_secs(60), backoff_initial: Duration::from_millis(50), backoff_max: Duration::from_secs(2) }
    }
}

/// The budget was spent: too many restarts within the window.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BudgetSpent {
    pub restarts: usize,
}

/// Restart history of one stage.
#[derive(Debug, Clone, Default)]
pub struct RestartTracker {
    recent: VecDeque<Instant>,
    total: usize,
}

impl RestartTracker {
    /// Registers a restart at `now`; returns the backoff to wait before
    /// respawning, or `BudgetSpent` when the window's budget is used up.
    pub fn admit(&mut self, policy: &RestartPolicy, now: Instant) -> Result<Duration, BudgetSpent> {
        while self.recent.front().is_some_and(|t| now.duration_since(*t) > policy.window) {
            self.recent.pop_front();
        }
        if self.recent.len() >= policy.max_restarts {
            return Err(BudgetSpent { restarts: self.recent.len() });
        }
        self.recent.push_back(now);
        self.total += 1;
        let shift = (self.recent.len() - 1).min(20) as u32;
        Ok(policy.backoff_initial.saturating_mul(1 << shift).min(policy.backoff_max))
    }

    /// Restarts over the whole run.
    pub fn total(&self) -> usize {
        self.total
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn policy() -> RestartPolicy {
        RestartPolicy { max_restarts: 3, window: Duration::from_secs(10), backoff_initial: Duration::from_millis(100), backoff_max: Duration::from_millis(250) }
    }

    #[test]
    fn backoff_doubles_and_caps() {
        let mut t = RestartTracker::default();
        let now = Instant::now();
        assert_eq!(t.admit(&policy(), now), Ok(Duration::from_millis(100)));
        assert_eq!(t.admit(&policy(), now), Ok(Duration::from_millis(200)));
        assert_eq!(t.admit(&policy(), now), Ok(Duration::from_millis(250)));
        assert_eq!(t.admit(&policy(), now), Err(BudgetSpent { restarts: 3 }));
        assert_eq!(t.total(), 3);
    }

    #[test]
    fn window_slides() {
        let mut t = RestartTracker::default();
        let now = Instant::now();
        for _ in 0..3 {
            t.admit(&policy(), now).unwrap();
        }
        let later = now + Duration::from_secs(11);
        assert_eq!(t.admit(&policy(), later), Ok(Duration::from_millis(100)));
        assert_eq!(t.total(), 4);
    }
}
