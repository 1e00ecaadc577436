//! What Kaiser (2012), "Refining the modelling of vehicle–track interaction", Vehicle System
//! Dynamics 50:sup1, reports for the four configurations (§3; centred running at 200 km/h in
//! Figures 8–12, permanent hunting in Figures 13–14), as the study compares them.

use serde::Serialize;

/// The paper's figures, each with where it stands in the paper.
#[derive(Debug, Clone, Serialize)]
pub struct Paper {
    /// Angle between the wheel rim and the rail head in centred running (Figure 12), mrad.
    pub rim_rail_angle_mrad: Angles,
    /// The two maxima of the frictional power density in the leading wheel's patch, left and
    /// right part of the patch, in centred running (Figure 11), W/mm².
    pub power_density_maxima_w_mm2: Maxima,
    /// Speeds at which only FF hunts permanently, km/h (§3.2).
    pub only_ff_hunts_kmh: Vec<f64>,
    /// Speed range in which RR does not hunt permanently, km/h (§3.2).
    pub rr_no_hunting_kmh: [f64; 2],
    /// RR's phase portraits bend sharply at this wheelset displacement (flange impact), mm.
    pub rr_sharp_bends_mm: f64,
    pub source: &'static str,
}

#[derive(Debug, Clone, Serialize)]
pub struct Angles {
    #[serde(rename = "RR")]
    pub rr: f64,
    #[serde(rename = "FF")]
    pub ff: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct Maxima {
    #[serde(rename = "RR")]
    pub rr: [f64; 2],
    #[serde(rename = "FF")]
    pub ff: [f64; 2],
}

pub fn paper() -> Paper {
    Paper {
        rim_rail_angle_mrad: Angles { rr: 25.0, ff: 26.0 },
        power_density_maxima_w_mm2: Maxima {
            rr: [13.0, 7.0],
            ff: [4.0, 5.0],
        },
        only_ff_hunts_kmh: vec![330.0, 340.0],
        rr_no_hunting_kmh: [330.0, 380.0],
        rr_sharp_bends_mm: 7.0,
        source: "Kaiser 2012, Vehicle System Dynamics 50:sup1, §3 (Figures 8–14)",
    }
}
