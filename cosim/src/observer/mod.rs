//! Observers of a run: a CSV file, or a table kept in memory.

mod csv;

pub use csv::CsvObserver;

use crate::execution::Observer;
use anyhow::Result;

/// Rows kept in memory, for metrics and plots.
#[derive(Debug, Clone, Default)]
pub struct Table {
    pub columns: Vec<String>,
    pub time: Vec<f64>,
    pub values: Vec<Vec<f64>>,
}

impl Table {
    /// An empty table with these columns (an execution's [`columns`](crate::execution::Execution::columns)).
    pub fn new(columns: &[String]) -> Table {
        Table {
            columns: columns.to_vec(),
            time: Vec::new(),
            values: Vec::new(),
        }
    }

    /// One column's values over the run, by its `instance.variable` name.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.columns.iter().position(|c| c == name)?;
        Some(self.values.iter().map(|r| r[i]).collect())
    }
}

impl Observer for Table {
    fn record(&mut self, time: f64, values: &[f64]) -> Result<()> {
        self.time.push(time);
        self.values.push(values.to_vec());
        Ok(())
    }
}

/// Both at once.
pub struct Tee<'a>(pub &'a mut dyn Observer, pub &'a mut dyn Observer);

impl Observer for Tee<'_> {
    fn record(&mut self, time: f64, values: &[f64]) -> Result<()> {
        self.0.record(time, values)?;
        self.1.record(time, values)
    }

    fn finish(&mut self) -> Result<()> {
        self.0.finish()?;
        self.1.finish()
    }
}
