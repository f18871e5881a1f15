//! Observers of a run: a CSV file, or a table kept in memory.

use crate::execution::Observer;
use anyhow::{Context, Result};
use std::io::{BufWriter, Write};
use std::path::Path;

/// `time,<instance>.<variable>,...`, one row per communication point, shortest round-trip floats.
/// The header goes through the csv crate (names may need quoting); rows are numbers only, so
/// they are written straight into the buffer.
pub struct CsvObserver {
    writer: BufWriter<std::fs::File>,
    number: zmij::Buffer,
}

impl CsvObserver {
    pub fn create(path: &Path, columns: &[String]) -> Result<CsvObserver> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        }
        let file =
            std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?;
        let mut header = csv::Writer::from_writer(Vec::new());
        header.write_field("time")?;
        for c in columns {
            header.write_field(c)?;
        }
        header.write_record(None::<&[u8]>)?;
        let mut writer = BufWriter::with_capacity(1 << 16, file);
        writer.write_all(&header.into_inner().context("CSV header")?)?;
        Ok(CsvObserver {
            writer,
            number: zmij::Buffer::new(),
        })
    }

    /// Flush everything written so far (also done on drop, but this reports errors).
    pub fn finish(&mut self) -> Result<()> {
        self.writer.flush()?;
        Ok(())
    }
}

impl Observer for CsvObserver {
    fn record(&mut self, time: f64, values: &[f64]) -> Result<()> {
        self.writer.write_all(self.number.format(time).as_bytes())?;
        for v in values {
            self.writer.write_all(b",")?;
            self.writer.write_all(self.number.format(*v).as_bytes())?;
        }
        self.writer.write_all(b"\n")?;
        Ok(())
    }
}

/// Rows kept in memory, for metrics and plots.
#[derive(Debug, Clone, Default)]
pub struct Table {
    pub columns: Vec<String>,
    pub time: Vec<f64>,
    pub values: Vec<Vec<f64>>,
}

impl Table {
    pub fn new(columns: &[String]) -> Table {
        Table {
            columns: columns.to_vec(),
            time: Vec::new(),
            values: Vec::new(),
        }
    }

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
}
