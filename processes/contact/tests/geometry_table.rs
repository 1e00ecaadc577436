//! The contact geometry tables (`railcosim_contact::geometry_table`) against the on-line
//! geometry: the FASTSIM wheel–rail forces along a hunting cycle over y = −10 … 10 mm, the
//! tabulated profiles against the exact ones, and the bincode cache. The figures are in
//! docs/geometry-tables.md; the speed is `cargo run --release -p railcosim-contact --example
//! fastsim_cost` (a benchmark, not a test).

use railcosim_contact::geometry::{TrackLayout, WheelsetGeometry, WheelsetLayout};
use railcosim_contact::geometry_table::{GeometryTable, PROFILE_STEP, PROFILE_TOLERANCE, cache};
use railcosim_contact::profile::Profile;
use railcosim_contact::wheel_rail::{GeometryMode, PatchModel, RigidSlip, WheelRailContact, WheelRailSettings};
use railcosim_shared::{ContactModel, ContactResult, RailState, WheelState};

fn temp_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("railcosim-table-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn contact(mode: GeometryMode) -> WheelRailContact {
    WheelRailContact::new(
        WheelRailSettings {
            model: PatchModel::Fastsim,
            rigid_slip: RigidSlip::Plane,
            geometry: mode,
            ..Default::default()
        },
        WheelsetGeometry::standard().expect("standard layout"),
    )
    .expect("contact")
}

/// The poses of one period of a hunting cycle at 400 km/h, 5.85 Hz: y = A sin ωt (A = 10 mm),
/// ψ = −4 mrad cos ωt, the wheelset on its rigid contact pose lowered by 20 … 150 µm (deeper
/// toward the flange), with the lateral and yaw velocities of the motion.
fn cycle(n: usize) -> Vec<WheelState> {
    let geom = WheelsetGeometry::standard().expect("standard layout");
    let (v, w) = (111.11, std::f64::consts::TAU * 5.85);
    (0..n)
        .filter_map(|k| {
            let ph = std::f64::consts::TAU * k as f64 / n as f64;
            let (y, yaw) = (10e-3 * ph.sin(), -4e-3 * ph.cos());
            let st = geom.solve(y, yaw).ok()?;
            let dz = 20e-6 + 130e-6 * ph.sin().abs().powi(4);
            Some(WheelState {
                origin: [2.0, y, st.pose.z - dz],
                angles: [yaw, st.pose.roll, 0.0],
                velocity: [v, 10e-3 * w * ph.cos(), 0.0],
                angular_velocity: [0.0, 0.0, 4e-3 * w * ph.sin()],
                spin_rate: v / 0.46,
                nominal_radius: 0.46,
                ..Default::default()
            })
        })
        .collect()
}

#[test]
fn fastsim_forces_from_the_tables_match_the_online_geometry_along_a_hunting_cycle() {
    let (mut online, mut table) = (contact(GeometryMode::Online), contact(GeometryMode::Table));
    let rail = RailState {
        cant: 0.025,
        ..Default::default()
    };
    let poses = cycle(240);
    assert!(poses.len() > 200, "{} poses with a rigid contact", poses.len());
    let (mut worst_n, mut worst_t, mut compared) = (0.0f64, 0.0f64, 0);
    let mut y_range = (f64::INFINITY, f64::NEG_INFINITY);
    for w in &poses {
        for side in [0u8, 1] {
            let a: ContactResult = online.solve(0, side, w, &rail, 111.11).expect("online");
            let b: ContactResult = table.solve(0, side, w, &rail, 111.11).expect("table");
            let total = |r: &ContactResult| {
                let p = &r.patches[..r.n_patches as usize];
                (
                    p.iter().map(|p| p.normal_force).sum::<f64>(),
                    p.iter().map(|p| p.fx).sum::<f64>(),
                    p.iter().map(|p| p.fy).sum::<f64>(),
                )
            };
            let ((na, xa, ya), (nb, xb, yb)) = (total(&a), total(&b));
            if na <= 0.0 {
                assert!(nb <= 0.0, "online lifted, table {nb} N");
                continue;
            }
            compared += 1;
            y_range = (y_range.0.min(w.origin[1]), y_range.1.max(w.origin[1]));
            worst_n = worst_n.max((nb - na).abs() / na);
            // Creep forces relative to their own size (floor 1e-3 of μ Fn, where they vanish).
            let ft = xa.hypot(ya).max(1e-3 * 0.3 * na);
            worst_t = worst_t.max((xb - xa).hypot(yb - ya) / ft);
        }
    }
    let (served, scanned) = table.table_served();
    eprintln!(
        "{compared} wheels over y = {:.1} … {:.1} mm: largest |ΔFn|/Fn {worst_n:.2e}, |ΔFt|/|Ft| {worst_t:.2e}; \
         table windows {served}, whole-profile scans {scanned}",
        y_range.0 * 1e3,
        y_range.1 * 1e3
    );
    assert!(y_range.0 < -9e-3 && y_range.1 > 9e-3, "cycle covers {y_range:?} m");
    assert!(worst_n < 0.01, "normal force differs by {worst_n} of Fn");
    assert!(worst_t < 0.01, "creep force differs by {worst_t} of Ft");
    // The windows serve most of the cycle (measured: 480 of 480 since the grid is centred on
    // the touching wheelset, issue 11a; 386 before, when the flange poses beyond u = +8.5 mm
    // lay outside the grid and fell back to the whole-profile scan).
    assert!(
        served as f64 > 0.75 * (served + scanned) as f64,
        "{served} of {}",
        served + scanned
    );
    assert_eq!(online.table_served(), (0, 0));
}

#[test]
fn tabulated_profiles_follow_the_exact_ones() {
    for p in [Profile::s1002(), Profile::rail_60e1()] {
        let t = p.tabulated(PROFILE_STEP, PROFILE_TOLERANCE);
        let (a, b) = p.domain();
        let n = 200_000;
        let (mut dv, mut dd) = (0.0f64, 0.0f64);
        for k in 0..=n {
            let u = a + (b - a) * k as f64 / n as f64;
            let (Some(e), Some(i)) = (p.eval(u), t.eval(u)) else {
                panic!("{} not defined at {u}", p.name)
            };
            dv = dv.max((e[0] - i[0]).abs());
            if e[1].abs() < 10.0 {
                dd = dd.max((e[1] - i[1]).abs());
            }
        }
        eprintln!(
            "{}: largest |Δv| {dv:.2e} m, |Δv'| {dd:.2e} (|v'| < 10), {} exact cells",
            p.name,
            t.exact_cells()
        );
        // The tolerance is checked at three points per cell; between them the cubic's error
        // stays of the same order.
        assert!(dv < 4.0 * PROFILE_TOLERANCE, "{}: {dv} m", p.name);
        // Across a junction of pieces (a jump of v'') the slope is off by about h Δv'' / 8.
        assert!(dd < 5e-4, "{}: slope off by {dd}", p.name);
        assert_eq!(t.eval(b + 1e-6), None);
    }
}

#[test]
fn the_cache_returns_the_table_it_stored_and_rebuilds_a_damaged_or_foreign_one() {
    let dir = temp_dir("cache");
    let geo = WheelsetGeometry::standard().expect("standard layout");
    let (w, r) = (
        geo.wheel.tabulated(PROFILE_STEP, PROFILE_TOLERANCE),
        geo.rail.tabulated(PROFILE_STEP, PROFILE_TOLERANCE),
    );
    let (built, cached, err) = cache::load_or_build(&dir, &geo, &w, &r);
    assert!(!cached && err.is_none(), "{err:?}");
    let (read, cached, _) = cache::load_or_build(&dir, &geo, &w, &r);
    assert!(cached);
    assert_eq!(read, built);
    // A damaged file is rebuilt (and rewritten).
    let file = cache::path(&dir, cache::key(&geo));
    std::fs::write(&file, b"not a table").expect("write");
    let (again, cached, _) = cache::load_or_build(&dir, &geo, &w, &r);
    assert!(!cached);
    assert_eq!(again, built);
    // Another cant is another table.
    let other = WheelsetGeometry::new(
        Profile::s1002(),
        Profile::rail_60e1(),
        TrackLayout {
            cant: 1.0 / 20.0,
            ..TrackLayout::default()
        },
        WheelsetLayout::default(),
    )
    .expect("1:20");
    assert_ne!(cache::key(&other), cache::key(&geo));
    let t: GeometryTable = GeometryTable::build(&other, &w, &r, cache::key(&other));
    assert_ne!(t.sides, built.sides);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_tabulated_gap_bounds_hold_along_a_hunting_cycle_and_at_larger_yaw() {
    // Every window slice's lower bound (geometry_table::lookup) lies below its exact rigid gap:
    // the bounded scan leaves out only slices that the bounds prove clear of the refinement
    // threshold, so it gives the regions of the full window scan. Poses: the hunting cycle, and
    // the same at 2.5 × the yaw (±10 mrad) and with 5 mrad of extra camber of the rim section.
    use railcosim_contact::geometry::{Side, gap_slices};
    use railcosim_contact::geometry_table::{TableGeometry, relative_pose};
    let geo = WheelsetGeometry::standard().expect("standard layout");
    let dir = temp_dir("bounds");
    let table = TableGeometry::new(&geo, &dir);
    let c = contact(GeometryMode::Online);
    let rail = RailState {
        cant: 0.025,
        ..Default::default()
    };
    let mut poses = cycle(240);
    for w in cycle(240) {
        let mut a = w;
        a.angles[0] *= 2.5;
        poses.push(a);
        let mut b = w;
        b.angles[1] += 5e-3;
        poses.push(b);
    }
    let (mut checked, mut skipped, mut worst) = (0usize, 0usize, f64::INFINITY);
    for w in &poses {
        for side in [Side::Left, Side::Right] {
            let mut wp = c.wheel_placement(side, w);
            wp.centre.x = 0.0;
            let rp = c.rail_placement(side, &rail, 0.0);
            let st = &table.table.sides[if side == Side::Left { 0 } else { 1 }];
            let pose = relative_pose(&wp, &rp);
            let Some(mask) = st.window(&pose, table.table.slices) else {
                continue;
            };
            let Some(lower) = st.lower_bounds(&pose, &table.samples, &mask, wp.nominal_radius) else {
                continue;
            };
            let exact = gap_slices(&table.wheel, &wp, &table.rail, &rp, &table.samples);
            for k in (0..mask.len()).filter(|&k| mask[k] && lower[k].is_finite()) {
                let Some(e) = exact[k] else { continue };
                checked += 1;
                // Slack of the bound; negative would be a bound that does not hold.
                worst = worst.min(e.gap - lower[k]);
                if lower[k] > 60e-6 + e.gap.min(0.0) {
                    skipped += 1;
                }
                assert!(
                    e.gap >= lower[k],
                    "slice {k} at y {:.2} mm, yaw {:.2} mrad: gap {:.3e} m below its bound {:.3e} m",
                    w.origin[1] * 1e3,
                    w.angles[0] * 1e3,
                    e.gap,
                    lower[k]
                );
            }
        }
    }
    eprintln!(
        "{checked} bounded slices, smallest slack {:.2e} m, {skipped} clear by 60 µm",
        worst
    );
    assert!(checked > 10_000, "{checked} slices checked");
    let _ = std::fs::remove_dir_all(&dir);
}
