//! Synthetic reference walks: seeded, human-like walks along a scenario's
//! first route, for tests, examples and pipeline checks when no recording
//! of the scenario exists.
//!
//! **These are not real people.** They follow a simple kinematic model with
//! the speed statistics of free walking; studies of behaviour import real
//! traces (`pedirl import`).
//!
//! # The walker model
//!
//! Each walker `i` draws, from its own random stream
//! (`episode_seed(seed, i)`, so walker `i` is the same whatever the number
//! of walkers), in this order:
//!
//! 1. a preferred speed from a normal distribution (mean
//!    [`WalkerConfig::speed_mean`], standard deviation
//!    [`WalkerConfig::speed_sd`]) clipped to
//!    [`speed_min`](WalkerConfig::speed_min)..[`speed_max`](WalkerConfig::speed_max);
//! 2. a lateral offset `u`, uniform in `[-lateral_spread, lateral_spread]`;
//! 3. a start position, uniform in the scenario's start region.
//!
//! Its path is a polyline: start, an *approach point*, one waypoint on each
//! gate of the scenario's first route, a *departure point*, the goal
//! centre. The waypoint on a gate is the centre of the gate's usable part
//! (where the body keeps [`WalkerConfig::wall_margin`] from every wall)
//! moved by `u` times its half-length along the gate, so a walker keeps its
//! side of a corridor. The approach point lies
//! [`approach`](WalkerConfig::approach) metres before the first waypoint,
//! against the direction from the first to the second gate (the departure
//! point as far after the last one), so the walker lines up with the
//! corridor before entering it and turns towards the goal only after
//! leaving it.
//!
//! The walker starts at rest facing its approach point and follows the
//! path by pure pursuit: each step it steers towards the point
//! [`lookahead`](WalkerConfig::lookahead) metres further along the path than
//! its own projection on it, turning at most
//! [`max_turn_rate`](WalkerConfig::max_turn_rate), and changes its speed
//! towards the preferred one by at most
//! [`max_acceleration`](WalkerConfig::max_acceleration). Motion is
//! integrated kinematically (no physics) every
//! [`time_step`](WalkerConfig::time_step) seconds and recorded at
//! [`sample_rate`](WalkerConfig::sample_rate) Hz. Near the end it brakes
//! (at `max_acceleration`) so as to stop at the goal's centre; the walk ends
//! at the first recorded sample inside the goal disc at or below
//! [`stop_speed`](WalkerConfig::stop_speed).
//!
//! Every walk is checked: at every integration step the body's edge must
//! stay at least [`min_clearance`](WalkerConfig::min_clearance) from every
//! wall (measured with the scenario's [`Sensor`]), and the recorded path
//! must take the route ([`Route::taken_by`]). A walk that fails is an
//! error naming the walker, never silently redrawn.

use std::f64::consts::TAU;

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::actions::wrap_angle;
use crate::geometry::{Gate, Point, Route};
use crate::scenario::Scenario;
use crate::seeds::episode_seed;
use crate::trajectory::{Trajectory, TrajectorySample, TrajectorySet, TrajectorySource};
use crate::world::{sample_region, Sensor};

/// Value of [`TrajectorySource::kind`] of synthetic walks.
pub const SYNTH_KIND: &str = "synthetic";

/// Points per metre at which a gate is scanned for its usable part.
const GATE_SCAN_PER_METRE: f64 = 1000.0;

/// Below this distance to its pursuit target a walker stops steering,
/// metres.
const STEER_MIN_DISTANCE: f64 = 1e-3;

/// Tolerance on the ratio of sample period to time step being whole.
const RATIO_TOLERANCE: f64 = 1e-9;

/// Parameters of the reference walker. Every field has a default (given in
/// its documentation), so a file needs only the ones it changes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WalkerConfig {
    /// Mean preferred speed, m/s. Default 1.34, the mean free walking speed
    /// of adults in the literature (Weidmann 1993; Henderson 1971).
    pub speed_mean: f64,
    /// Standard deviation of the preferred speed, m/s. Default 0.26.
    pub speed_sd: f64,
    /// Smallest preferred speed (lower clip), m/s. Default 0.7: slower
    /// walkers are strolling, not walking to a goal.
    pub speed_min: f64,
    /// Largest preferred speed (upper clip), m/s. Default 1.8, the default
    /// maze's `agent.max_speed`; must not exceed the scenario's, since the
    /// simulator could not walk faster.
    pub speed_max: f64,
    /// Largest change of speed, m/s^2. Default 0.8: people reach walking
    /// speed from rest in one to two seconds.
    pub max_acceleration: f64,
    /// Largest turning rate, rad/s. Default 1.5 (about 86 degrees per
    /// second, a brisk but unhurried turn).
    pub max_turn_rate: f64,
    /// Look-ahead distance of the path following, metres. Default 0.8:
    /// corners are rounded over about a step and a half.
    pub lookahead: f64,
    /// Distance before the first gate and after the last one over which the
    /// walker is lined up with the route, metres. Default 1.5; keep it above
    /// `lookahead` so corners are not cut into the corridor's ends.
    pub approach: f64,
    /// Largest lateral offset, as a fraction of a gate's usable half-length,
    /// in [0, 1]. Default 0.8.
    pub lateral_spread: f64,
    /// Clearance the waypoints keep between the body's edge and walls,
    /// metres: defines a gate's usable part. Default 0.15.
    pub wall_margin: f64,
    /// Smallest clearance between the body's edge and a wall a walk may
    /// reach, metres; a walk closer than this is an error. Default 0.02.
    pub min_clearance: f64,
    /// The walk ends at the first recorded sample inside the goal disc at
    /// or below this speed, m/s. Default 0.05: walkers brake (at
    /// `max_acceleration`) to stop at the goal's centre, as people stop at
    /// a destination, so the walk's last control steps lie inside the goal.
    pub stop_speed: f64,
    /// Integration step, seconds. Default 1/64 s.
    pub time_step: f64,
    /// Recorded samples per second. Default 16, the Juelich recordings'
    /// frame rate; `1 / (sample_rate * time_step)` must be a whole number.
    pub sample_rate: f64,
    /// A walk not in the goal after this long is an error, seconds.
    /// Default 120.
    pub max_duration: f64,
    /// Recorded positions are rounded to multiples of this, metres (0: not
    /// rounded). Default 0.0001: finer than any tracker, and short decimals
    /// keep the files small.
    pub position_resolution: f64,
    /// Recorded velocities are rounded to multiples of this, m/s (0: not
    /// rounded). Default 0.001.
    pub velocity_resolution: f64,
}

impl Default for WalkerConfig {
    fn default() -> Self {
        Self {
            speed_mean: 1.34,
            speed_sd: 0.26,
            speed_min: 0.7,
            speed_max: 1.8,
            max_acceleration: 0.8,
            max_turn_rate: 1.5,
            lookahead: 0.8,
            approach: 1.5,
            lateral_spread: 0.8,
            wall_margin: 0.15,
            min_clearance: 0.02,
            stop_speed: 0.05,
            time_step: 1.0 / 64.0,
            sample_rate: 16.0,
            max_duration: 120.0,
            position_resolution: 1e-4,
            velocity_resolution: 1e-3,
        }
    }
}

/// Why walks could not be generated.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SynthError {
    /// A parameter is out of range.
    #[error("walker config `{field}`: {reason}")]
    InvalidConfig {
        /// The parameter.
        field: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// The scenario has no route to walk.
    #[error("scenario `{scenario}` has no [[routes]]; the walker follows the first route's gates")]
    NoRoute {
        /// Scenario name.
        scenario: String,
    },
    /// No part of a gate leaves room for the body and the margin.
    #[error("route `{route}` gate {gate}: no point on it keeps the body {margin} m from every wall")]
    GateBlocked {
        /// Route name.
        route: String,
        /// Gate index.
        gate: usize,
        /// The wall margin asked for, metres.
        margin: f64,
    },
    /// A walk came too close to a wall.
    #[error("walker {walker} comes within {clearance:.3} m of a wall at t = {time:.2} s (at least {limit} m required); lower lateral_spread or max_speed, or raise max_turn_rate")]
    TooCloseToWall {
        /// Walker id.
        walker: u64,
        /// Time, seconds.
        time: f64,
        /// Clearance reached, metres.
        clearance: f64,
        /// The required clearance, metres.
        limit: f64,
    },
    /// A walk did not take the route it followed.
    #[error("walker {walker} does not take route `{route}`")]
    RouteMissed {
        /// Walker id.
        walker: u64,
        /// Route name.
        route: String,
    },
    /// A walk did not reach the goal in time.
    #[error("walker {walker} has not reached the goal after {limit} s")]
    TimedOut {
        /// Walker id.
        walker: u64,
        /// The limit, seconds.
        limit: f64,
    },
}

/// What was drawn for one walker and how its walk went.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WalkerSummary {
    /// Walker id (= trajectory id).
    pub id: u64,
    /// Preferred speed, m/s.
    pub preferred_speed: f64,
    /// Lateral offset, fraction of each gate's usable half-length.
    pub lateral_offset: f64,
    /// Start position, metres.
    pub start: Point,
    /// Duration of the walk, seconds.
    pub duration: f64,
    /// Length of the recorded path, metres.
    pub path_length: f64,
    /// Path length over duration, m/s.
    pub mean_speed: f64,
    /// Smallest clearance between body and walls, metres.
    pub min_clearance: f64,
}

/// Aggregate numbers of a batch of walks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SynthSummary {
    /// Scenario name.
    pub scenario: String,
    /// Route followed.
    pub route: String,
    /// Master seed.
    pub seed: u64,
    /// Walkers generated.
    pub walkers: usize,
    /// Samples recorded.
    pub samples: usize,
    /// Mean preferred speed, m/s.
    pub mean_preferred_speed: f64,
    /// Standard deviation of the preferred speeds, m/s.
    pub sd_preferred_speed: f64,
    /// Mean of the walkers' mean speeds (path length over duration), m/s.
    pub mean_speed: f64,
    /// Mean duration, seconds.
    pub mean_duration: f64,
    /// Smallest clearance to a wall over all walks, metres.
    pub min_clearance: f64,
    /// The walker parameters used.
    pub config: WalkerConfig,
    /// Per-walker details.
    pub per_walker: Vec<WalkerSummary>,
}

/// The walks and what was drawn for them.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthOutput {
    /// The walks, ids 0..N, recorded at `config.sample_rate`.
    pub set: TrajectorySet,
    /// Numbers for reports.
    pub summary: SynthSummary,
}

impl WalkerConfig {
    /// Checks the parameters against themselves and the scenario.
    pub fn validate(&self, scenario: &Scenario) -> Result<(), SynthError> {
        let invalid = |field: &'static str, reason: String| SynthError::InvalidConfig { field, reason };
        let positive = |field: &'static str, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(invalid(field, format!("must be finite and positive, got {value}")))
            }
        };
        let non_negative = |field: &'static str, value: f64| {
            if value.is_finite() && value >= 0.0 {
                Ok(())
            } else {
                Err(invalid(field, format!("must be finite and >= 0, got {value}")))
            }
        };
        positive("speed_mean", self.speed_mean)?;
        non_negative("speed_sd", self.speed_sd)?;
        positive("speed_min", self.speed_min)?;
        positive("speed_max", self.speed_max)?;
        if self.speed_min > self.speed_max {
            return Err(invalid("speed_min", format!("{} exceeds speed_max {}", self.speed_min, self.speed_max)));
        }
        if self.speed_max > scenario.agent.max_speed {
            return Err(invalid(
                "speed_max",
                format!(
                    "{} exceeds the scenario's agent.max_speed {}: the simulator could not walk that fast",
                    self.speed_max, scenario.agent.max_speed
                ),
            ));
        }
        positive("max_acceleration", self.max_acceleration)?;
        positive("max_turn_rate", self.max_turn_rate)?;
        positive("lookahead", self.lookahead)?;
        non_negative("approach", self.approach)?;
        if !(0.0..=1.0).contains(&self.lateral_spread) {
            return Err(invalid("lateral_spread", format!("must lie in [0, 1], got {}", self.lateral_spread)));
        }
        non_negative("wall_margin", self.wall_margin)?;
        if !self.min_clearance.is_finite() {
            return Err(invalid("min_clearance", "must be finite".into()));
        }
        positive("stop_speed", self.stop_speed)?;
        positive("time_step", self.time_step)?;
        positive("sample_rate", self.sample_rate)?;
        positive("max_duration", self.max_duration)?;
        non_negative("position_resolution", self.position_resolution)?;
        non_negative("velocity_resolution", self.velocity_resolution)?;
        let ratio = 1.0 / (self.sample_rate * self.time_step);
        if ratio < 1.0 - RATIO_TOLERANCE || (ratio - ratio.round()).abs() > RATIO_TOLERANCE {
            return Err(invalid(
                "time_step",
                format!(
                    "the sample period 1/{} s must be a whole number of time steps ({} s)",
                    self.sample_rate, self.time_step
                ),
            ));
        }
        Ok(())
    }

    /// Integration steps per recorded sample (validated to be whole).
    fn steps_per_sample(&self) -> u64 {
        (1.0 / (self.sample_rate * self.time_step)).round() as u64
    }
}

/// Generates `walkers` walks along the first route of `scenario` with master
/// seed `seed` (see the module docs). Same arguments, same walks.
pub fn synthesize(
    scenario: &Scenario,
    walkers: usize,
    seed: u64,
    config: &WalkerConfig,
) -> Result<SynthOutput, SynthError> {
    synthesize_with_progress(scenario, walkers, seed, config, |_| {})
}

/// [`synthesize`], calling `progress` with the number of walks done after
/// each one.
pub fn synthesize_with_progress(
    scenario: &Scenario,
    walkers: usize,
    seed: u64,
    config: &WalkerConfig,
    mut progress: impl FnMut(usize),
) -> Result<SynthOutput, SynthError> {
    config.validate(scenario)?;
    let route =
        scenario.routes().into_iter().next().ok_or_else(|| SynthError::NoRoute { scenario: scenario.name.clone() })?;
    let mut sensor = Sensor::of_world(&scenario.world());
    let lanes = route
        .gates
        .iter()
        .enumerate()
        .map(|(i, gate)| {
            usable_part(gate, &mut sensor, config.wall_margin).ok_or_else(|| SynthError::GateBlocked {
                route: route.name.clone(),
                gate: i,
                margin: config.wall_margin,
            })
        })
        .collect::<Result<Vec<_>, _>>()?;

    let origin = format!("pedirl demos synth --seed {seed} (scenario `{}`)", scenario.name);
    let mut trajectories = Vec::with_capacity(walkers);
    let mut per_walker = Vec::with_capacity(walkers);
    for i in 0..walkers as u64 {
        let (trajectory, summary) = walk(scenario, &route, &lanes, &mut sensor, config, seed, i, &origin)?;
        trajectories.push(trajectory);
        per_walker.push(summary);
        progress(i as usize + 1);
    }

    let n = per_walker.len().max(1) as f64;
    let mean_of = |f: fn(&WalkerSummary) -> f64| per_walker.iter().map(f).sum::<f64>() / n;
    let mean_preferred_speed = mean_of(|w| w.preferred_speed);
    let variance = per_walker.iter().map(|w| (w.preferred_speed - mean_preferred_speed).powi(2)).sum::<f64>()
        / (per_walker.len().saturating_sub(1).max(1)) as f64;
    let set = TrajectorySet {
        trajectories,
        frame_rate: Some(config.sample_rate),
        description: format!(
            "synthetic reference walks (not real people): pedirl {} demos synth, scenario `{}`, route `{}`, {walkers} walkers, seed {seed}",
            env!("CARGO_PKG_VERSION"),
            scenario.name,
            route.name
        ),
    };
    let summary = SynthSummary {
        scenario: scenario.name.clone(),
        route: route.name.clone(),
        seed,
        walkers,
        samples: set.sample_count(),
        mean_preferred_speed,
        sd_preferred_speed: variance.sqrt(),
        mean_speed: mean_of(|w| w.mean_speed),
        mean_duration: mean_of(|w| w.duration),
        min_clearance: per_walker.iter().map(|w| w.min_clearance).fold(f64::INFINITY, f64::min),
        config: config.clone(),
        per_walker,
    };
    Ok(SynthOutput { set, summary })
}

/// The usable part of a gate: its longest stretch where the body keeps
/// `margin` from every wall, as (centre, unit direction along the gate,
/// half-length).
fn usable_part(gate: &Gate, sensor: &mut Sensor, margin: f64) -> Option<(Point, Point, f64)> {
    let length = (gate.b[0] - gate.a[0]).hypot(gate.b[1] - gate.a[1]);
    let direction = [(gate.b[0] - gate.a[0]) / length, (gate.b[1] - gate.a[1]) / length];
    let points = ((length * GATE_SCAN_PER_METRE).ceil() as usize).max(1);
    let at = |k: usize| {
        let s = length * k as f64 / points as f64;
        [gate.a[0] + direction[0] * s, gate.a[1] + direction[1] * s]
    };
    // Longest run of scan points that keep the margin.
    let (mut best, mut run_start): (Option<(usize, usize)>, Option<usize>) = (None, None);
    for k in 0..=points {
        sensor.wall_readings(at(k));
        let free = sensor.clearance() >= margin;
        match (free, run_start) {
            (true, None) => run_start = Some(k),
            (false, Some(s)) => {
                if best.is_none_or(|(a, b)| k - 1 - s > b - a) {
                    best = Some((s, k - 1));
                }
                run_start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = run_start {
        if best.is_none_or(|(a, b)| points - s > b - a) {
            best = Some((s, points));
        }
    }
    let (first, last) = best?;
    let (p, q) = (at(first), at(last));
    let centre = [(p[0] + q[0]) / 2.0, (p[1] + q[1]) / 2.0];
    Some((centre, direction, (q[0] - p[0]).hypot(q[1] - p[1]) / 2.0))
}

/// A standard normal variate (Box-Muller; one of the pair is used, so each
/// walker's stream is consumed in a fixed pattern).
fn standard_normal(rng: &mut Pcg64) -> f64 {
    // 1 - u lies in (0, 1], so the logarithm is finite.
    let u1 = 1.0 - rng.random::<f64>();
    let u2 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (TAU * u2).cos()
}

/// A polyline with arc-length queries.
struct Path {
    points: Vec<Point>,
    /// Arc length at each point.
    along: Vec<f64>,
}

impl Path {
    fn new(points: Vec<Point>) -> Self {
        let mut along = Vec::with_capacity(points.len());
        let mut s = 0.0;
        along.push(0.0);
        for w in points.windows(2) {
            s += (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
            along.push(s);
        }
        Self { points, along }
    }

    fn length(&self) -> f64 {
        self.along.last().copied().unwrap_or(0.0)
    }

    /// The point at arc length `s` (clamped to the ends).
    fn at(&self, s: f64) -> Point {
        let s = s.clamp(0.0, self.length());
        let i = self.along.partition_point(|&a| a <= s).clamp(1, self.points.len() - 1);
        let (a, b) = (self.points[i - 1], self.points[i]);
        let span = self.along[i] - self.along[i - 1];
        let t = if span > 0.0 { (s - self.along[i - 1]) / span } else { 0.0 };
        [a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t]
    }

    /// Arc length of the projection of `p` onto segment `i`, and whether it
    /// lies past the segment's end.
    fn project(&self, i: usize, p: Point) -> (f64, bool) {
        let (a, b) = (self.points[i], self.points[i + 1]);
        let ab = [b[0] - a[0], b[1] - a[1]];
        let len2 = ab[0] * ab[0] + ab[1] * ab[1];
        let t = if len2 > 0.0 { ((p[0] - a[0]) * ab[0] + (p[1] - a[1]) * ab[1]) / len2 } else { 1.0 };
        (self.along[i] + t.clamp(0.0, 1.0) * len2.sqrt(), t >= 1.0)
    }
}

/// `value` rounded to a multiple of `resolution` (unchanged for 0).
fn quantize(value: f64, resolution: f64) -> f64 {
    if resolution > 0.0 {
        // Dividing by the rounded count's reciprocal would leave long
        // decimals; dividing by an exact power-of-ten count does not.
        let per_unit = (1.0 / resolution).round();
        if per_unit >= 1.0 && (per_unit * resolution - 1.0).abs() < RATIO_TOLERANCE {
            (value * per_unit).round() / per_unit
        } else {
            (value / resolution).round() * resolution
        }
    } else {
        value
    }
}

fn unit(from: Point, to: Point) -> Point {
    let d = [to[0] - from[0], to[1] - from[1]];
    let n = d[0].hypot(d[1]);
    if n > 0.0 {
        [d[0] / n, d[1] / n]
    } else {
        [1.0, 0.0]
    }
}

/// Simulates walker `id`.
#[allow(clippy::too_many_arguments)]
fn walk(
    scenario: &Scenario,
    route: &Route,
    lanes: &[(Point, Point, f64)],
    sensor: &mut Sensor,
    config: &WalkerConfig,
    seed: u64,
    id: u64,
    origin: &str,
) -> Result<(Trajectory, WalkerSummary), SynthError> {
    let mut rng = Pcg64::seed_from_u64(episode_seed(seed, id));
    let preferred_speed =
        (config.speed_mean + config.speed_sd * standard_normal(&mut rng)).clamp(config.speed_min, config.speed_max);
    let lateral_offset = if config.lateral_spread > 0.0 {
        rng.random_range(-config.lateral_spread..=config.lateral_spread)
    } else {
        0.0
    };
    let start = sample_region(&scenario.start.region, &mut rng);

    let waypoints: Vec<Point> = lanes
        .iter()
        .map(|&(centre, direction, half)| {
            let s = lateral_offset * half;
            [centre[0] + direction[0] * s, centre[1] + direction[1] * s]
        })
        .collect();
    let (first, last) = (waypoints[0], waypoints[waypoints.len() - 1]);
    // Line up with the route: along the first-to-second waypoint direction
    // (or, for a single gate, the direction the walker arrives from).
    let entry_direction = if waypoints.len() > 1 { unit(first, waypoints[1]) } else { unit(start, first) };
    let exit_direction = if waypoints.len() > 1 { unit(waypoints[waypoints.len() - 2], last) } else { entry_direction };
    let mut points =
        vec![start, [first[0] - entry_direction[0] * config.approach, first[1] - entry_direction[1] * config.approach]];
    points.extend_from_slice(&waypoints);
    points.push([last[0] + exit_direction[0] * config.approach, last[1] + exit_direction[1] * config.approach]);
    points.push(scenario.goal.center);
    let path = Path::new(points);

    let dt = config.time_step;
    let per_sample = config.steps_per_sample();
    let sample_period = 1.0 / config.sample_rate;
    let mut position = start;
    let mut speed = scenario.agent.initial_speed.min(preferred_speed);
    let first_target = path.at(config.lookahead);
    let mut heading = (first_target[1] - start[1]).atan2(first_target[0] - start[0]);
    let (mut segment, mut progress) = (0, 0.0);
    let mut min_clearance = f64::INFINITY;
    let mut samples = Vec::new();
    // Like a recording: time, position and velocity, no simulator fields
    // (the direction of the velocity orients the walker in Foxglove).
    let record = |k: u64, position: Point, speed: f64, heading: f64| TrajectorySample {
        velocity: Some([speed * heading.cos(), speed * heading.sin()].map(|v| quantize(v, config.velocity_resolution))),
        ..TrajectorySample::at(k as f64 * sample_period, position.map(|v| quantize(v, config.position_resolution)))
    };
    let mut step: u64 = 0;
    loop {
        sensor.wall_readings(position);
        let clearance = sensor.clearance();
        min_clearance = min_clearance.min(clearance);
        if clearance < config.min_clearance {
            return Err(SynthError::TooCloseToWall {
                walker: id,
                time: step as f64 * dt,
                clearance,
                limit: config.min_clearance,
            });
        }
        if step.is_multiple_of(per_sample) {
            samples.push(record(step / per_sample, position, speed, heading));
            if scenario.goal.contains(position) && speed <= config.stop_speed {
                break;
            }
        }
        if step as f64 * dt > config.max_duration {
            return Err(SynthError::TimedOut { walker: id, limit: config.max_duration });
        }

        // Pure pursuit: project on the path (never backwards), aim ahead.
        loop {
            let (s, past_end) = path.project(segment, position);
            progress = f64::max(progress, s);
            if past_end && segment + 2 < path.points.len() {
                segment += 1;
            } else {
                break;
            }
        }
        let target = path.at(progress + config.lookahead);
        let to_target = [target[0] - position[0], target[1] - position[1]];
        // At the very end the target is the walker's own spot; its
        // direction is then meaningless, so the heading is kept.
        if to_target[0].hypot(to_target[1]) > STEER_MIN_DISTANCE {
            let wanted = to_target[1].atan2(to_target[0]);
            let max_turn = config.max_turn_rate * dt;
            heading = wrap_angle(heading + wrap_angle(wanted - heading).clamp(-max_turn, max_turn));
        }
        // Brake to stop at the goal centre: v <= sqrt(2 a d) for the
        // distance d left along the path.
        let remaining = (path.length() - progress).max(0.0);
        let wanted_speed = preferred_speed.min((2.0 * config.max_acceleration * remaining).sqrt());
        let max_change = config.max_acceleration * dt;
        speed = (speed + (wanted_speed - speed).clamp(-max_change, max_change)).max(0.0);
        position = [position[0] + speed * dt * heading.cos(), position[1] + speed * dt * heading.sin()];
        step += 1;
    }

    let trajectory =
        Trajectory { id, samples, source: TrajectorySource { origin: origin.to_string(), kind: SYNTH_KIND.into() } };
    let recorded: Vec<Point> = trajectory.samples.iter().map(|s| s.position).collect();
    if !route.taken_by(&recorded) {
        return Err(SynthError::RouteMissed { walker: id, route: route.name.clone() });
    }
    let duration = trajectory.duration();
    let path_length = trajectory.path_length();
    let summary = WalkerSummary {
        id,
        preferred_speed,
        lateral_offset,
        start,
        duration,
        path_length,
        mean_speed: if duration > 0.0 { path_length / duration } else { 0.0 },
        min_clearance,
    };
    Ok((trajectory, summary))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_variates_have_unit_moments() {
        let mut rng = Pcg64::seed_from_u64(7);
        let draws: Vec<f64> = (0..20_000).map(|_| standard_normal(&mut rng)).collect();
        let mean = draws.iter().sum::<f64>() / draws.len() as f64;
        let var = draws.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / draws.len() as f64;
        assert!(mean.abs() < 0.03 && (var - 1.0).abs() < 0.05, "{mean} {var}");
    }

    #[test]
    fn corridor_gates_are_usable_between_the_walls() {
        let maze = Scenario::default_maze().unwrap();
        let mut sensor = Sensor::new(&maze.wall_segments(), maze.goal, maze.agent.radius, 3);
        let route = &maze.routes()[0];
        let (centre, direction, half) = usable_part(&route.gates[0], &mut sensor, 0.1).unwrap();
        // Walls' surfaces at 4.1 and 5.5, body 0.3, margin 0.1: 4.5 .. 5.1.
        assert!((centre[1] - 4.8).abs() < 2e-3 && (half - 0.3).abs() < 2e-3, "{centre:?} {half}");
        assert!((direction[1] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn config_is_checked_against_the_scenario() {
        let maze = Scenario::default_maze().unwrap();
        let fast = WalkerConfig { speed_max: 2.5, ..WalkerConfig::default() };
        assert!(matches!(fast.validate(&maze), Err(SynthError::InvalidConfig { field: "speed_max", .. })));
        let odd = WalkerConfig { time_step: 0.03, ..WalkerConfig::default() };
        assert!(matches!(odd.validate(&maze), Err(SynthError::InvalidConfig { field: "time_step", .. })));
        assert!(WalkerConfig::default().validate(&maze).is_ok());
    }
}
