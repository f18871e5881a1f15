//! A run recorded in memory by column, each in its own type, for numpy: numbers as the bytes of
//! one array per column (float64, int64, bool), text as Python strings.

use anyhow::Result;
use cosim::execution::{ColumnKind, Observer};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyList};

/// One column's values over the run.
enum Values {
    Numbers(Vec<f64>),
    Texts(Vec<String>),
}

pub struct Recorder {
    pub names: Vec<String>,
    kinds: Vec<ColumnKind>,
    pub time: Vec<f64>,
    columns: Vec<Values>,
}

impl Recorder {
    pub fn new(names: Vec<String>, kinds: &[ColumnKind]) -> Recorder {
        let columns = kinds
            .iter()
            .map(|k| {
                if k.is_text() {
                    Values::Texts(Vec::new())
                } else {
                    Values::Numbers(Vec::new())
                }
            })
            .collect();
        Recorder {
            names,
            kinds: kinds.to_vec(),
            time: Vec::new(),
            columns,
        }
    }

    /// The recording so far, leaving this one empty with the same columns.
    pub fn take(&mut self) -> Recorder {
        let empty = Recorder::new(self.names.clone(), &self.kinds);
        std::mem::replace(self, empty)
    }

    pub fn clear(&mut self) {
        self.time.clear();
        for c in &mut self.columns {
            match c {
                Values::Numbers(v) => v.clear(),
                Values::Texts(v) => v.clear(),
            }
        }
    }

    /// `[(name, kind, data)]` with `time` first: data is the bytes of a native-endian float64,
    /// int64 or bool array, or a list of str (String columns), or of int (Int64 and UInt64).
    pub fn to_python<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        let bytes_of = |v: &[u8]| PyBytes::new(py, v).into_any();
        let floats =
            |v: &[f64]| bytes_of(&v.iter().flat_map(|x| x.to_ne_bytes()).collect::<Vec<_>>());
        list.append(("time", "float64", floats(&self.time)))?;
        for ((name, kind), values) in self.names.iter().zip(&self.kinds).zip(&self.columns) {
            let (kind, data) = match (kind, values) {
                (ColumnKind::Real, Values::Numbers(v)) => ("float64", floats(v)),
                (ColumnKind::Integer, Values::Numbers(v)) => {
                    // Whole numbers within i32 travel exactly in the f64 row.
                    let ints: Vec<u8> = v.iter().flat_map(|x| (*x as i64).to_ne_bytes()).collect();
                    ("int64", bytes_of(&ints))
                }
                (ColumnKind::Boolean, Values::Numbers(v)) => {
                    let bools: Vec<u8> = v.iter().map(|x| u8::from(*x != 0.0)).collect();
                    ("bool", bytes_of(&bools))
                }
                (ColumnKind::Integer64, Values::Texts(v)) => {
                    let ints = PyList::empty(py);
                    for text in v {
                        // The digits exactly, whether they fit i64 or only u64.
                        match text.parse::<i128>() {
                            Ok(n) => ints.append(n)?,
                            Err(_) => ints.append(text)?,
                        }
                    }
                    ("int", ints.into_any())
                }
                (_, Values::Texts(v)) => ("str", PyList::new(py, v)?.into_any()),
                (_, Values::Numbers(v)) => ("float64", floats(v)),
            };
            list.append((name, kind, data))?;
        }
        Ok(list)
    }

    /// The last row's values (`None` before any), in column order, for a sweep's result.
    pub fn last_row<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let row = PyList::empty(py);
        for (kind, values) in self.kinds.iter().zip(&self.columns) {
            match values {
                Values::Numbers(v) => match (kind, v.last()) {
                    (_, None) => row.append(py.None())?,
                    (ColumnKind::Integer, Some(x)) => row.append(*x as i64)?,
                    (ColumnKind::Boolean, Some(x)) => row.append(*x != 0.0)?,
                    (_, Some(x)) => row.append(*x)?,
                },
                Values::Texts(v) => match (kind, v.last()) {
                    (_, None) => row.append(py.None())?,
                    (ColumnKind::Integer64, Some(t)) => match t.parse::<i128>() {
                        Ok(n) => row.append(n)?,
                        Err(_) => row.append(t)?,
                    },
                    (_, Some(t)) => row.append(t)?,
                },
            }
        }
        Ok(row)
    }
}

impl Observer for Recorder {
    fn record(&mut self, time: f64, values: &[f64]) -> Result<()> {
        self.time.push(time);
        for (c, v) in self.columns.iter_mut().zip(values) {
            if let Values::Numbers(numbers) = c {
                numbers.push(*v);
            }
        }
        Ok(())
    }

    fn record_with_text(&mut self, time: f64, values: &[f64], texts: &[String]) -> Result<()> {
        self.record(time, values)?;
        let mut texts = texts.iter();
        for c in &mut self.columns {
            if let Values::Texts(column) = c {
                column.push(texts.next().cloned().unwrap_or_default());
            }
        }
        Ok(())
    }
}
