//! Time-history tables: named columns in SI units, one row per recorded step, written as CSV
//! with round-trip float formatting so that two identical runs give identical files.
//!
//! # Streaming parts
//!
//! In a run, a participant's table streams its rows to its part file `<run_dir>/parts/<name>.csv`
//! as they are pushed ([`Table::stream_part`]): [`Table::push`] hands the row to a writer
//! thread through a bounded queue ([`STREAM_QUEUE_ROWS`] rows) and returns; the thread wakes
//! every [`FLUSH_EVERY`], takes what is queued, formats the rows and writes whole lines (so a
//! row is on disk at the latest [`FLUSH_EVERY`] after it arrived), and everything at
//! [`Table::write_part`] (the end, also after a failure or a stop). A push does not wake the
//! writer: the step loop pays a queue slot, not a wake-up and a context switch per row (the
//! vehicle and the track push every recorded step, 1000 times per simulated second in
//! `hunting`). A process
//! killed outright loses at most the rows of the last [`FLUSH_EVERY`]; a line cut by the kill
//! has no line end, and readers of parts drop it ([`read_part`]). A streaming table keeps no
//! rows in memory. The step loop waits for the disk only if the writer is a whole queue of rows
//! behind. A write error is kept and reported by [`stream_error`], so that the step loop can end
//! the run naming it.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TryRecvError, sync_channel};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

/// Period of the part writer: the longest time a streamed row waits before it is written to
/// its part file.
pub const FLUSH_EVERY: Duration = Duration::from_millis(250);

/// Rows the queue to a part writer holds before [`Table::push`] waits for the disk.
pub const STREAM_QUEUE_ROWS: usize = 1 << 16;

/// Why a part file could not be written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("{}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("writing {}", path.display())]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: the writer thread panicked", path.display())]
    WriterPanicked { path: PathBuf },
}

static STREAM_FAILED: AtomicBool = AtomicBool::new(false);
static STREAM_ERROR: Mutex<Option<String>> = Mutex::new(None);

/// The first write error of any part stream of this process, if one failed (cheap to call
/// every step: one atomic load when nothing failed).
pub fn stream_error() -> Option<String> {
    if !STREAM_FAILED.load(Ordering::Relaxed) {
        return None;
    }
    STREAM_ERROR.lock().ok().and_then(|e| e.clone())
}

fn set_stream_error(message: String) {
    if let Ok(mut e) = STREAM_ERROR.lock()
        && e.is_none()
    {
        *e = Some(message);
    }
    STREAM_FAILED.store(true, Ordering::Relaxed);
}

/// The writer of one streamed part file.
struct PartStream {
    path: PathBuf,
    tx: Option<SyncSender<Vec<f64>>>,
    thread: Option<JoinHandle<Result<(), OutputError>>>,
    /// How often the writer has woken up (its periods and the final wake of `close`).
    #[cfg(test)]
    wakes: Arc<AtomicUsize>,
}

impl std::fmt::Debug for PartStream {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "PartStream({})", self.path.display())
    }
}

impl PartStream {
    fn open(path: PathBuf, columns: &[String]) -> Result<Self, OutputError> {
        let io = |source| OutputError::Io {
            path: path.clone(),
            source,
        };
        let mut file = std::fs::File::create(&path).map_err(io)?;
        writeln!(file, "{}", columns.join(",")).map_err(io)?;
        let (tx, rx) = sync_channel::<Vec<f64>>(STREAM_QUEUE_ROWS);
        let name = path.clone();
        let wakes = Arc::new(AtomicUsize::new(0));
        let counter = Arc::clone(&wakes);
        let thread = std::thread::Builder::new()
            .name("part-writer".into())
            .spawn(move || write_rows(file, &name, rx, &counter))
            .map_err(io)?;
        Ok(Self {
            path,
            tx: Some(tx),
            thread: Some(thread),
            #[cfg(test)]
            wakes,
        })
    }

    fn send(&self, row: Vec<f64>) {
        if let Some(tx) = &self.tx {
            // Fails only when the writer gave up after a write error, which it reported.
            let _ = tx.send(row);
        }
    }

    /// Writes what is queued and closes the file.
    fn close(&mut self) -> Result<(), OutputError> {
        self.tx = None;
        match self.thread.take() {
            Some(t) => {
                // The writer sleeps until its next period: wake it now, it finds the queue
                // closed after the last rows.
                t.thread().unpark();
                t.join().unwrap_or_else(|_| {
                    Err(OutputError::WriterPanicked {
                        path: self.path.clone(),
                    })
                })
            }
            None => Ok(()),
        }
    }
}

impl Drop for PartStream {
    fn drop(&mut self) {
        let _ = self.close();
    }
}

/// The writer thread: every [`FLUSH_EVERY`] (or when [`PartStream::close`] wakes it) it
/// takes the queued rows, formats them and writes whole lines; after a write error it keeps
/// draining the queue (so no pusher waits) and reports it.
fn write_rows(
    mut file: std::fs::File,
    path: &Path,
    rx: Receiver<Vec<f64>>,
    wakes: &AtomicUsize,
) -> Result<(), OutputError> {
    let mut buf = String::new();
    let mut failed: Option<OutputError> = None;
    loop {
        std::thread::park_timeout(FLUSH_EVERY);
        wakes.fetch_add(1, Ordering::Relaxed);
        let closed = loop {
            match rx.try_recv() {
                Ok(row) => {
                    if failed.is_none() {
                        format_row(&row, &mut buf);
                    }
                    if buf.len() >= 1 << 20 {
                        flush_rows(&mut file, path, &mut buf, &mut failed);
                    }
                }
                Err(TryRecvError::Empty) => break false,
                Err(TryRecvError::Disconnected) => break true,
            }
        };
        flush_rows(&mut file, path, &mut buf, &mut failed);
        if closed {
            return failed.map_or(Ok(()), Err);
        }
    }
}

/// Writes the formatted lines of `buf` (unless an earlier write failed) and empties it.
fn flush_rows(file: &mut std::fs::File, path: &Path, buf: &mut String, failed: &mut Option<OutputError>) {
    if failed.is_none()
        && !buf.is_empty()
        && let Err(source) = file.write_all(buf.as_bytes())
    {
        let e = OutputError::Write {
            path: path.to_path_buf(),
            source,
        };
        set_stream_error(crate::error_chain(&e));
        *failed = Some(e);
    }
    buf.clear();
}

/// One CSV line of a row (round-trip float formatting), with its line end.
fn format_row(row: &[f64], line: &mut String) {
    use std::fmt::Write as _;
    for (i, v) in row.iter().enumerate() {
        if i > 0 {
            line.push(',');
        }
        let _ = write!(line, "{v:?}");
    }
    line.push('\n');
}

/// A table of signals; the first column is `t` (s).
#[derive(Debug, Default)]
pub struct Table {
    pub columns: Vec<String>,
    pub rows: Vec<Vec<f64>>,
    /// Set by [`Table::stream_part`]: rows go to the part file instead of `rows`.
    stream: Option<PartStream>,
}

impl Clone for Table {
    /// A copy of the columns and the rows held in memory (a copy never streams).
    fn clone(&self) -> Self {
        Self {
            columns: self.columns.clone(),
            rows: self.rows.clone(),
            stream: None,
        }
    }
}

/// A part file read back ([`read_part`]).
#[derive(Debug, Clone)]
pub struct Part {
    pub table: Table,
    /// A last line without its line end (cut by a kill) was dropped.
    pub dropped_truncated_line: bool,
}

/// Reads a part file written by [`Table::stream_part`] or [`Table::write_part`]: a last line
/// without its line end is a line cut by a kill and is dropped, never parsed.
pub fn read_part(path: &Path) -> std::io::Result<Part> {
    read_part_text(path).map(|p| p.part)
}

/// A part file read back with its text ([`read_part_text`]): the complete lines, header first.
#[derive(Debug, Clone)]
pub struct PartText {
    pub part: Part,
    pub text: String,
}

/// [`read_part`] that also keeps the complete lines' text (to join parts without formatting
/// their numbers again: the text is what [`Table::write_csv`] would write for the rows).
pub fn read_part_text(path: &Path) -> std::io::Result<PartText> {
    // A part is a regular file: a device or a pipe in its place (a link to /dev/zero, say)
    // would be read for ever.
    if !std::fs::metadata(path)?.is_file() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("{}: not a regular file", path.display()),
        ));
    }
    let mut text = std::fs::read_to_string(path)?;
    let (keep, dropped) = match text.rfind('\n') {
        Some(i) if i + 1 < text.len() => (i + 1, true),
        Some(_) => (text.len(), false),
        None => (0, !text.is_empty()),
    };
    text.truncate(keep);
    if text.is_empty() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("{}: no complete header line", path.display()),
        ));
    }
    let table = Table::parse_csv(&text, path)?;
    Ok(PartText {
        part: Part {
            table,
            dropped_truncated_line: dropped,
        },
        text,
    })
}

impl Table {
    pub fn new(columns: Vec<String>) -> Self {
        Self {
            columns,
            rows: Vec::new(),
            stream: None,
        }
    }

    /// Appends a row; it must have one value per column. A streaming table hands it to its
    /// writer (module docs) instead of keeping it.
    pub fn push(&mut self, row: Vec<f64>) {
        debug_assert_eq!(row.len(), self.columns.len());
        match &self.stream {
            Some(s) => s.send(row),
            None => self.rows.push(row),
        }
    }

    /// From now on streams the rows to `<run_dir>/parts/<name>.csv` (module docs); rows pushed
    /// before are written first.
    pub fn stream_part(&mut self, run_dir: &Path, name: &str) -> Result<(), OutputError> {
        let dir = run_dir.join("parts");
        std::fs::create_dir_all(&dir).map_err(|source| OutputError::Io {
            path: dir.clone(),
            source,
        })?;
        let stream = PartStream::open(dir.join(format!("{name}.csv")), &self.columns)?;
        for row in self.rows.drain(..) {
            stream.send(row);
        }
        self.stream = Some(stream);
        Ok(())
    }

    /// Whether the rows go to a part file.
    pub fn is_streaming(&self) -> bool {
        self.stream.is_some()
    }

    /// Index of a column.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// Values of one column.
    pub fn series(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.column(name)?;
        Some(self.rows.iter().map(|r| r[i]).collect())
    }

    pub fn write_csv(&self, path: &Path) -> std::io::Result<()> {
        let file = std::fs::File::create(path)?;
        let mut w = std::io::BufWriter::new(file);
        writeln!(w, "{}", self.columns.join(","))?;
        let mut line = String::new();
        for row in &self.rows {
            line.clear();
            format_row(row, &mut line);
            w.write_all(line.as_bytes())?;
        }
        w.flush()
    }

    /// Writes the table as `<run_dir>/parts/<name>.csv`, the part of the run's time histories
    /// that one process owns (the launcher joins the parts). A streaming table writes what it
    /// still holds and closes its file (it then keeps further rows in memory).
    pub fn write_part(&mut self, run_dir: &Path, name: &str) -> Result<(), OutputError> {
        if let Some(mut stream) = self.stream.take() {
            return stream.close();
        }
        let dir = run_dir.join("parts");
        std::fs::create_dir_all(&dir).map_err(|source| OutputError::Io {
            path: dir.clone(),
            source,
        })?;
        let path = dir.join(format!("{name}.csv"));
        self.write_csv(&path).map_err(|source| OutputError::Io { path, source })
    }

    pub fn read_csv(path: &Path) -> std::io::Result<Self> {
        let text = std::fs::read_to_string(path)?;
        Self::parse_csv(&text, path)
    }

    fn parse_csv(text: &str, path: &Path) -> std::io::Result<Self> {
        let mut lines = text.lines();
        let bad =
            |msg: String| std::io::Error::new(std::io::ErrorKind::InvalidData, format!("{}: {msg}", path.display()));
        let columns: Vec<String> = lines
            .next()
            .ok_or_else(|| bad("empty file".into()))?
            .split(',')
            .map(String::from)
            .collect();
        let mut rows = Vec::new();
        for (i, line) in lines.enumerate() {
            let row: Result<Vec<f64>, _> = line.split(',').map(str::parse::<f64>).collect();
            let row = row.map_err(|e| bad(format!("line {}: {e}", i + 2)))?;
            if row.len() != columns.len() {
                return Err(bad(format!(
                    "line {}: {} values for {} columns",
                    i + 2,
                    row.len(),
                    columns.len()
                )));
            }
            rows.push(row);
        }
        Ok(Self {
            columns,
            rows,
            stream: None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Instant;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("railcosim-output-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("scratch");
        dir
    }

    fn sample(n: usize) -> Table {
        let mut t = Table::new(vec!["t".into(), "a".into()]);
        for i in 0..n {
            t.push(vec![i as f64 * 1e-3, (i as f64).sin() / 3.0]);
        }
        t
    }

    /// A streamed part holds the same bytes as the whole table written at once.
    #[test]
    fn a_streamed_part_equals_the_written_table() {
        let dir = scratch("stream");
        let whole = sample(500);
        let mut whole_w = whole.clone();
        whole_w.write_part(&dir, "whole").expect("write");
        let mut streamed = Table::new(whole.columns.clone());
        streamed.push(whole.rows[0].clone());
        streamed.stream_part(&dir, "streamed").expect("stream");
        for r in &whole.rows[1..] {
            streamed.push(r.clone());
        }
        assert!(streamed.rows.is_empty(), "a streaming table keeps no rows");
        streamed.write_part(&dir, "streamed").expect("close");
        let a = std::fs::read(dir.join("parts/whole.csv")).expect("whole");
        let b = std::fs::read(dir.join("parts/streamed.csv")).expect("streamed");
        assert_eq!(a, b);
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// Rows reach the file within FLUSH_EVERY while the table is still open.
    #[test]
    fn streamed_rows_are_on_disk_before_the_end() {
        let dir = scratch("flush");
        let mut t = Table::new(vec!["t".into()]);
        t.stream_part(&dir, "p").expect("stream");
        t.push(vec![1.0]);
        let path = dir.join("parts/p.csv");
        let deadline = Instant::now() + FLUSH_EVERY * 20;
        while std::fs::read_to_string(&path).unwrap_or_default() != "t\n1.0\n" {
            assert!(
                Instant::now() < deadline,
                "the row was not written within {:?}",
                FLUSH_EVERY * 20
            );
            std::thread::sleep(Duration::from_millis(5));
        }
        t.write_part(&dir, "p").expect("close");
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// Pushing rows does not wake the writer: 20 000 rows pushed as fast as they come cost a
    /// handful of writer wake-ups (its periods), not one per row, and all reach the file.
    #[test]
    fn pushed_rows_do_not_wake_the_writer() {
        let dir = scratch("wakes");
        let mut t = Table::new(vec!["t".into(), "a".into()]);
        t.stream_part(&dir, "p").expect("stream");
        let started = Instant::now();
        let n = 20_000;
        for i in 0..n {
            t.push(vec![i as f64, 0.5]);
        }
        let elapsed = started.elapsed();
        let wakes = t.stream.as_ref().map_or(0, |s| s.wakes.load(Ordering::Relaxed));
        // The writer's own periods while the rows were pushed, plus slack for a slow machine.
        let periods = (elapsed.as_secs_f64() / FLUSH_EVERY.as_secs_f64()).ceil() as usize;
        assert!(
            wakes <= periods + 2,
            "{wakes} writer wake-ups for {n} rows pushed in {elapsed:?} (periods: {periods})"
        );
        t.write_part(&dir, "p").expect("close");
        let text = std::fs::read_to_string(dir.join("parts/p.csv")).expect("part");
        assert_eq!(text.lines().count(), n + 1);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_truncated_last_line_is_dropped() {
        let dir = scratch("truncated");
        let path = dir.join("p.csv");
        std::fs::write(&path, "t,a\n0.0,1.0\n0.001,2.5\n0.002,3.").expect("write");
        let p = read_part(&path).expect("read");
        assert!(p.dropped_truncated_line);
        assert_eq!(p.table.rows, vec![vec![0.0, 1.0], vec![0.001, 2.5]]);
        std::fs::write(&path, "t,a\n0.0,1.0\n").expect("write");
        let p = read_part(&path).expect("read");
        assert!(!p.dropped_truncated_line);
        assert_eq!(p.table.rows.len(), 1);
        std::fs::write(&path, "t,").expect("write");
        assert!(read_part(&path).is_err(), "no complete header");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_part_that_is_not_a_regular_file_is_refused() {
        let e = read_part(Path::new("/dev/zero"))
            .map(|_| ())
            .expect_err("a device is no part");
        assert!(e.to_string().contains("not a regular file"), "{e}");
    }
}
