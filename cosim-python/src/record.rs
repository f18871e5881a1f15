//! A run recorded in memory for numpy: the numeric columns row by row in the byte layout of a
//! numpy structured array (time float64, then each column as float64, int64 or bool, packed), so
//! that the result is that array without copying it again; text columns (String, and Int64 and
//! UInt64 digit for digit) beside it as Python strings and ints.

use anyhow::Result;
use cosim::execution::{ColumnKind, Observer};
use pyo3::prelude::*;
use pyo3::types::{PyByteArray, PyList};

/// Where a column lives: at a byte offset in each packed row, or in a text list.
#[derive(Clone, Copy)]
enum Place {
    Float(usize),
    Int(usize),
    Bool(usize),
    Text(usize),
}

pub struct Recorder {
    pub names: Vec<String>,
    kinds: Vec<ColumnKind>,
    places: Vec<Place>,
    row_size: usize,
    /// Every row's numbers, packed (native byte order).
    rows: Vec<u8>,
    texts: Vec<Vec<String>>,
}

impl Recorder {
    pub fn new(names: Vec<String>, kinds: &[ColumnKind]) -> Recorder {
        let mut offset = 8; // time
        let mut text_columns = 0;
        let places = kinds
            .iter()
            .map(|k| {
                let (place, size) = match k {
                    _ if k.is_text() => {
                        text_columns += 1;
                        (Place::Text(text_columns - 1), 0)
                    }
                    ColumnKind::Integer => (Place::Int(offset), 8),
                    ColumnKind::Boolean => (Place::Bool(offset), 1),
                    _ => (Place::Float(offset), 8),
                };
                offset += size;
                place
            })
            .collect();
        Recorder {
            names,
            kinds: kinds.to_vec(),
            places,
            row_size: offset,
            rows: Vec::new(),
            texts: vec![Vec::new(); text_columns],
        }
    }

    /// Room for `points` rows, so that a run of known length grows its buffer once.
    pub fn reserve(&mut self, points: usize) {
        self.rows.reserve(points.saturating_mul(self.row_size));
        for t in &mut self.texts {
            t.reserve(points);
        }
    }

    pub fn clear(&mut self) {
        self.rows.clear();
        for t in &mut self.texts {
            t.clear();
        }
    }

    fn len(&self) -> usize {
        self.rows.len() / self.row_size
    }

    /// `(fields, rows, texts)`: the numeric fields as `(name, "f8"|"i8"|"?")` in order, time first;
    /// their rows as one bytearray in that layout; and the text columns as `(position, name, kind,
    /// values)`, position counting the columns after time (kind "str" or "int").
    #[allow(clippy::type_complexity)]
    pub fn to_python<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(
        Vec<(String, &'static str)>,
        Bound<'py, PyByteArray>,
        Bound<'py, PyList>,
    )> {
        let mut fields = vec![("time".to_string(), "f8")];
        let texts = PyList::empty(py);
        for (i, ((name, kind), place)) in self
            .names
            .iter()
            .zip(&self.kinds)
            .zip(&self.places)
            .enumerate()
        {
            match *place {
                Place::Float(_) => fields.push((name.clone(), "f8")),
                Place::Int(_) => fields.push((name.clone(), "i8")),
                Place::Bool(_) => fields.push((name.clone(), "?")),
                Place::Text(t) => {
                    let values = PyList::empty(py);
                    for text in &self.texts[t] {
                        append_text(&values, *kind, text)?;
                    }
                    let kind = if *kind == ColumnKind::Integer64 {
                        "int"
                    } else {
                        "str"
                    };
                    texts.append((i, name, kind, values))?;
                }
            }
        }
        Ok((fields, PyByteArray::new(py, &self.rows), texts))
    }

    /// The last row's values (`None` before any), in column order, for a sweep's result.
    pub fn last_row<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let row = PyList::empty(py);
        let n = self.len();
        let last = n
            .checked_sub(1)
            .map(|k| &self.rows[k * self.row_size..n * self.row_size]);
        for (kind, place) in self.kinds.iter().zip(&self.places) {
            let Some(bytes) = last else {
                row.append(py.None())?;
                continue;
            };
            let eight = |at: usize| <[u8; 8]>::try_from(&bytes[at..at + 8]).expect("8 bytes");
            match *place {
                Place::Float(at) => row.append(f64::from_ne_bytes(eight(at)))?,
                Place::Int(at) => row.append(i64::from_ne_bytes(eight(at)))?,
                Place::Bool(at) => row.append(bytes[at] != 0)?,
                Place::Text(t) => match self.texts[t].last() {
                    Some(text) => append_text(&row, *kind, text)?,
                    None => row.append(py.None())?,
                },
            }
        }
        Ok(row)
    }
}

/// Int64 and UInt64 as Python ints (their digits exactly), String as str.
fn append_text(list: &Bound<'_, PyList>, kind: ColumnKind, text: &str) -> PyResult<()> {
    match (kind, text.parse::<i128>()) {
        (ColumnKind::Integer64, Ok(n)) => list.append(n),
        _ => list.append(text),
    }
}

impl Observer for Recorder {
    #[inline]
    fn record(&mut self, time: f64, values: &[f64]) -> Result<()> {
        self.rows.extend_from_slice(&time.to_ne_bytes());
        for (place, &v) in self.places.iter().zip(values) {
            match *place {
                Place::Float(_) => self.rows.extend_from_slice(&v.to_ne_bytes()),
                // Whole numbers within i32 travel exactly in the f64 row.
                Place::Int(_) => self.rows.extend_from_slice(&(v as i64).to_ne_bytes()),
                Place::Bool(_) => self.rows.push(u8::from(v != 0.0)),
                Place::Text(_) => {}
            }
        }
        Ok(())
    }

    fn record_with_text(&mut self, time: f64, values: &[f64], texts: &[String]) -> Result<()> {
        self.record(time, values)?;
        for (column, text) in self.texts.iter_mut().zip(texts) {
            column.push(text.clone());
        }
        Ok(())
    }
}
