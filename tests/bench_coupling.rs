//! `railcosim bench coupling --json` runs the transports, the floor and the payload sweep and
//! reports their quantiles and wake-ups.

use railcosim_tests::{railcosim, scratch};

#[test]
fn coupling_bench_reports_every_transport() {
    let plots = scratch("bench-plot");
    let out = railcosim()
        .args([
            "bench",
            "coupling",
            "--steps",
            "300",
            "--contacts",
            "2",
            // Block at once, so that every wake-up is one the kernel counts (a participant
            // that finds its data while polling with yields is woken by nobody).
            "--spin-us",
            "0",
            "--floor",
            "--payload-kb",
            "1,64",
            "--sweep-steps",
            "50",
            "--json",
            "--ops",
            "--plot",
        ])
        .arg(&plots)
        .output()
        .expect("railcosim runs");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON on stdout");
    for transport in ["iceoryx2", "uds", "tcp"] {
        let t = &v[transport];
        let (p50, p99) = (t["p50_ns"].as_u64().unwrap(), t["p99_ns"].as_u64().unwrap());
        assert!(p50 > 0 && p99 >= p50, "{transport}: {t}");
        assert_eq!(t["samples"].as_u64(), Some(300), "{transport}");
        for hop in ["vehicle→contact", "track→contact", "contact→vehicle", "contact→track"] {
            assert_eq!(t["hops"][hop]["samples"].as_u64(), Some(600), "{transport} {hop}");
        }
    }
    // Every process wakes at most once per step on the step board (2 contacts + vehicle +
    // track; a wait longer than the 1 ms safety net under load adds one); with iceoryx2-events
    // every message rings.
    let wakes = |t: &str| v[t]["wakes_per_step"].as_f64().unwrap_or(f64::NAN);
    assert!(wakes("iceoryx2") <= 1.25 * 4.0, "{}", v["iceoryx2"]);
    assert!(wakes("iceoryx2-events") > 0.0 && wakes("uds") > 0.0, "{v}");
    assert_eq!(v["iceoryx2"]["transport"], "iceoryx2");
    // Every process spends CPU time in its steps (getrusage of every process, summed): more
    // than nothing, and no more than both cores for the longest step (plus the clock's tick).
    for t in ["iceoryx2", "uds", "tcp", "floor"] {
        let cpu = v[t]["cpu_us_per_step"].as_f64().unwrap_or(f64::NAN);
        let max_us = v[t]["max_ns"].as_f64().unwrap() * 1e-3;
        assert!(cpu > 0.0 && cpu <= 2.0 * max_us + 100.0, "{t}: {}", v[t]);
    }
    // `--ops`: every operation timed, each a positive time below a millisecond per call.
    let ops = v["iceoryx2_ops"].as_array().expect("iceoryx2_ops");
    assert_eq!(ops.len(), 6, "{ops:?}");
    for o in ops {
        let ns = o["median_ns"].as_f64().unwrap_or(f64::NAN);
        assert!(ns > 0.0 && ns < 1e6, "{o}");
    }
    assert_eq!(v["floor"]["samples"].as_u64(), Some(300));
    let ratio = v["ratio_to_floor"]["iceoryx2"].as_f64().expect("ratio to the floor");
    let expected = v["iceoryx2"]["p50_ns"].as_f64().unwrap() / v["floor"]["p50_ns"].as_f64().unwrap();
    assert!((ratio - expected).abs() < 1e-9 * expected, "{ratio} vs {expected}");
    let sweep = v["payload_sweep"].as_array().expect("payload_sweep");
    assert_eq!(sweep.len(), 2);
    for (row, kb) in sweep.iter().zip([1, 64]) {
        assert_eq!(row["payload_kb"].as_u64(), Some(kb));
        for t in ["iceoryx2", "uds", "tcp"] {
            let (p50, p99) = (row[t]["p50_ns"].as_u64().unwrap(), row[t]["p99_ns"].as_u64().unwrap());
            assert!(p50 > 0 && p99 >= p50, "{kb} KiB {t}: {row}");
        }
    }
    for stem in ["coupling_step_exchange", "coupling_payload"] {
        for ext in ["png", "svg"] {
            let f = plots.join(format!("{stem}.{ext}"));
            assert!(std::fs::metadata(&f).is_ok_and(|m| m.len() > 1000), "{}", f.display());
        }
    }
}
