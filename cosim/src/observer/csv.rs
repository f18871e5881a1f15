//! CSV recording off the stepping thread: rows are copied into chunks of plain numbers, and a
//! writer thread turns them into text (shortest round-trip floats) and writes the file.
//! Formatting 19 numbers costs more than a coupled step, so the writer can fall behind; then the
//! stepping thread formats the chunk itself instead of waiting, and the two share the work.

use crate::execution::{ColumnKind, Observer};
use anyhow::{Context, Result, anyhow};
use std::io::Write;
use std::path::Path;
use std::sync::mpsc::{Receiver, Sender, SyncSender, TrySendError, channel, sync_channel};
use std::thread::JoinHandle;

/// Rows per chunk handed to the writer.
const CHUNK_ROWS: usize = 1024;
/// Blocks that may wait for the writer before the stepping thread formats one itself.
const QUEUED_BLOCKS: usize = 2;

/// What the writer receives, in file order.
enum Block {
    /// Rows of numbers, for the writer to format.
    Numbers(Vec<f64>),
    /// Rows the stepping thread formatted while the writer was behind.
    Text(Vec<u8>),
}

/// `time,<instance>.<variable>,...`, one row per communication point.
pub struct CsvObserver {
    /// Values of `time` + the columns, row after row.
    chunk: Vec<f64>,
    width: usize,
    full: Option<SyncSender<Block>>,
    /// Blocks the writer is done with, to be filled again (no allocation per chunk).
    returned: Receiver<Block>,
    spare_numbers: Vec<Vec<f64>>,
    spare_text: Vec<Vec<u8>>,
    number: zmij::Buffer,
    writer: Option<JoinHandle<Result<()>>>,
    /// Column kinds when not all are Real (time excluded).
    kinds: Option<Vec<ColumnKind>>,
    /// Rows with String columns, formatted on the stepping thread.
    text: Vec<u8>,
    text_rows: usize,
}

impl CsvObserver {
    /// A CSV file with a `time` column and `columns`, every value written as a Real.
    pub fn create(path: &Path, columns: &[String]) -> Result<CsvObserver> {
        Self::create_typed(path, columns, &[])
    }

    /// Integer and Boolean columns as whole numbers, String columns as quoted text; `kinds`
    /// empty means every column is Real.
    pub fn create_typed(
        path: &Path,
        columns: &[String],
        kinds: &[ColumnKind],
    ) -> Result<CsvObserver> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        }
        let file =
            std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?;
        let what = path.display().to_string();
        let mut csv =
            Self::to_writer(file, columns).map_err(|e| e.context(format!("writing {what}")))?;
        csv.set_kinds(kinds)?;
        Ok(csv)
    }

    /// Write each column as its type (integers, booleans as 0/1, quoted strings).
    pub fn set_kinds(&mut self, kinds: &[ColumnKind]) -> Result<()> {
        if kinds.is_empty() || kinds.iter().all(|k| *k == ColumnKind::Real) {
            self.kinds = None;
            return Ok(());
        }
        if kinds.len() + 1 != self.width {
            anyhow::bail!(
                "{} column kinds for {} columns",
                kinds.len(),
                self.width - 1
            );
        }
        self.kinds = Some(kinds.to_vec());
        Ok(())
    }

    /// The same text into any writer (the benchmarks use `std::io::sink()`).
    pub fn to_writer(
        mut out: impl Write + Send + 'static,
        columns: &[String],
    ) -> Result<CsvObserver> {
        // The header goes through the csv crate: names may need quoting. Rows are numbers only.
        let mut header = ::csv::Writer::from_writer(Vec::new());
        header.write_field("time")?;
        for c in columns {
            header.write_field(c)?;
        }
        header.write_record(None::<&[u8]>)?;
        out.write_all(&header.into_inner().context("CSV header")?)?;
        let width = columns.len() + 1;
        let (full, blocks) = sync_channel(QUEUED_BLOCKS);
        let (give_back, returned) = channel();
        let writer = std::thread::Builder::new()
            .name("csv writer".into())
            .spawn(move || write_blocks(out, width, blocks, give_back))
            .context("starting the CSV writer thread")?;
        Ok(CsvObserver {
            chunk: Vec::with_capacity(CHUNK_ROWS * width),
            width,
            full: Some(full),
            returned,
            spare_numbers: Vec::new(),
            spare_text: Vec::new(),
            number: zmij::Buffer::new(),
            writer: Some(writer),
            kinds: None,
            text: Vec::new(),
            text_rows: 0,
        })
    }

    fn hand_over(&mut self) -> Result<()> {
        while let Ok(block) = self.returned.try_recv() {
            match block {
                Block::Numbers(numbers) => self.spare_numbers.push(numbers),
                Block::Text(text) => self.spare_text.push(text),
            }
        }
        let next = self
            .spare_numbers
            .pop()
            .unwrap_or_else(|| Vec::with_capacity(CHUNK_ROWS * self.width));
        let chunk = std::mem::replace(&mut self.chunk, next);
        let Some(full) = self.full.take() else {
            return Err(self.stopped());
        };
        let sent = match full.try_send(Block::Numbers(chunk)) {
            Ok(()) => Ok(()),
            Err(TrySendError::Full(Block::Numbers(mut chunk))) => {
                // The writer is behind: format here rather than wait for it.
                let mut text = self.spare_text.pop().unwrap_or_default();
                format_rows(&mut self.number, self.width, &chunk, &mut text);
                chunk.clear();
                self.spare_numbers.push(chunk);
                full.send(Block::Text(text)).map_err(|_| ())
            }
            Err(_) => Err(()),
        };
        if sent.is_err() {
            return Err(self.stopped());
        }
        self.full = Some(full);
        Ok(())
    }

    /// The writer has stopped: its error says why.
    fn stopped(&mut self) -> anyhow::Error {
        self.full = None;
        self.join()
            .err()
            .unwrap_or_else(|| anyhow!("the CSV writer has stopped"))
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

/// Append the rows of `chunk` as CSV text.
fn format_rows(number: &mut zmij::Buffer, width: usize, chunk: &[f64], text: &mut Vec<u8>) {
    text.reserve(chunk.len() * 24);
    for row in chunk.chunks_exact(width) {
        for v in row {
            text.extend_from_slice(number.format(*v).as_bytes());
            text.push(b',');
        }
        // The row's last comma becomes its end of line.
        *text.last_mut().expect("a row has the time at least") = b'\n';
    }
}

/// One value of a typed column (never a String one).
fn format_typed(number: &mut zmij::Buffer, kind: ColumnKind, v: f64, text: &mut Vec<u8>) {
    match kind {
        ColumnKind::Real => text.extend_from_slice(number.format(v).as_bytes()),
        // Integers and Booleans are exact in f64.
        _ => text.extend_from_slice((v as i64).to_string().as_bytes()),
    }
}

/// A String field as RFC 4180 says: quoted when it holds a comma, quote or line break.
fn format_text(s: &str, text: &mut Vec<u8>) {
    if s.contains([',', '"', '\n', '\r']) {
        text.push(b'"');
        text.extend_from_slice(s.replace('"', "\"\"").as_bytes());
        text.push(b'"');
    } else {
        text.extend_from_slice(s.as_bytes());
    }
}

/// Each block is written in one call (no per-row copies).
fn write_blocks(
    mut out: impl Write,
    width: usize,
    blocks: Receiver<Block>,
    give_back: Sender<Block>,
) -> Result<()> {
    let mut number = zmij::Buffer::new();
    let mut text = Vec::new();
    for block in blocks {
        let done = match block {
            Block::Numbers(mut chunk) => {
                format_rows(&mut number, width, &chunk, &mut text);
                out.write_all(&text)?;
                text.clear();
                chunk.clear();
                Block::Numbers(chunk)
            }
            Block::Text(mut formatted) => {
                out.write_all(&formatted)?;
                formatted.clear();
                Block::Text(formatted)
            }
        };
        // The observer may be gone already; then the block is simply dropped.
        let _ = give_back.send(done);
    }
    out.flush()?;
    Ok(())
}

impl CsvObserver {
    /// A typed row, formatted here (rows with text cannot go to the writer as numbers).
    fn record_typed(&mut self, time: f64, values: &[f64], texts: &[String]) -> Result<()> {
        let kinds = self.kinds.as_ref().expect("typed");
        if values.len() != kinds.len() {
            anyhow::bail!(
                "a row of {} values for {} columns",
                values.len(),
                kinds.len()
            );
        }
        self.text
            .extend_from_slice(self.number.format(time).as_bytes());
        let mut t = texts.iter();
        for (v, k) in values.iter().zip(kinds) {
            self.text.push(b',');
            match k {
                k if k.is_text() => {
                    format_text(t.next().map_or("", |s| s.as_str()), &mut self.text)
                }
                k => format_typed(&mut self.number, *k, *v, &mut self.text),
            }
        }
        self.text.push(b'\n');
        self.text_rows += 1;
        if self.text_rows >= CHUNK_ROWS {
            self.send_text()?;
        }
        Ok(())
    }

    fn send_text(&mut self) -> Result<()> {
        self.text_rows = 0;
        let block = std::mem::take(&mut self.text);
        let Some(full) = self.full.as_ref() else {
            return Err(self.stopped());
        };
        if full.send(Block::Text(block)).is_err() {
            return Err(self.stopped());
        }
        Ok(())
    }
}

impl Observer for CsvObserver {
    fn record_with_text(&mut self, time: f64, values: &[f64], texts: &[String]) -> Result<()> {
        if self.kinds.is_some() {
            return self.record_typed(time, values, texts);
        }
        self.record(time, values)
    }

    fn record(&mut self, time: f64, values: &[f64]) -> Result<()> {
        if self.kinds.is_some() {
            return self.record_typed(time, values, &[]);
        }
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
        if self.full.is_some() && !self.text.is_empty() {
            self.send_text()?;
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

    /// A writer whose bytes the test can read back; fails once `limit` bytes are written;
    /// takes `delay` per write (a slow disk, so that the stepping thread formats some chunks).
    #[derive(Clone)]
    struct Shared {
        bytes: Arc<Mutex<Vec<u8>>>,
        limit: usize,
        delay: std::time::Duration,
    }

    impl Write for Shared {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            std::thread::sleep(self.delay);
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
            delay: std::time::Duration::ZERO,
        }
    }

    #[test]
    fn rows_over_several_chunks_read_back_exactly() {
        let slow = Shared {
            delay: std::time::Duration::from_millis(20),
            ..shared(usize::MAX)
        };
        for out in [shared(usize::MAX), slow] {
            rows_read_back(out);
        }
    }

    fn rows_read_back(out: Shared) {
        let columns = ["a.x".to_string(), "b,y".to_string()];
        let mut csv = CsvObserver::to_writer(out.clone(), &columns).unwrap();
        let rows = 9 * CHUNK_ROWS + 17;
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
    fn typed_columns_are_whole_numbers_and_quoted_text() {
        let out = shared(usize::MAX);
        let columns = ["r", "i", "b", "s"].map(::std::string::String::from);
        let mut csv = CsvObserver::to_writer(out.clone(), &columns).unwrap();
        use ColumnKind::*;
        csv.set_kinds(&[Real, Integer, Boolean, String]).unwrap();
        let texts = ["plain", "a,b", "say \"hi\"", "two\nlines"];
        for (k, t) in texts.iter().enumerate() {
            csv.record_with_text(
                k as f64 * 0.5,
                &[0.1, -3.0, 1.0, f64::NAN],
                &[t.to_string()],
            )
            .unwrap();
        }
        csv.finish().unwrap();
        let text = ::std::string::String::from_utf8(out.bytes.lock().unwrap().clone()).unwrap();
        assert_eq!(
            text,
            "time,r,i,b,s\n0.0,0.1,-3,1,plain\n0.5,0.1,-3,1,\"a,b\"\n1.0,0.1,-3,1,\"say \"\"hi\"\"\"\n1.5,0.1,-3,1,\"two\nlines\"\n"
        );
        let mut reader = ::csv::Reader::from_reader(text.as_bytes());
        let read: Vec<::std::string::String> = reader
            .records()
            .map(|r| r.unwrap()[4].to_string())
            .collect();
        assert_eq!(read, texts);
    }

    #[test]
    fn a_row_of_the_wrong_width_is_refused() {
        let mut csv = CsvObserver::to_writer(std::io::sink(), &["v".to_string()]).unwrap();
        let e = csv.record(0.0, &[1.0, 2.0]).unwrap_err();
        assert!(e.to_string().contains("2 values for 1 columns"), "{e}");
    }
}
