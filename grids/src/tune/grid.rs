//! The tuning grid (docs/tuning.md, thesis table 4.1): learning rate, q, output
//! channels and epochs, times the prediction rules and the two orders of the
//! training frames.

use qhebb::params::PredictionRule;
use serde::{Deserialize, Serialize};

/// The order training frames are presented in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum OrderKind {
    /// A fresh seeded permutation every epoch (thesis table 5.3).
    Random,
    /// As recorded (thesis table 5.4).
    Chronological,
}

impl OrderKind {
    pub fn name(self) -> &'static str {
        match self {
            OrderKind::Random => "random",
            OrderKind::Chronological => "chronological",
        }
    }
}

/// Which grid to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum GridSize {
    /// docs/tuning.md's: 525 configurations x 5 prediction rules x 2 orders.
    Full,
    /// 8 configurations x 2 orders: for tests and CI-sized data.
    Small,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Grid {
    pub gammas: Vec<f64>,
    pub qs: Vec<f64>,
    pub ks: Vec<usize>,
    /// Ascending; one training run serves every count (see [`Group`]).
    pub epochs: Vec<usize>,
    pub rules: Vec<PredictionRule>,
    pub orders: Vec<OrderKind>,
}

impl Grid {
    pub fn new(size: GridSize) -> Self {
        let coherence = |k: &[f64]| k.iter().map(|&kappa| PredictionRule::Coherence { kappa }).collect::<Vec<_>>();
        match size {
            GridSize::Full => Self {
                gammas: vec![0.025, 0.05, 0.1, 0.2, 0.4],
                qs: vec![3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0],
                ks: vec![5, 7, 9],
                epochs: vec![1, 2, 4, 8, 16],
                rules: [vec![PredictionRule::Plain], coherence(&[1.0, 2.0, 4.0, 8.0])].concat(),
                orders: vec![OrderKind::Random, OrderKind::Chronological],
            },
            GridSize::Small => Self {
                gammas: vec![0.05, 0.2],
                qs: vec![3.0, 7.0],
                ks: vec![7],
                epochs: vec![1, 2],
                rules: [vec![PredictionRule::Plain], coherence(&[8.0])].concat(),
                orders: vec![OrderKind::Random, OrderKind::Chronological],
            },
        }
    }

    /// The thesis' configurations (gamma x q x K x epochs), without rules and orders.
    pub fn thesis_configurations(&self) -> usize {
        self.gammas.len() * self.qs.len() * self.ks.len() * self.epochs.len()
    }

    /// Every training run, in a fixed order (results are reported in it).
    pub fn groups(&self) -> Vec<Group> {
        let mut out = Vec::new();
        for &order in &self.orders {
            for &rule in &self.rules {
                for &gamma in &self.gammas {
                    for &q in &self.qs {
                        for &k in &self.ks {
                            out.push(Group { gamma, q, k, rule, order });
                        }
                    }
                }
            }
        }
        out
    }

    /// Configurations evaluated.
    pub fn len(&self) -> usize {
        self.groups().len() * self.epochs.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// One training run: a model trained epoch after epoch and evaluated after
/// each epoch count of the grid. Epoch `e`'s permutation is seeded with
/// `seed + e`, so the first 4 epochs of a 16-epoch run are exactly a
/// 4-epoch run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Group {
    pub gamma: f64,
    pub q: f64,
    pub k: usize,
    pub rule: PredictionRule,
    pub order: OrderKind,
}

/// One configuration of the grid.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Config {
    #[serde(flatten)]
    pub group: Group,
    pub epochs: usize,
}

/// Short name of a prediction rule: `plain`, `coh k8`.
pub fn rule_name(rule: &PredictionRule) -> String {
    match rule {
        PredictionRule::Plain => "plain".into(),
        PredictionRule::Coherence { kappa } => format!("coherence kappa {kappa}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn full_grid_is_the_thesis_grid_times_rules_and_orders() {
        let g = Grid::new(GridSize::Full);
        assert_eq!(g.thesis_configurations(), 525);
        assert_eq!(g.len(), 525 * 5 * 2);
        assert!(g.epochs.windows(2).all(|w| w[0] < w[1]));
        let s = Grid::new(GridSize::Small);
        assert_eq!(s.len(), 16 * 2);
    }
}
