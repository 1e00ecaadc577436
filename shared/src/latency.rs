//! Latency instrumentation: HDR histograms of (receive time − send time) per hop, of the full
//! step exchange and of compute times, in ns of CLOCK_MONOTONIC.
//!
//! Each process writes its histograms to `<run>/latency/<role>.hist` (one line per hop:
//! name, tab, hex of the HDR V2 serialisation); the launcher merges hops of the same name.
//!
//! A recorded value first goes to a short buffer of its hop ([`PENDING`] values) and enters
//! the histogram when the buffer is full or the histograms are written: a histogram of this
//! range and precision is some 200 KiB of counts, and a step's few records into it, each a
//! cache miss after the other processes have run on the core, cost more than the rest of the
//! instrumentation; a batch touches the counts once per [`PENDING`] values.

use std::collections::BTreeMap;
use std::path::Path;

use hdrhistogram::Histogram;
use hdrhistogram::serialization::{Deserializer, Serializer, V2Serializer};

use crate::error::SdkError;

/// Histograms of one process, addressed by a small index.
pub struct LatencyRecorder {
    role: String,
    hops: Vec<Hop>,
    counts: Vec<(String, u64)>,
}

/// Values a hop buffers before they enter its histogram.
pub const PENDING: usize = 1024;

/// One hop: its histogram and the values not yet in it.
struct Hop {
    name: String,
    histogram: Histogram<u64>,
    pending: Vec<u64>,
}

impl Hop {
    fn flush(&mut self) {
        for &ns in &self.pending {
            self.histogram.saturating_record(ns);
        }
        self.pending.clear();
    }
}

/// Count of a participant's wake-ups during the steps (its voluntary context switches, as the
/// kernel counts them), written with the histograms ([`LatencyRecorder::count`]).
pub const WAKE_UPS: &str = "wake-ups";
/// Count of the waits that the safety net ended (`participant::WAKE_SAFETY_NET`) and that
/// then found what they waited for: wake-ups that were due but did not come (lost, or a
/// sender that does not ring). A wait the net ends with nothing there yet is not counted.
pub const NET_RESCUES: &str = "safety-net rescues";

/// Highest value tracked, ns (10 s); larger values are clamped.
const MAX_NS: u64 = 10_000_000_000;

pub fn new_histogram() -> Histogram<u64> {
    Histogram::new_with_bounds(1, MAX_NS, 3).expect("static histogram bounds are valid")
}

impl LatencyRecorder {
    pub fn new(role: &str) -> Self {
        Self {
            role: role.to_string(),
            hops: Vec::new(),
            counts: Vec::new(),
        }
    }

    /// Index of the hop `name`, created on first use.
    pub fn hop(&mut self, name: &str) -> usize {
        if let Some(i) = self.hops.iter().position(|h| h.name == name) {
            return i;
        }
        self.hops.push(Hop {
            name: name.to_string(),
            histogram: new_histogram(),
            pending: Vec::with_capacity(PENDING),
        });
        self.hops.len() - 1
    }

    pub fn record(&mut self, hop: usize, ns: u64) {
        if let Some(h) = self.hops.get_mut(hop) {
            h.pending.push(ns.clamp(1, MAX_NS));
            if h.pending.len() >= PENDING {
                h.flush();
            }
        }
    }

    /// Sets the count `name` (summed over the processes by [`read_counts`]).
    pub fn count(&mut self, name: &str, value: u64) {
        match self.counts.iter_mut().find(|(n, _)| n == name) {
            Some((_, v)) => *v = value,
            None => self.counts.push((name.to_string(), value)),
        }
    }

    /// Writes `<run_dir>/latency/<role>.hist`.
    pub fn write(&mut self, run_dir: &Path) -> Result<(), SdkError> {
        self.hops.iter_mut().for_each(Hop::flush);
        let dir = run_dir.join("latency");
        let path = dir.join(format!("{}.hist", self.role));
        let io = |source| SdkError::Io {
            path: path.clone(),
            source,
        };
        std::fs::create_dir_all(&dir).map_err(io)?;
        let mut text = String::new();
        for Hop { name, histogram: h, .. } in &self.hops {
            let mut bytes = Vec::new();
            V2Serializer::new()
                .serialize(h, &mut bytes)
                .map_err(|e| SdkError::model(format!("serialising histogram {name}: {e:?}")))?;
            text.push_str(name);
            text.push('\t');
            for b in bytes {
                text.push_str(&format!("{b:02x}"));
            }
            text.push('\n');
        }
        for (name, value) in &self.counts {
            text.push_str(&format!("{COUNT_TAG}\t{name}\t{value}\n"));
        }
        std::fs::write(&path, text).map_err(io)
    }
}

/// Reads and merges all `<run>/latency/*.hist` files by hop name.
pub fn read_all(run_dir: &Path) -> std::io::Result<BTreeMap<String, Histogram<u64>>> {
    let mut merged: BTreeMap<String, Histogram<u64>> = BTreeMap::new();
    let dir = run_dir.join("latency");
    if !dir.exists() {
        return Ok(merged);
    }
    let mut paths: Vec<_> = std::fs::read_dir(&dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    paths.sort();
    for path in paths {
        if path.extension().and_then(|e| e.to_str()) != Some("hist") {
            continue;
        }
        for line in std::fs::read_to_string(&path)?.lines() {
            let Some((name, hex)) = line.split_once('\t') else {
                continue;
            };
            let bytes: Option<Vec<u8>> = (0..hex.len() / 2)
                .map(|i| u8::from_str_radix(hex.get(2 * i..2 * i + 2)?, 16).ok())
                .collect();
            let Some(bytes) = bytes else { continue };
            let Ok(h) = Deserializer::new().deserialize::<u64, _>(&mut bytes.as_slice()) else {
                continue;
            };
            let entry = merged.entry(name.to_string()).or_insert_with(new_histogram);
            let _ = entry.add(&h);
        }
    }
    Ok(merged)
}

/// First field of a count line of a `.hist` file (never a histogram's hex).
const COUNT_TAG: &str = "#count";

/// Reads and sums the counts of all `<run>/latency/*.hist` files by name.
pub fn read_counts(run_dir: &Path) -> std::io::Result<BTreeMap<String, u64>> {
    let mut sums = BTreeMap::new();
    let dir = run_dir.join("latency");
    if !dir.exists() {
        return Ok(sums);
    }
    for entry in std::fs::read_dir(&dir)? {
        let path = entry?.path();
        if path.extension().and_then(|e| e.to_str()) != Some("hist") {
            continue;
        }
        for line in std::fs::read_to_string(&path)?.lines() {
            let mut f = line.split('\t');
            if f.next() != Some(COUNT_TAG) {
                continue;
            }
            if let (Some(name), Some(Ok(v))) = (f.next(), f.next().map(str::parse::<u64>)) {
                *sums.entry(name.to_string()).or_insert(0) += v;
            }
        }
    }
    Ok(sums)
}

/// Latency at every half percentile from 0 to 99 % of a histogram: (percentile %, µs).
pub fn quantile_curve(h: &Histogram<u64>) -> Vec<(f64, f64)> {
    (0..=198)
        .map(|i| {
            let q = i as f64 * 0.5;
            (q, h.value_at_quantile(q / 100.0) as f64 * 1e-3)
        })
        .collect()
}

/// p50, p90, p99, max and count of a histogram, ns.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Quantiles {
    pub p50_ns: u64,
    pub p90_ns: u64,
    pub p99_ns: u64,
    pub max_ns: u64,
    pub samples: u64,
}

impl Quantiles {
    pub fn of(h: &Histogram<u64>) -> Self {
        Self {
            p50_ns: h.value_at_quantile(0.5),
            p90_ns: h.value_at_quantile(0.9),
            p99_ns: h.value_at_quantile(0.99),
            max_ns: h.max(),
            samples: h.len(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn write_and_merge_round_trip() {
        let dir = std::env::temp_dir().join(format!("railcosim-lat-{}", std::process::id()));
        let mut a = LatencyRecorder::new("contact.0");
        let h = a.hop("vehicle→contact");
        // More than a buffer's worth (PENDING): values from the buffer and the histogram.
        for v in 1..=1000 {
            a.record(h, v * 1000);
            a.record(h, v * 1000);
        }
        a.write(&dir).unwrap();
        let mut b = LatencyRecorder::new("contact.1");
        let h = b.hop("vehicle→contact");
        b.record(h, 5_000_000);
        b.write(&dir).unwrap();
        let merged = read_all(&dir).unwrap();
        let q = Quantiles::of(&merged["vehicle→contact"]);
        assert_eq!(q.samples, 2001);
        assert!((q.p50_ns as f64 - 500_000.0).abs() < 2_500.0, "{q:?}"); // 3 significant digits
        assert!(q.max_ns >= 4_990_000);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
