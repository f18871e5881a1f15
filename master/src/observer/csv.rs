//! CSV recording off the stepping thread: rows are copied into chunks of plain numbers, and a
//! writer thread turns them into text (shortest round-trip floats) and writes the file. Formatting
//! 19 numbers costs more than a coupled step, so on a machine with a second core this keeps it
//! out of the loop; the loop only waits when the writer falls more than a few chunks behind.

use crate::execution::Observer;
use anyhow::{Context, Result, anyhow};
use std::io::{BufWriter, Write};
use std::path::Path;
use std::sync::mpsc::{Receiver, SyncSender, channel, sync_channel};
use std::thread::JoinHandle;

/// Rows per chunk handed to the writer.
const CHUNK_ROWS: usize = 1024;
/// Full chunks that may wait for the writer before `record` blocks.
const QUEUED_CHUNKS: usize = 4;

/// `time,<instance>.<variable>,...`, one row per communication point.
pub struct CsvObserver {
    /// Values of `time` + the columns, row after row.
    chunk: Vec<f64>,
    width: usize,
    full: Option<SyncSender<Vec<f64>>>,
    /// Chunks the writer is done with, to be filled again (no allocation per chunk).
    empty: Receiver<Vec<f64>>,
    writer: Option<JoinHandle<Result<()>>>,
}

impl CsvObserver {
    pub fn create(path: &Path, columns: &[String]) -> Result<CsvObserver> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        }
        let file =
            std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?;
        let what = path.display().to_string();
        Self::to_writer(file, columns).map_err(|e| e.context(format!("writing {what}")))
    }

    /// The same text into any writer (the benchmarks use `std::io::sink()`).
    pub fn to_writer(
        writer: impl Write + Send + 'static,
        columns: &[String],
    ) -> Result<CsvObserver> {
        // The header goes through the csv crate: names may need quoting. Rows are numbers only.
        let mut header = ::csv::Writer::from_writer(Vec::new());
        header.write_field("time")?;
        for c in columns {
            header.write_field(c)?;
        }
        header.write_record(None::<&[u8]>)?;
        let mut out = BufWriter::with_capacity(1 << 16, writer);
        out.write_all(&header.into_inner().context("CSV header")?)?;
        let width = columns.len() + 1;
        let (full, chunks) = sync_channel::<Vec<f64>>(QUEUED_CHUNKS);
        let (give_back, empty) = channel();
        let writer = std::thread::Builder::new()
            .name("csv writer".into())
            .spawn(move || write_rows(out, width, chunks, give_back))
            .context("starting the CSV writer thread")?;
        Ok(CsvObserver {
            chunk: Vec::with_capacity(CHUNK_ROWS * width),
            width,
            full: Some(full),
            empty,
            writer: Some(writer),
        })
    }

    fn hand_over(&mut self) -> Result<()> {
        let next = self
            .empty
            .try_recv()
            .unwrap_or_else(|_| Vec::with_capacity(CHUNK_ROWS * self.width));
        let chunk = std::mem::replace(&mut self.chunk, next);
        let sent = self.full.as_ref().map(|full| full.send(chunk).is_ok());
        if sent == Some(true) {
            return Ok(());
        }
        // The writer stopped: its error says why.
        self.full = None;
        Err(self
            .join()
            .err()
            .unwrap_or_else(|| anyhow!("the CSV writer has stopped")))
    }

    fn join(&mut self) -> Result<()> {
        match self.writer.take() {
            Some(handle) => handle
                .join()
                .map_err(|_| anyhow!("the CSV writer thread panicked"))?,
            None => Ok(()),
        }
    }
}

fn write_rows(
    mut out: BufWriter<impl Write>,
    width: usize,
    chunks: Receiver<Vec<f64>>,
    give_back: std::sync::mpsc::Sender<Vec<f64>>,
) -> Result<()> {
    let mut number = zmij::Buffer::new();
    let mut line = Vec::with_capacity(32 * width);
    for mut chunk in chunks {
        for row in chunk.chunks_exact(width) {
            line.clear();
            for (i, v) in row.iter().enumerate() {
                if i > 0 {
                    line.push(b',');
                }
                line.extend_from_slice(number.format(*v).as_bytes());
            }
            line.push(b'\n');
            out.write_all(&line)?;
        }
        chunk.clear();
        // The observer may be gone already; then the chunk is simply dropped.
        let _ = give_back.send(chunk);
    }
    out.flush()?;
    Ok(())
}

impl Observer for CsvObserver {
    fn record(&mut self, time: f64, values: &[f64]) -> Result<()> {
        if values.len() + 1 != self.width {
            anyhow::bail!(
                "a row of {} values for {} columns",
                values.len(),
                self.width - 1
            );
        }
        self.chunk.push(time);
        self.chunk.extend_from_slice(values);
        if self.chunk.len() >= CHUNK_ROWS * self.width {
            self.hand_over()?;
        }
        Ok(())
    }

    /// Write what is left and wait until the file is flushed; later calls do nothing.
    fn finish(&mut self) -> Result<()> {
        if self.full.is_some() && !self.chunk.is_empty() {
            self.hand_over()?;
        }
        self.full = None;
        self.join()
    }
}

impl Drop for CsvObserver {
    fn drop(&mut self) {
        let _ = self.finish();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::{Arc, Mutex};

    /// A writer whose bytes the test can read back; fails once `limit` bytes are written.
    #[derive(Clone)]
    struct Shared {
        bytes: Arc<Mutex<Vec<u8>>>,
        limit: usize,
    }

    impl Write for Shared {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            let mut bytes = self.bytes.lock().unwrap();
            if bytes.len() + buf.len() > self.limit {
                return Err(std::io::Error::other("disk full"));
            }
            bytes.extend_from_slice(buf);
            Ok(buf.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    fn shared(limit: usize) -> Shared {
        Shared {
            bytes: Arc::default(),
            limit,
        }
    }

    #[test]
    fn rows_over_several_chunks_read_back_exactly() {
        let out = shared(usize::MAX);
        let columns = ["a.x".to_string(), "b,y".to_string()];
        let mut csv = CsvObserver::to_writer(out.clone(), &columns).unwrap();
        let rows = 3 * CHUNK_ROWS + 17;
        let value = |k: usize| [(k as f64).sqrt() * 1e-7, -1.0 / (k as f64 + 3.0)];
        for k in 0..rows {
            csv.record(k as f64 * 0.01, &value(k)).unwrap();
        }
        csv.finish().unwrap();
        csv.finish().unwrap();
        let text = String::from_utf8(out.bytes.lock().unwrap().clone()).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some("time,a.x,\"b,y\""));
        for k in 0..rows {
            let fields: Vec<f64> = lines
                .next()
                .unwrap()
                .split(',')
                .map(|f| f.parse().unwrap())
                .collect();
            let [x, y] = value(k);
            assert_eq!(fields, [k as f64 * 0.01, x, y], "row {k}");
        }
        assert_eq!(lines.next(), None);
    }

    #[test]
    fn a_failing_writer_is_reported_by_record_or_finish() {
        let mut csv = CsvObserver::to_writer(shared(100_000), &["v".to_string()]).unwrap();
        let mut failure = None;
        for k in 0..100 * CHUNK_ROWS {
            if let Err(e) = csv.record(k as f64, &[1.0 / 3.0]) {
                failure = Some(e);
                break;
            }
        }
        let failure = failure.or_else(|| csv.finish().err()).expect("an error");
        assert!(format!("{failure:#}").contains("disk full"), "{failure:#}");
    }

    #[test]
    fn a_row_of_the_wrong_width_is_refused() {
        let mut csv = CsvObserver::to_writer(std::io::sink(), &["v".to_string()]).unwrap();
        let e = csv.record(0.0, &[1.0, 2.0]).unwrap_err();
        assert!(e.to_string().contains("2 values for 1 columns"), "{e}");
    }
}
