//! The geometry table cache: bincode 2 files `geometry-table-<key>.bin` in the directory of
//! computed data ([`railcosim_shared::cache::cache_dir`]: `$RAILCOSIM_CACHE_DIR`, else
//! `$XDG_CACHE_HOME/railcosim`, else `~/.cache/railcosim`, the launcher's mode caches' too).
//!
//! Key: FNV-1a (64 bit) over a format version, the table's grid constants, the track layout
//! (gauge, gauge depth, cant), the wheelset layout (back-to-back, nominal radius) and both
//! profiles (name, domain and value and slope every 0.05 mm), as little-endian bytes. A file that
//! does not decode or whose key differs is rebuilt and overwritten (write, then rename: a
//! concurrent reader — eight contact processes start together — never sees half a file).

use std::path::{Path, PathBuf};

use super::{GeometryTable, ROLL_RANGE, ROLL_STEP, TableError, U_RANGE, U_STEP, WINDOW_HEIGHT};
use crate::geometry::WheelsetGeometry;
use crate::profile::Profile;

/// Bump when the table's content or layout changes.
const FORMAT: u64 = 5;

fn fnv(h: &mut u64, bytes: &[u8]) {
    for b in bytes {
        *h ^= *b as u64;
        *h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
}

fn eat_profile(h: &mut u64, p: &Profile) {
    fnv(h, p.name.as_bytes());
    let (a, b) = p.domain();
    for v in [a, b, p.cant_in_data] {
        fnv(h, &v.to_le_bytes());
    }
    let n = ((b - a) / 0.05e-3).ceil() as usize;
    for k in 0..=n {
        let u = (a + k as f64 * 0.05e-3).min(b);
        let [v, d, _] = p.eval(u).unwrap_or([f64::NAN; 3]);
        fnv(h, &v.to_le_bytes());
        fnv(h, &d.to_le_bytes());
    }
}

/// The hash of every input of the table of `geo`.
pub fn key(geo: &WheelsetGeometry) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    fnv(&mut h, &FORMAT.to_le_bytes());
    for v in [
        U_STEP,
        U_RANGE,
        ROLL_STEP,
        ROLL_RANGE,
        WINDOW_HEIGHT,
        crate::regions::COARSE_STEP,
        super::build::SPAN_MARGIN as f64,
        geo.track.gauge,
        geo.track.gauge_depth,
        geo.track.cant,
        geo.wheelset.back_to_back,
        geo.wheelset.nominal_radius,
    ] {
        fnv(&mut h, &v.to_le_bytes());
    }
    eat_profile(&mut h, &geo.wheel);
    eat_profile(&mut h, &geo.rail);
    h
}

pub fn path(dir: &Path, key: u64) -> PathBuf {
    dir.join(format!("geometry-table-{key:016x}.bin"))
}

/// The table of `geo` from the cache in `dir`, or built (on the tabulated profiles `wheel`,
/// `rail`) and stored there. Returns the table, whether it was read from the cache, and the
/// error of storing it (the table is good without the cache).
pub fn load_or_build(
    dir: &Path,
    geo: &WheelsetGeometry,
    wheel: &Profile,
    rail: &Profile,
) -> (GeometryTable, bool, Option<TableError>) {
    let key = key(geo);
    let file = path(dir, key);
    if let Ok(bytes) = std::fs::read(&file)
        && let Ok((table, _)) = bincode::decode_from_slice::<GeometryTable, _>(&bytes, bincode::config::standard())
        && table.key == key
    {
        return (table, true, None);
    }
    let table = GeometryTable::build(geo, wheel, rail, key);
    let stored = store(&file, dir, &table).err();
    (table, false, stored)
}

fn store(file: &Path, dir: &Path, table: &GeometryTable) -> Result<(), TableError> {
    let io = |source| TableError::CacheIo {
        path: file.display().to_string(),
        source,
    };
    std::fs::create_dir_all(dir).map_err(io)?;
    let bytes = bincode::encode_to_vec(table, bincode::config::standard()).map_err(|e| TableError::Encode {
        path: file.display().to_string(),
        why: e.to_string(),
    })?;
    let tmp = file.with_extension(format!("tmp{}", std::process::id()));
    std::fs::write(&tmp, bytes).map_err(io)?;
    std::fs::rename(&tmp, file).map_err(io)
}
