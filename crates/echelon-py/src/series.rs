//! The time series in memory, column by column: the rows and columns `timeseries.csv` holds
//! (`echelon_sim::record`'s [`columns_for`] the run, rows chosen by its [`RowSelector`]), as
//! the f64 values the CSV writes in their shortest round-trip form, handed to NumPy without a
//! copy.

use echelon_scenario::scenario::RecordParams;
use echelon_sim::engine::{Frame, Observer};
use echelon_sim::record::{columns_for, Column, RowSelector};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Records the chosen rows of every frame into one vector per column.
pub struct ColumnRecorder {
    columns: Vec<Column>,
    selector: RowSelector,
    t: Vec<f64>,
    agent: Vec<i64>,
    values: Vec<Vec<f64>>,
}

impl ColumnRecorder {
    /// A recorder keeping the rows `filter` (a scenario's `[record]`) chooses, of the columns
    /// a run with (`network`) or without a `[network]` writes.
    pub fn new(filter: RecordParams, network: bool) -> Self {
        let columns = columns_for(network);
        Self {
            values: vec![Vec::new(); columns.len()],
            columns,
            selector: RowSelector::new(filter),
            t: Vec::new(),
            agent: Vec::new(),
        }
    }

    /// The columns as a dict of NumPy arrays in the CSV's order: `t` (float64), `agent`
    /// (int64, as in timeseries.parquet), then every column of [`columns_for`] (float64).
    pub fn into_dict(self, py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
        let columns = PyDict::new(py);
        columns.set_item("t", PyArray1::from_vec(py, self.t))?;
        columns.set_item("agent", PyArray1::from_vec(py, self.agent))?;
        for ((name, _), values) in self.columns.iter().zip(self.values) {
            columns.set_item(*name, PyArray1::from_vec(py, values))?;
        }
        Ok(columns)
    }
}

impl Observer for ColumnRecorder {
    fn observe(&mut self, frame: &Frame<'_>) {
        let Self {
            columns,
            selector,
            t,
            agent,
            values,
        } = self;
        let Some(rows) = selector.rows(frame) else {
            return;
        };
        for &i in rows {
            let a = &frame.agents[i];
            t.push(frame.t);
            agent.push(a.id as i64);
            for (column, (_, value)) in values.iter_mut().zip(columns.iter()) {
                column.push(value(a));
            }
        }
    }

    fn watch(&self) -> echelon_sim::engine::Watched {
        self.selector.watch()
    }
}
