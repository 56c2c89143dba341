//! The fidelity criteria a learned pedestrian is held to: it arrives, by
//! the demonstrated route, with the real walkers' length, speed and time,
//! their spread of speeds, clear of walls, and its paths at least as close
//! in shape to the real ones as the goal-rewarded baseline's. The
//! thresholds are [`FidelityCriteria`]'s (the defaults are the project's
//! published targets, README "Fidelity"); [`FidelityCriteria::failed`]
//! names the criteria a set of paths misses.

use serde::{Deserialize, Serialize};

use super::analysis::FidelityMeasures;

/// One fidelity criterion.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Criterion {
    /// Enough rollouts reach the goal.
    Arrival,
    /// Enough take the demonstrated route to it (where the scenario
    /// defines one).
    Route,
    /// Mean path length over the real walkers' within the range.
    Length,
    /// Mean speed within the tolerance of the real walkers'.
    Speed,
    /// Mean time to goal within the tolerance of the real walkers'.
    Time,
    /// Pooled individual speeds close to the real ones (KS).
    SpeedKs,
    /// Enough steps clear of every wall.
    Walls,
    /// Procrustes distance to the nearest real path no larger than the
    /// baseline's.
    Shape,
}

impl Criterion {
    /// Every criterion, in the order they are reported.
    pub const ALL: [Self; 8] =
        [Self::Arrival, Self::Route, Self::Length, Self::Speed, Self::Time, Self::SpeedKs, Self::Walls, Self::Shape];

    /// Its name in files (`criteria_failed`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Arrival => "arrival",
            Self::Route => "route",
            Self::Length => "length",
            Self::Speed => "speed",
            Self::Time => "time",
            Self::SpeedKs => "speed_ks",
            Self::Walls => "walls",
            Self::Shape => "shape",
        }
    }
}

/// The thresholds of the criteria.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FidelityCriteria {
    /// Smallest share of rollouts reaching the goal.
    pub min_success: f64,
    /// Smallest share taking the demonstrated route to it.
    pub min_route: f64,
    /// Smallest mean path length over the real walkers'.
    pub min_length_ratio: f64,
    /// Largest mean path length over the real walkers'.
    pub max_length_ratio: f64,
    /// Largest relative difference of the mean speed from the real one.
    pub speed_tolerance: f64,
    /// Largest relative difference of the mean time to goal.
    pub time_tolerance: f64,
    /// Largest KS statistic of the pooled speeds.
    pub max_speed_ks: f64,
    /// Smallest share of samples clear of every wall.
    pub min_clear_steps: f64,
}

impl Default for FidelityCriteria {
    /// The project's targets: 98% arrive, 95% by the route, length ratio
    /// 0.95-1.10, speed within 10%, time within 15%, speed KS at most 0.2,
    /// 99% of the steps clear of walls.
    fn default() -> Self {
        Self {
            min_success: 0.98,
            min_route: 0.95,
            min_length_ratio: 0.95,
            max_length_ratio: 1.10,
            speed_tolerance: 0.10,
            time_tolerance: 0.15,
            max_speed_ks: 0.2,
            min_clear_steps: 0.99,
        }
    }
}

impl FidelityCriteria {
    /// The criteria in words, with their thresholds.
    pub fn description(&self) -> String {
        format!(
            "the rollouts arrive (>= {:.0}%), by the demonstrated route where there is one (>= {:.0}%), with path \
             length {:.2}-{:.2} times the demonstrated walkers', mean speed within {:.0}% and time to goal within {:.0}% of \
             theirs, speed KS <= {}, >= {:.0}% of the steps clear of walls, and a Procrustes distance to the \
             nearest real path no larger than the baseline's",
            100.0 * self.min_success,
            100.0 * self.min_route,
            self.min_length_ratio,
            self.max_length_ratio,
            100.0 * self.speed_tolerance,
            100.0 * self.time_tolerance,
            self.max_speed_ks,
            100.0 * self.min_clear_steps,
        )
    }
}

/// What the criteria are checked on: one policy's rollouts against the
/// real traces.
#[derive(Debug, Clone, Copy)]
pub struct FidelityOutcome<'a> {
    /// Share of rollouts reaching the goal.
    pub success: f64,
    /// Share taking the demonstrated route to it (`None`: the scenario
    /// defines no route, and the criterion is not checked).
    pub route: Option<f64>,
    /// The paths against the real traces.
    pub paths: &'a FidelityMeasures,
    /// Their mean Procrustes disparity to the nearest real trace.
    pub procrustes: Option<f64>,
    /// The baseline's.
    pub procrustes_baseline: Option<f64>,
}

impl FidelityCriteria {
    /// The criteria `outcome` misses, in [`Criterion::ALL`]'s order; a
    /// measure that could not be taken (no arriving rollout has a length)
    /// misses its criterion.
    pub fn failed(&self, outcome: &FidelityOutcome<'_>) -> Vec<Criterion> {
        let paths = outcome.paths;
        let within = |ratio: Option<f64>, tolerance: f64| ratio.is_some_and(|r| (r - 1.0).abs() <= tolerance);
        let shape = match (outcome.procrustes, outcome.procrustes_baseline) {
            (Some(learned), Some(baseline)) => learned <= baseline,
            // Without a baseline path to hold it against, shape is not judged.
            (Some(_), None) => true,
            (None, _) => false,
        };
        let met = |criterion| match criterion {
            Criterion::Arrival => outcome.success >= self.min_success,
            Criterion::Route => outcome.route.is_none_or(|r| r >= self.min_route),
            Criterion::Length => {
                paths.length_ratio.is_some_and(|r| (self.min_length_ratio..=self.max_length_ratio).contains(&r))
            }
            Criterion::Speed => within(paths.speed_ratio, self.speed_tolerance),
            Criterion::Time => within(paths.time_ratio, self.time_tolerance),
            Criterion::SpeedKs => paths.speed_ks.is_some_and(|ks| ks <= self.max_speed_ks),
            Criterion::Walls => paths.clear_steps.is_some_and(|c| c >= self.min_clear_steps),
            Criterion::Shape => shape,
        };
        Criterion::ALL.into_iter().filter(|&c| !met(c)).collect()
    }
}

/// `failed` as the files write it: the names joined by `;` (empty when
/// every criterion is met).
pub fn criteria_names(failed: &[Criterion]) -> String {
    failed.iter().map(|c| c.name()).collect::<Vec<_>>().join(";")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn walking_alike() -> FidelityMeasures {
        FidelityMeasures {
            length_ratio: Some(1.02),
            speed_ratio: Some(0.95),
            time_ratio: Some(1.05),
            speed_ks: Some(0.12),
            min_clearance: Some(0.05),
            clear_steps: Some(1.0),
            clearance_ks: Some(0.1),
            shape_energy: Some(0.01),
            unlike_any_real: Some(0.0),
        }
    }

    fn outcome(paths: &FidelityMeasures) -> FidelityOutcome<'_> {
        FidelityOutcome {
            success: 1.0,
            route: Some(0.99),
            paths,
            procrustes: Some(1e-3),
            procrustes_baseline: Some(2e-3),
        }
    }

    #[test]
    fn each_criterion_fails_alone_at_its_threshold() {
        let criteria = FidelityCriteria::default();
        let alike = walking_alike();
        assert!(criteria.failed(&outcome(&alike)).is_empty());
        let check = |paths: FidelityMeasures, expected: Criterion| {
            assert_eq!(criteria.failed(&outcome(&paths)), vec![expected], "{paths:?}");
        };
        check(FidelityMeasures { length_ratio: Some(1.11), ..alike.clone() }, Criterion::Length);
        check(FidelityMeasures { length_ratio: Some(0.94), ..alike.clone() }, Criterion::Length);
        check(FidelityMeasures { length_ratio: None, ..alike.clone() }, Criterion::Length);
        check(FidelityMeasures { speed_ratio: Some(0.87), ..alike.clone() }, Criterion::Speed);
        check(FidelityMeasures { time_ratio: Some(1.16), ..alike.clone() }, Criterion::Time);
        check(FidelityMeasures { speed_ks: Some(0.23), ..alike.clone() }, Criterion::SpeedKs);
        check(FidelityMeasures { clear_steps: Some(0.985), ..alike.clone() }, Criterion::Walls);
        assert!(criteria.failed(&outcome(&FidelityMeasures { speed_ks: Some(0.2), ..alike.clone() })).is_empty());
        let base = outcome(&alike);
        assert_eq!(criteria.failed(&FidelityOutcome { success: 0.975, ..base }), vec![Criterion::Arrival]);
        assert_eq!(criteria.failed(&FidelityOutcome { route: Some(0.9), ..base }), vec![Criterion::Route]);
        assert!(criteria.failed(&FidelityOutcome { route: None, ..base }).is_empty(), "no route, not checked");
        assert_eq!(criteria.failed(&FidelityOutcome { procrustes: Some(3e-3), ..base }), vec![Criterion::Shape]);
        assert!(criteria.failed(&FidelityOutcome { procrustes: Some(2e-3), ..base }).is_empty(), "a tie is met");
        assert_eq!(criteria.failed(&FidelityOutcome { procrustes: None, ..base }), vec![Criterion::Shape]);
        let untrained = FidelityMeasures { length_ratio: Some(5.2), speed_ks: Some(0.69), ..alike };
        let failed = criteria.failed(&FidelityOutcome { success: 0.2, route: Some(0.015), ..outcome(&untrained) });
        assert_eq!(criteria_names(&failed), "arrival;route;length;speed_ks");
    }
}
