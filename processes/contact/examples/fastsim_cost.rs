//! Where the time of one FASTSIM wheel–rail solve goes, on-line and with the geometry tables,
//! on poses of a wheelset hunting at 400 km/h (y = 7 sin, ψ = −4 cos mrad, 60 µm pressed in):
//! `cargo run --release -p railcosim-contact --example fastsim_cost`. Prints the median solve
//! and region-scan times per wheel and the largest force difference between the two modes.
use std::time::Instant;

use railcosim_contact::geometry::{Side, WheelsetGeometry};
use railcosim_contact::geometry_table::TableGeometry;
use railcosim_contact::regions::regions;
use railcosim_contact::wheel_rail::{GeometryMode, PatchModel, RigidSlip, WheelRailContact, WheelRailSettings};
use railcosim_shared::{ContactModel, ContactResult, RailState, WheelState};

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

fn main() {
    let Ok(geom) = WheelsetGeometry::standard() else { return };
    let v = 111.11;
    let rail = RailState {
        cant: 0.025,
        ..Default::default()
    };
    let poses: Vec<WheelState> = (0..400)
        .filter_map(|k| {
            let ph = k as f64 / 400.0 * std::f64::consts::TAU;
            let (y, yaw) = (7e-3 * ph.sin(), -4e-3 * ph.cos());
            let st = geom.solve(y, yaw).ok()?;
            Some(WheelState {
                origin: [0.0, y, st.pose.z - 60e-6],
                angles: [yaw, st.pose.roll, 0.0],
                velocity: [v, 0.0, 0.0],
                spin_rate: -v / 0.46,
                nominal_radius: 0.46,
                ..Default::default()
            })
        })
        .collect();
    if std::env::args().any(|a| a == "--loop") {
        // For a profiler: table-mode solves only.
        let settings = WheelRailSettings {
            model: PatchModel::Fastsim,
            rigid_slip: RigidSlip::Plane,
            geometry: GeometryMode::Table,
            ..Default::default()
        };
        let Ok(mut c) = WheelRailContact::new(settings, geom.clone()) else {
            return;
        };
        // FASTSIM_COST_LOOPS passes over the poses (default 100; a few for callgrind).
        let loops: usize = std::env::var("FASTSIM_COST_LOOPS")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(100);
        for _ in 0..loops {
            for w in &poses {
                let _ = std::hint::black_box(c.solve(0, 0, w, &rail, v));
            }
        }
        return;
    }
    let mut results: Vec<Vec<ContactResult>> = Vec::new();
    for mode in [GeometryMode::Online, GeometryMode::Table] {
        let settings = WheelRailSettings {
            model: PatchModel::Fastsim,
            rigid_slip: RigidSlip::Plane,
            geometry: mode,
            ..Default::default()
        };
        let t = Instant::now();
        let Ok(mut c) = WheelRailContact::new(settings, geom.clone()) else {
            return;
        };
        let setup = t.elapsed().as_secs_f64();
        let table = TableGeometry::new(&geom, &railcosim_shared::cache::cache_dir());
        let (mut t_solve, mut t_regions, mut out) = (Vec::new(), Vec::new(), Vec::new());
        for w in &poses {
            let t = Instant::now();
            let r = c.solve(0, 0, w, &rail, v);
            t_solve.push(t.elapsed().as_secs_f64());
            out.push(r.unwrap_or_default());
            let mut wp = c.wheel_placement(Side::Left, w);
            wp.centre.x = 0.0;
            let rp = c.rail_placement(Side::Left, &rail, 0.0);
            let t = Instant::now();
            match mode {
                GeometryMode::Online => drop(std::hint::black_box(regions(&geom.wheel, &wp, &geom.rail, &rp))),
                GeometryMode::Table => drop(std::hint::black_box(table.regions(&wp, &rp))),
            }
            t_regions.push(t.elapsed().as_secs_f64());
        }
        println!(
            "{}: set-up {:.1} ms, per wheel solve {:.1} µs, regions {:.1} µs; table windows served {:?}",
            mode.name(),
            setup * 1e3,
            median(t_solve) * 1e6,
            median(t_regions) * 1e6,
            c.table_served()
        );
        results.push(out);
    }
    // FASTSIM_COST_DUMP=FILE: the force and moment of every pose in both modes (CSV), to
    // compare two builds pose by pose.
    if let Ok(path) = std::env::var("FASTSIM_COST_DUMP") {
        let mut text = String::from("mode,pose,fx,fy,fz,mx,my,mz\n");
        for (m, out) in results.iter().enumerate() {
            for (k, r) in out.iter().enumerate() {
                let [fx, fy, fz] = r.force;
                let [mx, my, mz] = r.moment;
                text += &format!("{m},{k},{fx:e},{fy:e},{fz:e},{mx:e},{my:e},{mz:e}\n");
            }
        }
        if let Err(e) = std::fs::write(&path, text) {
            eprintln!("cannot write {path}: {e}");
        }
    }
    let (mut dn, mut dt) = (0.0f64, 0.0f64);
    for (a, b) in results[0].iter().zip(&results[1]) {
        let f = |r: &ContactResult| nalgebra::Vector3::from(r.force);
        let (fa, fb) = (f(a), f(b));
        let n = fa.norm().max(1.0);
        dn = dn.max((fa - fb).norm() / n);
        dt = dt.max((a.patches[0].fy - b.patches[0].fy).abs() / (0.3 * a.patches[0].normal_force).max(1.0));
    }
    {
        let table = TableGeometry::new(&geom, &railcosim_shared::cache::cache_dir());
        let c = WheelRailContact::new(WheelRailSettings::default(), geom.clone()).ok();
        let mut sizes = Vec::new();
        for w in &poses {
            let Some(c) = &c else { break };
            let mut wp = c.wheel_placement(Side::Left, w);
            wp.centre.x = 0.0;
            let rp = c.rail_placement(Side::Left, &rail, 0.0);
            let p = railcosim_contact::geometry_table::relative_pose(&wp, &rp);
            if let Some(m) = table.table.sides[0].window(&p, table.table.slices) {
                sizes.push(m.iter().filter(|&&b| b).count() as f64);
                let r = railcosim_contact::regions::regions_windowed(
                    &table.wheel,
                    &wp,
                    &table.rail,
                    &rp,
                    &m,
                    railcosim_contact::geometry_table::EDGE_GAP,
                    railcosim_contact::wheel_rail::MERGE_RIDGE,
                );
                if r.is_none() {
                    let runs: Vec<usize> = (0..m.len())
                        .filter(|&i| m[i] && (i == 0 || !m[i - 1] || i + 1 == m.len() || !m[i + 1]))
                        .collect();
                    println!(
                        "fallback at y {:.2} mm, roll {:.2} mrad: window edges {:?}",
                        w.origin[1] * 1e3,
                        p.roll * 1e3,
                        runs
                    );
                }
            } else {
                println!(
                    "outside at u {:.2} mm roll {:.2} yaw {:.2}",
                    p.u * 1e3,
                    p.roll * 1e3,
                    p.yaw * 1e3
                );
            }
        }
        println!("window slices: median {} of {}", median(sizes), table.table.slices);
        let t = Instant::now();
        let mut sink = 0.0;
        for k in 0..100000 {
            sink += table.rail.eval(-0.03 + k as f64 * 0.5e-6).map_or(0.0, |e| e[0]);
        }
        let tab = t.elapsed().as_secs_f64() / 1e5;
        let t = Instant::now();
        for k in 0..100000 {
            sink += geom.rail.eval(-0.03 + k as f64 * 0.5e-6).map_or(0.0, |e| e[0]);
        }
        let ex = t.elapsed().as_secs_f64() / 1e5;
        std::hint::black_box(sink);
        println!(
            "exact cells: wheel {}, rail {}",
            table.wheel.exact_cells(),
            table.rail.exact_cells()
        );
        let samples = railcosim_contact::regions::coarse_slices(&geom.wheel);
        let w = &poses[50];
        let mut wp = c.as_ref().map(|c| c.wheel_placement(Side::Left, w)).unwrap();
        wp.centre.x = 0.0;
        let rp = c.as_ref().map(|c| c.rail_placement(Side::Left, &rail, 0.0)).unwrap();
        let t = Instant::now();
        for _ in 0..100 {
            std::hint::black_box(railcosim_contact::geometry::gap_slices(
                &table.wheel,
                &wp,
                &table.rail,
                &rp,
                &samples,
            ));
        }
        println!(
            "coarse scan (tabulated): {:.1} µs for {} slices",
            t.elapsed().as_secs_f64() / 100.0 * 1e6,
            samples.len()
        );
        let t = Instant::now();
        for _ in 0..100 {
            std::hint::black_box(railcosim_contact::geometry::gap_slices(
                &geom.wheel,
                &wp,
                &geom.rail,
                &rp,
                &samples,
            ));
        }
        println!("coarse scan (exact): {:.1} µs", t.elapsed().as_secs_f64() / 100.0 * 1e6);
        let mut wp0 = wp;
        wp0.rot = railcosim_shared::frames::axle_rotation(0.0, 0.0);
        let t = Instant::now();
        for _ in 0..100 {
            std::hint::black_box(railcosim_contact::geometry::gap_slices(
                &table.wheel,
                &wp0,
                &table.rail,
                &rp,
                &samples,
            ));
        }
        println!(
            "coarse scan (tabulated, no yaw/roll): {:.1} µs",
            t.elapsed().as_secs_f64() / 100.0 * 1e6
        );
        println!("rail eval: tabulated {:.1} ns, exact {:.1} ns", tab * 1e9, ex * 1e9);
    }
    println!("largest |F_table − F_online| / |F_online| {dn:.2e}, |ΔFy| / μFn {dt:.2e}");
}

#[allow(dead_code)]
fn window_sizes() {}
