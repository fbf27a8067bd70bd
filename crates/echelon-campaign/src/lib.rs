//! Campaigns: many runs of one base scenario, varied along axes (sweeps) and by random draws
//! (Monte Carlo), stored crash-safely and summarised statistically.
//!
//! - [`design`]: the design points of a campaign (full grid, random, Latin hypercube, Sobol).
//! - [`stats`]: the statistics of a design point's runs (mean, confidence intervals,
//!   quantiles, success rates, Pareto fronts).

pub mod design;
pub mod draws;
pub mod metrics;
pub mod plan;
pub mod runner;
pub mod spec;
pub mod stats;
pub mod store;
pub mod summary;
pub mod table;
