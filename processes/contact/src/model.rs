//! The `[contact]` scenario section and the [`ContactModel`] served by the contact process.

use railcosim_shared::{
    ContactModel, ContactResult, ModelError, RailState, Range, ScenarioDoc, ScenarioError, Section, WheelState,
};

use crate::geometry::{TrackLayout, WheelsetGeometry, WheelsetLayout};
use crate::interpenetration::PatchOptions;
use crate::linear::LinearCreep;
use crate::null::NullContact;
use crate::profile::{Profile, ProfileKind};
use crate::standin::StandinContact;
use crate::wheel_rail::{GeometryMode, PatchModel, Reference, RigidSlip, WheelRailContact, WheelRailSettings};

/// Contact models that the process can serve.
pub const MODELS: &[&str] = &["bem", "fastsim", "linear", "standin", "null"];

/// The parsed `[contact]` section.
#[derive(Debug, Clone)]
pub enum ContactConfig {
    /// Profiles on the track, BEM or Hertz + FASTSIM per patch.
    WheelRail {
        settings: WheelRailSettings,
        geometry: Box<WheelsetGeometry>,
    },
    Linear(LinearCreep),
    /// Cone-and-flange knife edge, Hertzian normal force, saturated linear creep.
    Standin(StandinContact),
    /// No physics: zero forces (for coupling benchmarks).
    Null,
}

impl ContactConfig {
    pub fn from_doc(doc: &ScenarioDoc) -> Result<Self, ScenarioError> {
        let s = doc.section("contact");
        let model = s.choice("model", "linear", MODELS)?;
        let cfg = match model.as_str() {
            "null" => ContactConfig::Null,
            "bem" | "fastsim" => wheel_rail(doc, &s, &model)?,
            "standin" => {
                let d = StandinContact::default();
                let (conicity, f11, f22) = cone_keys(&s, (d.conicity, d.f11, d.f22))?;
                ContactConfig::Standin(StandinContact {
                    conicity,
                    f11,
                    f22,
                    flange_clearance: s.f64("flange_clearance", d.flange_clearance, Range::Positive, "m")?,
                    mu: s.f64("mu", d.mu, Range::NonNegative, "-")?,
                    ..d
                })
            }
            _ => {
                let d = LinearCreep::default();
                let (conicity, f11, f22) = cone_keys(&s, (d.conicity, d.f11, d.f22))?;
                ContactConfig::Linear(LinearCreep {
                    conicity,
                    f11,
                    f22,
                    rolling_radius: s.f64("rolling_radius", d.rolling_radius, Range::Positive, "m")?,
                    half_gauge: s.f64("half_gauge", d.half_gauge, Range::Positive, "m")?,
                    flange_clearance: s.f64("flange_clearance", d.flange_clearance, Range::Closed(1e-4, 0.05), "m")?,
                    flange_stiffness: s.f64("flange_stiffness", d.flange_stiffness, Range::NonNegative, "N/m")?,
                })
            }
        };
        s.finish()?;
        Ok(cfg)
    }

    pub fn build(&self) -> Box<dyn ContactModel> {
        match self {
            ContactConfig::WheelRail { settings, geometry } => {
                match WheelRailContact::new(settings.clone(), (**geometry).clone()) {
                    Ok(m) => Box::new(m),
                    Err(e) => Box::new(Refused(e)),
                }
            }
            ContactConfig::Linear(m) => Box::new(*m),
            ContactConfig::Standin(m) => Box::new(*m),
            ContactConfig::Null => Box::new(NullContact),
        }
    }
}

/// The keys every conical-wheel model shares: conicity and Kalker's creep coefficients
/// f11, f22 (N), with the model's defaults.
fn cone_keys(s: &Section<'_>, defaults: (f64, f64, f64)) -> Result<(f64, f64, f64), ScenarioError> {
    Ok((
        s.f64("conicity", defaults.0, Range::Closed(0.0, 1.0), "-")?,
        s.f64("f11", defaults.1, Range::Positive, "N")?,
        s.f64("f22", defaults.2, Range::Positive, "N")?,
    ))
}

/// Reads the profiles, the track layout and the material of a wheel–rail contact model.
fn wheel_rail(
    doc: &ScenarioDoc,
    s: &railcosim_shared::Section<'_>,
    model: &str,
) -> Result<ContactConfig, ScenarioError> {
    let d = WheelRailSettings::default();
    let profile = |key: &str, default: &str, kind: ProfileKind| -> Result<Profile, ScenarioError> {
        let name = s.string(key, default)?;
        Profile::by_name_or_path(&name, Some(kind)).map_err(|e| s.error(key, railcosim_shared::error_chain(&e)))
    };
    let wheel = profile("wheel_profile", "s1002", ProfileKind::Wheel)?;
    let rail = profile("rail_profile", "60e1", ProfileKind::Rail)?;
    let track = TrackLayout {
        gauge: s.f64("gauge", 1.435, Range::Closed(1.0, 2.0), "m")?,
        // The rail inclination is track geometry: [track] cant (a slope).
        cant: doc
            .section("track")
            .f64("cant", 1.0 / 40.0, Range::Closed(0.0, 0.1), "- (slope)")?,
        ..TrackLayout::default()
    };
    let wheelset = WheelsetLayout {
        back_to_back: s.f64("back_to_back", 1.360, Range::Closed(1.0, 2.0), "m")?,
        nominal_radius: s.f64("nominal_radius", 0.46, Range::Closed(0.2, 1.0), "m")?,
    };
    let da = s.f64("da", d.patch.da, Range::Closed(1e-5, 5e-3), "m")?;
    let (reference, rigid_slip) = reference_keys(s, model, (d.reference, d.rigid_slip))?;
    let settings = WheelRailSettings {
        model: if model == "bem" {
            PatchModel::Bem
        } else {
            PatchModel::Fastsim
        },
        shear_modulus: s.f64("shear_modulus", d.shear_modulus, Range::Positive, "Pa")?,
        poisson: s.f64("poisson", d.poisson, Range::HalfOpen(0.0, 0.5), "-")?,
        mu: s.f64("mu", d.mu, Range::NonNegative, "-")?,
        patch: PatchOptions { da, ..d.patch },
        fastsim_cells: (
            s.usize("fastsim_nx", d.fastsim_cells.0, 2, 200)?,
            s.usize("fastsim_ny", d.fastsim_cells.1, 2, 200)?,
        ),
        record_every: s.usize("record_every", 0, 0, usize::MAX)? as u64,
        creep_override: Default::default(),
        reference,
        rigid_slip,
        geometry: geometry_mode(s, model)?,
        bem_tolerances: (
            s.f64("bem_normal_tol", d.bem_tolerances.0, Range::Closed(1e-12, 1e-2), "-")?,
            s.f64(
                "bem_tangential_tol",
                d.bem_tolerances.1,
                Range::Closed(1e-12, 1e-2),
                "-",
            )?,
        ),
    };
    let geometry = WheelsetGeometry::new(wheel, rail, track, wheelset).map_err(|e| s.error("model", e.to_string()))?;
    Ok(ContactConfig::WheelRail {
        settings,
        geometry: Box::new(geometry),
    })
}

/// The key `geometry` (table | online): the geometry tables of [`crate::geometry_table`] or the
/// whole wheel profile scanned at every solve. Default: `table` for FASTSIM, `online` for the
/// BEM (whose gap field is exact in either mode; the tables only give its regions).
fn geometry_mode(s: &Section<'_>, model: &str) -> Result<GeometryMode, ScenarioError> {
    let default = if model == "fastsim" {
        GeometryMode::Table
    } else {
        GeometryMode::Online
    };
    let name = s.choice("geometry", default.name(), &GeometryMode::NAMES)?;
    Ok(if name == "table" {
        GeometryMode::Table
    } else {
        GeometryMode::Online
    })
}

/// The keys `reference` (weighted | contact-point | pressure-centre) and `rigid_slip`
/// (plane | surface; surface only with the BEM) of a wheel–rail model (`model` = "bem" or
/// "fastsim"), with their defaults; also read by the `contact solve` cases.
pub fn reference_keys(
    s: &Section<'_>,
    model: &str,
    defaults: (Reference, RigidSlip),
) -> Result<(Reference, RigidSlip), ScenarioError> {
    let reference = s.choice("reference", defaults.0.name(), &Reference::NAMES)?;
    let reference = Reference::from_name(&reference).unwrap_or(defaults.0);
    // The default slip is the model's: surface for the BEM, the plane (the only one) for FASTSIM.
    let default_slip = if model == "bem" { defaults.1 } else { RigidSlip::Plane };
    let slip = s.choice("rigid_slip", default_slip.name(), &RigidSlip::NAMES)?;
    let rigid_slip = if slip == "surface" {
        if model != "bem" {
            return Err(s.error(
                "rigid_slip",
                format!(
                    "\"surface\" needs model = \"bem\" (FASTSIM takes the plane's rigid slip), got model = \"{model}\""
                ),
            ));
        }
        RigidSlip::Surface
    } else {
        RigidSlip::Plane
    };
    Ok((reference, rigid_slip))
}

/// A model that could not be built: every solve reports why.
struct Refused(crate::error::ContactError);

impl ContactModel for Refused {
    fn solve(
        &mut self,
        _n: u64,
        _c: u8,
        _w: &WheelState,
        _r: &RailState,
        _v: f64,
    ) -> Result<ContactResult, ModelError> {
        Err(Box::new(self.0.clone()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config(extra: &str) -> Result<ContactConfig, ScenarioError> {
        let text = format!("[contact]\nmodel = \"bem\"\n{extra}");
        let doc = ScenarioDoc::parse(&text, "tolerances.toml").expect("parses");
        ContactConfig::from_doc(&doc)
    }

    #[test]
    fn the_bem_tolerances_are_read_and_checked() {
        let tol = |c: ContactConfig| match c {
            ContactConfig::WheelRail { settings, .. } => settings.bem_tolerances,
            _ => panic!("not the wheel-rail model"),
        };
        let d = crate::bem::BemSettings::default();
        assert_eq!(
            tol(config("").unwrap()),
            (d.normal_control.tol, d.tangential_control.tol)
        );
        assert_eq!(
            tol(config("bem_normal_tol = 1e-5\nbem_tangential_tol = 1e-4\n").unwrap()),
            (1e-5, 1e-4)
        );
        for bad in [
            "bem_normal_tol = 0.5",
            "bem_tangential_tol = 0.0",
            "bem_normal_tol = -1e-6",
        ] {
            let e = config(bad).map(|_| ()).unwrap_err().to_string();
            let key = bad.split(' ').next().unwrap_or_default();
            assert!(e.contains(key) && e.contains("tolerances.toml"), "{bad}: {e}");
        }
    }
}
