//! Profiles by name or from files: SIMPACK `.prw`/`.prr` and plain two-column files in mm.

use std::path::Path;

use super::*;

impl Profile {
    /// A built-in profile by name (`s1002`, `60e1`, `uic60`, any case) or else a profile file
    /// (see [`Profile::read`]). With `kind`, a built-in of the other kind is refused; a name
    /// that is neither a built-in nor an existing file is [`ProfileError::Unknown`].
    pub fn by_name_or_path(spec: &str, kind: Option<ProfileKind>) -> Result<Profile, ProfileError> {
        let lower = spec.to_ascii_lowercase();
        if let Some(&(_, builtin_kind)) = BUILT_IN.iter().find(|(n, _)| *n == lower) {
            if let Some(k) = kind
                && k != builtin_kind
            {
                return Err(ProfileError::Shape {
                    name: spec.to_string(),
                    problem: format!("is a built-in {builtin_kind} profile, not a {k} profile"),
                });
            }
            return Ok(match builtin_kind {
                ProfileKind::Wheel => Profile::s1002(),
                ProfileKind::Rail => Profile::rail_60e1(),
            });
        }
        let path = Path::new(spec);
        if !path.exists() {
            return Err(ProfileError::Unknown { name: spec.to_string() });
        }
        Profile::read(path, kind)
    }

    /// Reads a profile file: SIMPACK `.prw` (wheel) / `.prr` (rail), or a plain two-column
    /// file of (u, v) in mm in this module's coordinates (wheel: s, f; rail: y, z up). `kind`
    /// is required for two-column files unless the extension says it (`.whe`, `.wheel` /
    /// `.rai`, `.rail`).
    pub fn read(path: &Path, kind: Option<ProfileKind>) -> Result<Profile, ProfileError> {
        let text = std::fs::read_to_string(path).map_err(|source| ProfileError::Io {
            file: path.into(),
            source,
        })?;
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        let name = path
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or("profile")
            .to_string();
        if ext == "prw" || ext == "prr" || text.contains("header.begin") {
            let file_kind = if ext == "prw" {
                ProfileKind::Wheel
            } else {
                ProfileKind::Rail
            };
            parse_simpack(path, &name, &text, kind.unwrap_or(file_kind))
        } else {
            let k = kind
                .or(match ext.as_str() {
                    "whe" | "wheel" => Some(ProfileKind::Wheel),
                    "rai" | "rail" => Some(ProfileKind::Rail),
                    _ => None,
                })
                .ok_or_else(|| ProfileError::KindUnknown { file: path.into() })?;
            parse_two_column(path, &name, &text, k)
        }
    }
}

/// A token of a data line that is not a finite number.
#[derive(Debug, thiserror::Error)]
#[error("not a finite number: {0:?}")]
struct NotANumber(String);

/// Numbers of a data line: whitespace, comma or semicolon separated.
fn numbers(line: &str) -> Result<Vec<f64>, NotANumber> {
    line.split(|c: char| c.is_whitespace() || c == ',' || c == ';')
        .filter(|t| !t.is_empty())
        .map(|t| match t.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(NotANumber(t.to_string())),
        })
        .collect()
}

/// Plain two-column file in mm: `#` or `!` start comments, blank lines ignored, a third
/// column (weight) is ignored.
fn parse_two_column(path: &Path, name: &str, text: &str, kind: ProfileKind) -> Result<Profile, ProfileError> {
    let mut pts = Vec::new();
    let mut lines = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = raw.split(['#', '!']).next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let nums = numbers(line).map_err(|p| ProfileError::Line {
            file: path.into(),
            line: i + 1,
            problem: p.to_string(),
        })?;
        if nums.len() < 2 {
            return Err(ProfileError::Line {
                file: path.into(),
                line: i + 1,
                problem: format!("expected two columns (y z in mm), found {}", nums.len()),
            });
        }
        pts.push((nums[0], nums[1]));
        lines.push(i + 1);
    }
    finish_points(path, name, kind, pts, &lines, 0.0)
}

/// SIMPACK `.prw`/`.prr`: honours `mirror.y`, `mirror.z`, `inversion`, `shift.y`, `shift.z`
/// and `units.len.f`; refuses a non-zero `rotate`. SIMPACK's profile axes have z downward for
/// both wheel and rail, and for a wheel y positive toward the flange before `mirror.y`.
fn parse_simpack(path: &Path, name: &str, text: &str, kind: ProfileKind) -> Result<Profile, ProfileError> {
    let lerr = |line: usize, problem: String| ProfileError::Line {
        file: path.into(),
        line,
        problem,
    };
    let mut in_points = false;
    let mut seen_points = false;
    let (mut mirror_y, mut mirror_z, mut inversion) = (false, false, false);
    let (mut shift_y, mut shift_z, mut unit_f) = (0.0, 0.0, 1000.0);
    let mut file_type: Option<i64> = None;
    let mut comment = String::new();
    let mut pts = Vec::new();
    let mut lines = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let ln = i + 1;
        let line = raw.split('!').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        if line == "point.begin" {
            in_points = true;
            seen_points = true;
            continue;
        }
        if line == "point.end" {
            in_points = false;
            continue;
        }
        if in_points {
            let nums = numbers(line).map_err(|p| lerr(ln, p.to_string()))?;
            if nums.len() < 2 {
                return Err(lerr(ln, format!("expected y z [weight], found {} numbers", nums.len())));
            }
            pts.push((nums[0], nums[1]));
            lines.push(ln);
            continue;
        }
        if let Some((key, value)) = line.split_once('=') {
            let key = key.trim();
            let value = value.trim();
            let num = || {
                value
                    .parse::<f64>()
                    .map_err(|_| lerr(ln, format!("{key}: not a number: {value:?}")))
            };
            let flag = || -> Result<bool, ProfileError> {
                match value.parse::<i64>() {
                    Ok(0) => Ok(false),
                    Ok(1) => Ok(true),
                    _ => Err(lerr(ln, format!("{key}: expected 0 or 1, found {value:?}"))),
                }
            };
            match key {
                "type" if file_type.is_none() => {
                    file_type = Some(value.parse::<i64>().map_err(|_| lerr(ln, format!("type: {value:?}")))?)
                }
                "mirror.y" => mirror_y = flag()?,
                "mirror.z" => mirror_z = flag()?,
                "inversion" => inversion = flag()?,
                "shift.y" => shift_y = num()?,
                "shift.z" => shift_z = num()?,
                "rotate" if num()? != 0.0 => {
                    return Err(lerr(ln, "rotate ≠ 0 is not supported".into()));
                }
                "units.len.f" => {
                    unit_f = num()?;
                    if !(unit_f > 0.0) {
                        return Err(lerr(ln, format!("units.len.f must be positive, found {value}")));
                    }
                }
                "comment" => comment = value.trim_matches('\'').to_string(),
                _ => {}
            }
        }
    }
    if !seen_points {
        return Err(ProfileError::File {
            file: path.into(),
            problem: "no point.begin … point.end block".into(),
        });
    }
    match (file_type, kind) {
        (Some(1), ProfileKind::Rail) | (Some(0), ProfileKind::Wheel) => {
            return Err(ProfileError::File {
                file: path.into(),
                problem: format!("header type = {} is not a {kind} profile", file_type.unwrap_or(-1)),
            });
        }
        _ => {}
    }
    // Order of the SIMPACK processing steps: shift, mirror, inversion; then to mm.
    let to_mm = 1000.0 / unit_f;
    let mut pts: Vec<(f64, f64)> = pts
        .into_iter()
        .map(|(y, z)| {
            let (mut y, mut z) = (y + shift_y, z + shift_z);
            if mirror_y {
                y = -y;
            }
            if mirror_z {
                z = -z;
            }
            (y * to_mm, z * to_mm)
        })
        .collect();
    if inversion {
        pts.reverse();
        lines.reverse();
    }
    // SIMPACK z is downward: a wheel's f is z, a rail's height is −z.
    if kind == ProfileKind::Rail {
        for p in &mut pts {
            p.1 = -p.1;
        }
    }
    let mut p = finish_points(path, name, kind, pts, &lines, 0.0)?;
    p.comment = comment;
    Ok(p)
}

/// Checks extent (units) and monotonicity and builds the spline. Rail points outside the
/// lateral extremes (the underside of the head, where u turns back) are dropped.
fn finish_points(
    path: &Path,
    name: &str,
    kind: ProfileKind,
    mut pts: Vec<(f64, f64)>,
    lines: &[usize],
    cant: f64,
) -> Result<Profile, ProfileError> {
    let ferr = |problem: String| ProfileError::File {
        file: path.into(),
        problem,
    };
    if pts.len() < 3 {
        return Err(ferr(format!("{} profile points, need at least 3", pts.len())));
    }
    let mut lines = lines.to_vec();
    if kind == ProfileKind::Rail {
        let imin = (0..pts.len())
            .min_by(|&a, &b| pts[a].0.total_cmp(&pts[b].0))
            .unwrap_or(0);
        let imax = (0..pts.len())
            .max_by(|&a, &b| pts[a].0.total_cmp(&pts[b].0))
            .unwrap_or(0);
        let (lo, hi) = (imin.min(imax), imin.max(imax));
        pts = pts[lo..=hi].to_vec();
        lines = lines[lo..=hi].to_vec();
    }
    let umin = pts.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
    let umax = pts.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max);
    let span = umax - umin;
    // Profiles in mm span some 10–200 mm laterally.
    if !(5.0..=400.0).contains(&span) {
        return Err(ferr(format!(
            "lateral extent {span:.4} mm: unexpected units (a wheel or rail profile spans some 10–200 mm)"
        )));
    }
    if pts.len() < 3 {
        return Err(ferr("fewer than 3 points on the rail head".into()));
    }
    let increasing = pts[pts.len() - 1].0 > pts[0].0;
    for i in 1..pts.len() {
        let ok = if increasing {
            pts[i].0 > pts[i - 1].0
        } else {
            pts[i].0 < pts[i - 1].0
        };
        if !ok {
            return Err(ProfileError::Line {
                file: path.into(),
                line: lines.get(i).copied().unwrap_or(0),
                problem: format!(
                    "lateral coordinate not monotonic ({} mm after {} mm)",
                    pts[i].0,
                    pts[i - 1].0
                ),
            });
        }
    }
    let m: Vec<(f64, f64)> = pts.iter().map(|&(u, v)| (u * 1e-3, v * 1e-3)).collect();
    let mut p = Profile::from_points(name, kind, &m)?;
    p.cant_in_data = cant;
    Ok(p)
}
