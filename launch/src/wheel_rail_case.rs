//! `railcosim contact solve CASE.toml` with `kind = "wheel-rail"`: one wheel of a wheelset on
//! its rail, S1002 / 60E1 (or profile files), at a lateral shift and yaw. The rigid contact
//! geometry gives the wheelset's height and roll; the wheelset is then lowered until the wheel
//! carries `normal_force` (secant iteration on the approach), and the contact is solved by the
//! model the coach uses (`railcosim_contact::wheel_rail`).
//!
//! Creepages follow from the wheelset motion: it rolls at `speed` and spins at `spin_rate`
//! (default speed / radius), so ξ comes from the rolling radius difference, η from the yaw and
//! φ from the contact angle. `xi`, `eta`, `phi` (1/m) prescribe a component directly, each
//! independently (the others still from the motion), the same for every patch.
//!
//! Keys (SI; ranges as in the scenario's `[contact]` section): `wheel` (s1002 | FILE, or
//! left | right: the side, as the issue names it), `rail` (60e1 | FILE), `cant` (slope in
//! [0, 0.1], 0.025), `gauge` (m, [1.3, 1.6], 1.435), `back_to_back` (m, [1, 2], 1.360),
//! `radius` (m, [0.2, 1], 0.46), `lateral_shift` (m, [−0.05, 0.05], 0), `yaw` (rad,
//! [−0.1, 0.1], 0), `side` (left | right), `normal_force` (N, > 0, 56e3), `speed` (m/s, > 0,
//! 55.6), `spin_rate` (rad/s), `xi`, `eta` (−), `phi` (1/m), `shear_modulus` (Pa, > 0, 81e9),
//! `poisson` ([0, 0.5), 0.3), `mu` (>= 0, 0.3), `da` (m, [1e-5, 5e-3], 0.75e-3), `model`
//! (bem | fastsim), `grid_offset_x`, `grid_offset_y` (m, [−da, da], 0: the BEM grid's element
//! centres relative to the reference point), `reference` (weighted | contact-point | pressure-centre), `rigid_slip`
//! (plane | surface, surface with the BEM only): as the scenario's `[contact]` keys (module
//! `railcosim_contact::wheel_rail`, "The contact reference"). Each patch of the JSON carries
//! `reference`, `reference_point` (the spin centre, m), `reference_normal` and
//! `contact_angle_rad` of the reference plane. Unknown keys and values out of range are refused, naming the file, the
//! key and the range.

use std::path::Path;
use std::time::Instant;

use anyhow::{Context, bail};
use railcosim_contact::geometry::{Side, TrackLayout, WheelsetGeometry, WheelsetLayout};
use railcosim_contact::interpenetration::PatchOptions;
use railcosim_contact::model::reference_keys;
use railcosim_contact::profile::{Profile, ProfileKind};
use railcosim_contact::wheel_rail::{CreepOverride, PatchModel, WheelRailContact, WheelRailSettings};
use railcosim_shared::{ContactModel, ContactResult, Distribution, RailState, Range, WheelState};
use serde_json::{Value, json};

use crate::contact_plot::{PatchMap, patch_maps};
use railcosim_shared::Section;

fn profile(name: &str, kind: ProfileKind) -> Result<Profile, railcosim_contact::profile::ProfileError> {
    Profile::by_name_or_path(name, Some(kind))
}

/// Solves a wheel–rail case; returns the JSON of the case (patches, approach). With `plot`,
/// writes the maps of every patch (`patch<k>_{pressure,traction,slip,power}.{png,svg}`).
pub fn solve(r: &Section<'_>, plot: Option<&Path>) -> anyhow::Result<Value> {
    r.choice("kind", "wheel-rail", &["wheel-rail"])?;
    let track = TrackLayout {
        gauge: r.f64("gauge", 1.435, Range::Closed(1.3, 1.6), "m")?,
        cant: r.f64("cant", 0.025, Range::Closed(0.0, 0.1), "slope")?,
        ..TrackLayout::default()
    };
    let layout = WheelsetLayout {
        back_to_back: r.f64("back_to_back", 1.360, Range::Closed(1.0, 2.0), "m")?,
        nominal_radius: r.f64("radius", 0.46, Range::Closed(0.2, 1.0), "m")?,
    };
    // `wheel` is the wheel profile, or (as the issue names it) the side.
    let wheel_key = r.string("wheel", "s1002")?;
    let (wheel_profile, side_from_wheel) = match wheel_key.as_str() {
        "left" | "right" => ("s1002".to_string(), Some(wheel_key.clone())),
        _ => (wheel_key.clone(), None),
    };
    let side_word = match (side_from_wheel, r.has("side")) {
        (Some(_), true) => return Err(r.error("side", "the side is given twice (`wheel` and `side`)").into()),
        (Some(w), false) => w,
        (None, _) => r.choice("side", "left", &["left", "right"])?,
    };
    let side = if side_word == "left" { Side::Left } else { Side::Right };
    let wheel_p =
        profile(&wheel_profile, ProfileKind::Wheel).map_err(|e| r.error("wheel", railcosim_shared::error_chain(&e)))?;
    let rail_p = profile(&r.string("rail", "60e1")?, ProfileKind::Rail)
        .map_err(|e| r.error("rail", railcosim_shared::error_chain(&e)))?;
    let geom = WheelsetGeometry::new(wheel_p, rail_p, track, layout)
        .map_err(|e| r.error("wheel", railcosim_shared::error_chain(&e)))?;
    let y = r.f64("lateral_shift", 0.0, Range::Closed(-0.05, 0.05), "m")?;
    let yaw = r.f64("yaw", 0.0, Range::Closed(-0.1, 0.1), "rad")?;
    let force = r.f64("normal_force", 56.0e3, Range::Positive, "N")?;
    let speed = r.f64("speed", 200.0 / 3.6, Range::Positive, "m/s")?;
    let spin = r.f64("spin_rate", speed / layout.nominal_radius, Range::Any, "rad/s")?;
    let creep_override = CreepOverride {
        xi: r.opt_f64("xi", Range::Closed(-1.0, 1.0), "")?,
        eta: r.opt_f64("eta", Range::Closed(-1.0, 1.0), "")?,
        phi: r.opt_f64("phi", Range::Closed(-100.0, 100.0), "1/m")?,
    };
    let da = r.f64("da", 0.75e-3, Range::Closed(1e-5, 5e-3), "m")?;
    let model_name = r.choice("model", "bem", &["bem", "fastsim"])?;
    let model = if model_name == "bem" {
        PatchModel::Bem
    } else {
        PatchModel::Fastsim
    };
    let d = WheelRailSettings::default();
    let (reference, rigid_slip) = reference_keys(r, &model_name, (d.reference, d.rigid_slip))?;
    let settings = WheelRailSettings {
        model,
        shear_modulus: r.f64("shear_modulus", 81.0e9, Range::Positive, "Pa")?,
        poisson: r.f64("poisson", 0.3, Range::HalfOpen(0.0, 0.5), "")?,
        mu: r.f64("mu", 0.3, Range::NonNegative, "")?,
        patch: PatchOptions {
            da,
            grid_offset: (
                r.f64("grid_offset_x", 0.0, Range::Closed(-da, da), "m")?,
                r.f64("grid_offset_y", 0.0, Range::Closed(-da, da), "m")?,
            ),
            ..PatchOptions::default()
        },
        creep_override,
        reference,
        rigid_slip,
        ..WheelRailSettings::default()
    };
    r.finish()?;
    let rigid = geom.solve(y, yaw).context("rigid contact geometry")?;
    let mut contact = WheelRailContact::new(settings, geom.clone()).map_err(anyhow::Error::msg)?;
    let contact_id = if side == Side::Left { 0 } else { 1 };
    let pose = rigid.pose;
    let mut run = |approach: f64| -> anyhow::Result<ContactResult> {
        let w = WheelState {
            origin: [0.0, pose.y, pose.z - approach],
            angles: [pose.yaw, pose.roll, 0.0],
            velocity: [speed, 0.0, 0.0],
            spin_rate: spin,
            nominal_radius: layout.nominal_radius,
            ..Default::default()
        };
        let rail = RailState::at_rest(track.cant);
        contact
            .solve(0, contact_id, &w, &rail, speed)
            .map_err(anyhow::Error::msg)
    };
    // Secant on F^(2/3), nearly linear in the approach (Hertz).
    let g = |r: &ContactResult| {
        r.patches[..r.n_patches as usize]
            .iter()
            .map(|p| p.normal_force)
            .sum::<f64>()
    };
    // F^(2/3) is nearly linear in the approach (Hertz): bracket the root, then regula falsi
    // (Illinois) safeguarded by bisection. A jump of the force (the set of patches changing)
    // that skips the target is reported, not papered over.
    let target = force.powf(2.0 / 3.0);
    let t0 = Instant::now();
    let mut iterations = 0;
    let mut h = |a: f64, it: &mut usize| -> anyhow::Result<f64> {
        *it += 1;
        Ok(g(&run(a)?).powf(2.0 / 3.0) - target)
    };
    let (mut lo, mut hi) = (20e-6, 60e-6);
    let (mut f_lo, mut f_hi) = (h(lo, &mut iterations)?, h(hi, &mut iterations)?);
    while f_hi < 0.0 {
        if hi >= 2e-3 {
            bail!(
                "no approach found for normal_force = {force} N: {:.1} N at the largest approach tried, {:.0} µm",
                (f_hi + target).powf(1.5),
                hi * 1e6
            );
        }
        (lo, f_lo) = (hi, f_hi);
        hi *= 2.0;
        f_hi = h(hi, &mut iterations)?;
    }
    while f_lo > 0.0 && lo > 1e-8 {
        (hi, f_hi) = (lo, f_lo);
        lo *= 0.5;
        f_lo = h(lo, &mut iterations)?;
    }
    let (mut a1, mut f1) = if f_lo.abs() < f_hi.abs() {
        (lo, f_lo)
    } else {
        (hi, f_hi)
    };
    let mut side = 0;
    while f1.abs() > 1e-6 * target {
        if iterations > 80 || hi - lo < 1e-13 {
            bail!(
                "no approach found for normal_force = {force} N after {iterations} solves: the wheel's force \
                 jumps from {:.1} N to {:.1} N between approaches {:.6} and {:.6} µm (patches appearing or \
                 merging)",
                (f_lo + target).max(0.0).powf(1.5),
                (f_hi + target).max(0.0).powf(1.5),
                lo * 1e6,
                hi * 1e6
            );
        }
        let mut a = (lo * f_hi - hi * f_lo) / (f_hi - f_lo);
        if !(a > lo && a < hi) || iterations % 6 == 5 {
            a = 0.5 * (lo + hi);
        }
        let fa = h(a, &mut iterations)?;
        if fa < 0.0 {
            (lo, f_lo) = (a, fa);
            if side == -1 {
                f_hi *= 0.5;
            }
            side = -1;
        } else {
            (hi, f_hi) = (a, fa);
            if side == 1 {
                f_lo *= 0.5;
            }
            side = 1;
        }
        (a1, f1) = (a, fa);
    }
    let t_solve = Instant::now();
    let result = run(a1)?;
    let time_ms = t_solve.elapsed().as_secs_f64() * 1e3;
    let patches: Vec<Value> = result.patches[..result.n_patches as usize]
        .iter()
        .enumerate()
        .map(|(k, p)| {
            json!({
                "model": if model == PatchModel::Bem { "bem" } else { "fastsim" },
                "fn": p.normal_force, "fx": p.fx, "fy": p.fy, "mz": p.mz, "approach": a1,
                "area_mm2": p.area_m2 * 1e6, "pmax_mpa": p.pmax_pa * 1e-6,
                "a_mm": p.half_length_m * 1e3, "b_mm": p.half_width_m * 1e3,
                "n_contact": p.n_contact, "n_slip": p.n_slip,
                "total_power_w": p.total_power_w, "max_power_density_w_mm2": p.max_power_density_w_m2 * 1e-6,
                "iterations": contact.patch_iterations(k).unwrap_or(0),
                "approach_iterations": iterations, "time_ms": time_ms,
                "contact_point": p.point, "contact_angle_rad": p.contact_angle,
                "reference": reference.name(), "rigid_slip": rigid_slip.name(),
                "reference_point": contact.patch_reference(k).map(|r| r.0.origin.as_slice().to_vec()),
                "reference_normal": contact.patch_reference(k).map(|r| r.0.n.as_slice().to_vec()),
                "reference_solves": contact.patch_reference(k).map(|r| r.2),
                "rolling_radius_m": p.rolling_radius, "creepage": p.creepage,
            })
        })
        .collect();
    let mut plots = Vec::new();
    if let Some(dir) = plot {
        let mut d = Distribution::default();
        for k in 0..contact.patch_count() {
            if contact.fill_distribution(k, &mut d) {
                let files = patch_maps(dir, &format!("patch{k}"), &PatchMap::from_distribution(&d))
                    .context("writing the contact maps")?;
                plots.extend(files.iter().map(|f| f.display().to_string()));
            }
        }
    }
    Ok(json!({
        "kind": "wheel-rail",
        "lateral_shift_m": y,
        "yaw_rad": yaw,
        "roll_rad": pose.roll,
        "approach_m": a1,
        "search_ms": t0.elapsed().as_secs_f64() * 1e3,
        "patches": patches,
        "plots": plots,
    }))
}
