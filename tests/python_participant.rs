//! Replacing one contact process by the Python participant of `examples/python` (iceoryx2's
//! PyPI package): same histories as the built-in contact, and a participant of another
//! protocol version is refused at the handshake naming both versions.
//!
//! The test makes its own virtual environment under the target folder. Where the iceoryx2
//! package cannot be installed (no registry), the two end-to-end tests fail saying why,
//! unless skipping is allowed explicitly with `RAILCOSIM_ALLOW_PYTHON_SKIP=1` (CI does not
//! set it). The mirror's sizes and layout hash are compared with Rust's offline (plain
//! `python3` and ctypes, no iceoryx2).

use std::path::PathBuf;
use std::process::Command;
use std::sync::OnceLock;

use railcosim_tests::{bin_dir, run, scratch, timeseries};

/// Set to `1` to let the Python participant tests pass without running where the iceoryx2
/// package cannot be installed.
const ALLOW_SKIP: &str = "RAILCOSIM_ALLOW_PYTHON_SKIP";

/// The venv's python with iceoryx2, or `None` (skip) when that is impossible and skipping is
/// allowed; otherwise the test fails naming the cause.
fn python() -> Option<PathBuf> {
    match python_venv() {
        Ok(py) => Some(py),
        Err(why) if std::env::var(ALLOW_SKIP).is_ok_and(|v| v == "1") => {
            eprintln!("SKIP ({ALLOW_SKIP}=1): {why}");
            None
        }
        Err(why) => {
            panic!("{why}; the Python participant cannot be tested (set {ALLOW_SKIP}=1 to skip these tests explicitly)")
        }
    }
}

/// Why the Python participant cannot run here.
#[derive(Debug, Clone, Copy)]
enum NoPython {
    Venv,
    Package,
}

impl std::fmt::Display for NoPython {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            NoPython::Venv => "`python3 -m venv` failed",
            NoPython::Package => "the PyPI package iceoryx2==0.10.0 cannot be installed here",
        })
    }
}

fn python_venv() -> Result<PathBuf, NoPython> {
    static PY: OnceLock<Result<PathBuf, NoPython>> = OnceLock::new();
    PY.get_or_init(|| {
        let venv = bin_dir().join("py-venv");
        let py = venv.join("bin").join("python");
        let ok = |py: &PathBuf| {
            Command::new(py)
                .args(["-c", "import iceoryx2"])
                .output()
                .is_ok_and(|o| o.status.success())
        };
        if ok(&py) {
            return Ok(py);
        }
        let made = Command::new("python3")
            .arg("-m")
            .arg("venv")
            .arg(&venv)
            .status()
            .is_ok_and(|s| s.success());
        if !made {
            return Err(NoPython::Venv);
        }
        let installed = Command::new(&py)
            .args(["-m", "pip", "install", "--quiet", "iceoryx2==0.10.0"])
            .status()
            .is_ok_and(|s| s.success());
        if !installed || !ok(&py) {
            return Err(NoPython::Package);
        }
        Ok(py)
    })
    .clone()
}

fn participant_command(py: &PathBuf, extra: &str) -> String {
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../examples/python/linear_contact.py");
    let script = script.canonicalize().expect("examples/python/linear_contact.py exists");
    format!("{} {} {extra}", py.display(), script.display())
}

#[test]
fn python_contact_gives_the_same_history() {
    let Some(py) = python() else { return };
    let rust_dir = scratch("py-ref");
    let py_dir = scratch("py-replaced");
    let common = [
        "single-wheelset",
        "--set",
        "run.duration=0.6",
        "--set",
        "vehicle.speed=60",
        // Start against the right flange (wheel 1, the replaced one) so that the flange
        // stop is compared too.
        "--set",
        "vehicle.initial_lateral=-0.008",
        "--set",
        "contact.flange_clearance=0.006",
    ];
    let (out, _) = run(&rust_dir, &common);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let replace = format!("contact.1={}", participant_command(&py, ""));
    let mut args = common.to_vec();
    args.extend(["--replace", &replace]);
    let (out, summary) = run(&py_dir, &args);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let summary = summary.unwrap();
    let procs = summary["processes"].as_array().unwrap();
    assert!(
        procs
            .iter()
            .any(|p| p["role"] == "contact.1" && p["command"].as_str().unwrap().contains("linear_contact.py"))
    );
    let a = timeseries(&rust_dir).series("ws1.y").unwrap();
    let b = timeseries(&py_dir).series("ws1.y").unwrap();
    assert_eq!(a.len(), b.len());
    assert!(a.iter().any(|v| v.abs() > 1e-4), "the history must move");
    let flange = timeseries(&py_dir).series("c1.fy_flange").unwrap();
    assert!(
        flange.iter().any(|f| *f > 1e4),
        "the right flange must be in contact at first"
    );
    let diff = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    assert!(diff < 1e-9, "max |Δ ws1.y| = {diff}");
}

#[test]
fn participant_of_another_protocol_version_is_refused_naming_both() {
    let Some(py) = python() else { return };
    let dir = scratch("py-version");
    let replace = format!("contact.1={}", participant_command(&py, "--protocol-version 99"));
    let (out, summary) = run(
        &dir,
        &["single-wheelset", "--set", "run.duration=0.2", "--replace", &replace],
    );
    assert!(!out.status.success());
    let e = String::from_utf8_lossy(&out.stderr);
    let ours = railcosim_shared::PROTOCOL_VERSION;
    assert!(
        e.contains("protocol version 99") && e.contains(&format!("protocol version {ours}")),
        "{e}"
    );
    assert!(e.contains("contact.1"), "{e}");
    assert_eq!(summary.unwrap()["status"], "failed");
}

/// The ctypes mirror of `examples/python/railcosim_protocol.py` against the Rust messages:
/// size and alignment of every message, type names, constants and the layout hash.
/// Offline: plain `python3` (standard library only), no iceoryx2.
#[test]
fn python_mirror_matches_the_rust_layout() {
    use railcosim_shared::protocol as p;
    use std::mem::{align_of, size_of};
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../examples/python");
    let script = r#"
import ctypes, json, sys
sys.path.insert(0, sys.argv[1])
import railcosim_protocol as p
out = {n: [ctypes.sizeof(getattr(p, n)), ctypes.alignment(getattr(p, n))]
       for n in ["Header", "WheelState", "WheelStates", "RailState", "RailStates", "Patch",
                 "ContactResult", "Status", "Control"]}
out["names"] = {n: getattr(p, n).type_name() for n in
                ["WheelStates", "RailStates", "ContactResult", "Status", "Control"]}
out["consts"] = [p.PROTOCOL_VERSION, p.MAX_WHEELS, p.MAX_PATCHES, p.FLEX_SLOTS, p.MAGIC]
out["offsets"] = {n: {f[0]: getattr(getattr(p, n), f[0]).offset for f in getattr(p, n)._fields_}
                  for n in ["Header", "WheelState", "Status", "Control"]}
out["layout_hash"] = p.layout_hash()
out["layout_hash_99"] = p.layout_hash(99)
print(json.dumps(out))
"#;
    let out = Command::new("python3")
        .arg("-c")
        .arg(script)
        .arg(&dir)
        .output()
        .expect("python3 runs (needed for the Python mirror test)");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON from python3");
    let rust: [(&str, usize, usize); 9] = [
        ("Header", size_of::<p::Header>(), align_of::<p::Header>()),
        ("WheelState", size_of::<p::WheelState>(), align_of::<p::WheelState>()),
        ("WheelStates", size_of::<p::WheelStates>(), align_of::<p::WheelStates>()),
        ("RailState", size_of::<p::RailState>(), align_of::<p::RailState>()),
        ("RailStates", size_of::<p::RailStates>(), align_of::<p::RailStates>()),
        ("Patch", size_of::<p::Patch>(), align_of::<p::Patch>()),
        (
            "ContactResult",
            size_of::<p::ContactResult>(),
            align_of::<p::ContactResult>(),
        ),
        ("Status", size_of::<p::Status>(), align_of::<p::Status>()),
        ("Control", size_of::<p::Control>(), align_of::<p::Control>()),
    ];
    for (name, size, align) in rust {
        assert_eq!(
            (v[name][0].as_u64(), v[name][1].as_u64()),
            (Some(size as u64), Some(align as u64)),
            "{name}: Python (size, alignment) {} vs Rust ({size}, {align})",
            v[name]
        );
    }
    for name in ["WheelStates", "RailStates", "ContactResult", "Status", "Control"] {
        assert_eq!(v["names"][name], format!("railcosim::{name}"), "type name of {name}");
    }
    assert_eq!(
        v["consts"],
        serde_json::json!([
            p::PROTOCOL_VERSION,
            p::MAX_WHEELS,
            p::MAX_PATCHES,
            p::FLEX_SLOTS,
            p::MAGIC
        ]),
        "PROTOCOL_VERSION, MAX_WHEELS, MAX_PATCHES, FLEX_SLOTS, MAGIC"
    );
    // Field offsets of the header, the wheel state and the lifecycle messages (a field of
    // another type but the same padded size changes no size, only offsets).
    macro_rules! offsets {
        ($t:ty, $name:literal, [$($f:ident),*]) => {
            $(
                assert_eq!(
                    v["offsets"][$name][stringify!($f)].as_u64(),
                    Some(std::mem::offset_of!($t, $f) as u64),
                    "offset of {}.{}", $name, stringify!($f)
                );
            )*
        };
    }
    offsets!(
        p::Header,
        "Header",
        [protocol_version, sender, layout_hash, run_id, step, send_time_ns]
    );
    offsets!(
        p::WheelState,
        "WheelState",
        [
            origin,
            angles,
            velocity,
            angular_velocity,
            spin_angle,
            spin_rate,
            section_origin,
            section_rotation,
            section_velocity,
            section_angular_velocity,
            nominal_contact,
            nominal_radius,
            flex
        ]
    );
    offsets!(
        p::Status,
        "Status",
        [
            magic,
            protocol_version,
            kind,
            layout_hash,
            run_id,
            role,
            pid,
            step,
            message
        ]
    );
    offsets!(
        p::Control,
        "Control",
        [magic, protocol_version, command, layout_hash, run_id, steps]
    );
    assert_eq!(v["layout_hash"].as_u64(), Some(p::layout_hash()), "layout hash");
    assert_ne!(
        v["layout_hash_99"].as_u64(),
        Some(p::layout_hash()),
        "the hash covers the version"
    );
}
