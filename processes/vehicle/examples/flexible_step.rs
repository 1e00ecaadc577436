//! Cost of the coach's vehicle step (`advance` + `wheel_states`, what the run summary's
//! "vehicle compute" measures) with rigid or flexible wheelsets, centred at 200 km/h on rigid
//! rails with the FASTSIM contact, in process:
//! `cargo run --release -p railcosim-vehicle --example flexible_step -- rigid|flexible [STEPS] [MAX_FREQ_HZ] [HARMONICS]`.
//! Prints the sub-steps per macro step and the p50 / p90 of the vehicle step.

use std::time::Instant;

use railcosim_contact::model::ContactConfig;
use railcosim_shared::{ContactResult, RailState, ScenarioDoc, VehicleModel, WheelState};
use railcosim_vehicle::coach::setup::CoachRun;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let kind = args.get(1).map(String::as_str).unwrap_or("flexible");
    let steps: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(2000);
    let freq: f64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1500.0);
    let k: usize = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(6);
    let flex = if kind == "flexible" {
        format!("wheelset_max_freq = {freq}\nwheelset_harmonics = {k}\n")
    } else {
        String::new()
    };
    let text = format!(
        "[run]\nstep = 1e-4\n[vehicle]\nmodel = \"coach\"\nwheelsets = \"{kind}\"\n{flex}speed = 55.555556\ninitial_lateral = 0.0\n[track]\nmodel = \"rigid\"\n[contact]\nmodel = \"fastsim\"\n"
    );
    let doc = ScenarioDoc::parse(&text, "example").expect("valid scenario");
    let contact = ContactConfig::from_doc(&doc).expect("valid contact");
    let mut r = CoachRun::from_doc(
        &doc,
        railcosim_track::config::TrackConfig::from_scenario(&doc).expect("track"),
        (0..8).map(|_| contact.build()).collect(),
    )
    .expect("coach settles");
    let modes = r.coach.flex.as_ref().map_or(0, |f| f.modes.len());
    let mut wheels = vec![WheelState::default(); 8];
    let mut rails = vec![RailState::default(); 8];
    let mut results = vec![ContactResult::default(); 8];
    let mut times = Vec::with_capacity(steps as usize);
    r.coach.wheel_states(&mut wheels);
    for n in 0..steps {
        r.track.rail_states(&mut rails);
        for i in 0..8 {
            results[i] = r.contacts[i]
                .solve(n, i as u8, &wheels[i], &rails[i], 55.555556)
                .expect("contact");
        }
        r.track.advance(n, &results).expect("track");
        let t0 = Instant::now();
        r.coach.advance(n, &results).expect("vehicle");
        r.coach.wheel_states(&mut wheels);
        times.push(t0.elapsed().as_secs_f64() * 1e6);
    }
    times.sort_by(f64::total_cmp);
    if let Some(f) = &r.coach.flex {
        let k = results[0].stiffness;
        let c = results[0].damping;
        let norm = |m: [[f64; 6]; 6]| {
            (0..3)
                .map(|i| (0..3).map(|j| m[i][j] * m[i][j]).sum::<f64>())
                .sum::<f64>()
                .sqrt()
        };
        println!(
            "modes: ω_max {:.0} rad/s, Σ|U|² at the contact {:.4} 1/kg; contact |K_tt| {:.3e} N/m, |C_tt| {:.3e} N s/m: rate bound {:.0} 1/s",
            f.omega_max,
            f.contact_weight,
            norm(k),
            norm(c),
            f.rate(121.0, norm(k)).hypot(norm(c) * f.contact_weight)
        );
    }
    let q = |f: f64| times[((times.len() - 1) as f64 * f) as usize];
    println!(
        "{kind}: {modes} modes per wheelset, {} sub-steps per step, vehicle step p50 {:.1} µs, p90 {:.1} µs ({steps} steps)",
        r.coach.last_substeps,
        q(0.5),
        q(0.9)
    );
}
