//! Campaigns: many runs of one base scenario, varied along axes (sweeps) and by random draws
//! (Monte Carlo), stored crash-safely and summarised statistically.
//!
//! - [`design`]: the design points of a campaign. Axes are [`design::Range`]s (linear or
//!   log); designs are a full factorial [`design::grid`] of level indices, or unit
//!   coordinates from [`design::random_unit`], [`design::latin_hypercube`] or
//!   [`design::sobol`] (Joe–Kuo direction numbers, scipy's unscrambled points), mapped onto
//!   the axes by [`design::map_unit`].
//! - [`stats`]: the statistics of a design point's runs: [`stats::describe`] (mean, sample
//!   standard deviation, Student-t 95 % interval of the mean, type-7 quantiles), the
//!   [`stats::wilson`] interval of a success rate, and [`stats::pareto_front`] of two
//!   minimised objectives.
//!
//!
//! Both are pure maths: no I/O, no panics on input, and the same arguments give the same bits
//! on any thread count. Random draws come from [`echelon_model::random::SplitMix64`] streams
//! keyed by (seed, point, dimension). On them:
//!
//! - [`spec`]: the campaign file (checked, errors located by line and column);
//! - [`plan`]: the campaign planned against its base scenario (points, draws, each run's
//!   scenario), with [`draws`] for the per-run random variables;
//! - [`runner`] and [`store`]: the runs, in parallel, into a crash-safe SQLite store, one
//!   transaction per run, resumed where a stopped campaign left off; [`metrics`] says what is
//!   kept of each run;
//! - [`summary`] and [`table`]: the statistics per design point, and the results as one
//!   table for export.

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
