//! The geometry sliders' limits: where along each slider's track the design, the rest of it
//! as it is, passes the geometry checks, and the checks' messages in the user's words.

use crate::study::PairConfig;

/// Where a slider's value gives a valid design, the rest of the design as it is: what the
/// slider marks on its track and says on hover.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SliderLimit {
    /// The values of the slider's range that fail a geometry check, as intervals (file units).
    pub invalid: Vec<(f64, f64)>,
    /// The valid interval around the current value (or the first valid one), if any.
    pub valid: Option<(f64, f64)>,
    /// Why the design fails just below the valid interval, and just above it.
    pub reasons: [Option<String>; 2],
    /// The design (with this slider's field left out) the limit was found for.
    key: Option<PairConfig>,
}

/// Samples a slider's range is scanned at for its limits.
pub const LIMIT_SAMPLES: usize = 160;

/// A geometry slider whose valid range is marked: its field, how it reads and sets the design.
#[derive(Debug, Clone, Copy)]
pub struct LimitedField {
    /// The field (its name, unit and range).
    pub field: crate::study::fields::Field,
    /// Its value in the design.
    pub get: fn(&PairConfig) -> f64,
    /// Sets it (teeth rounded to whole ones).
    pub set: fn(&mut PairConfig, f64),
}

/// The geometry sliders with their limits marked: the pressure angle and addendum coefficient
/// (in the panel's first rows), then those under "More geometry and gearbox".
pub const LIMITED_FIELDS: [LimitedField; 8] = {
    use crate::study::fields::{ADDENDUM, CLEARANCE, MODULE, PRESSURE_ANGLE, PROFILE_SHIFT, TEETH};
    [
        LimitedField {
            field: PRESSURE_ANGLE,
            get: |p| p.pressure_angle_deg,
            set: |p, v| p.pressure_angle_deg = v,
        },
        LimitedField {
            field: ADDENDUM,
            get: |p| p.addendum_coefficient,
            set: |p, v| p.addendum_coefficient = v,
        },
        LimitedField {
            field: MODULE,
            get: |p| p.module_mm,
            set: |p, v| p.module_mm = v,
        },
        LimitedField {
            field: TEETH,
            get: |p| f64::from(p.teeth[0]),
            set: |p, v| p.teeth[0] = v.round() as u32,
        },
        LimitedField {
            field: TEETH,
            get: |p| f64::from(p.teeth[1]),
            set: |p, v| p.teeth[1] = v.round() as u32,
        },
        LimitedField {
            field: PROFILE_SHIFT,
            get: |p| p.profile_shift[0],
            set: |p, v| p.profile_shift[0] = v,
        },
        LimitedField {
            field: PROFILE_SHIFT,
            get: |p| p.profile_shift[1],
            set: |p, v| p.profile_shift[1] = v,
        },
        LimitedField {
            field: CLEARANCE,
            get: |p| p.tip_clearance_coefficient,
            set: |p, v| p.tip_clearance_coefficient = v,
        },
    ]
};

/// Whether a field's slider is logarithmic: where its range spans more than two decades (or
/// reaches beyond 1,000), so that the small values can be reached.
pub fn logarithmic_slider(field: crate::study::fields::Field) -> bool {
    (field.min > 0.0 && field.max / field.min > 100.0) || field.max > 1000.0
}

/// Where a slider's value `v` sits along its track, 0 to 1 (in log space on a logarithmic one).
pub fn slider_position(field: crate::study::fields::Field, v: f64) -> f64 {
    let t = if logarithmic_slider(field) && field.min > 0.0 {
        (v.max(field.min).ln() - field.min.ln()) / (field.max.ln() - field.min.ln())
    } else {
        (v - field.min) / (field.max - field.min)
    };
    t.clamp(0.0, 1.0)
}

/// The slider's value at track position `t` (0 to 1): [`slider_position`]'s inverse.
fn slider_value(field: crate::study::fields::Field, t: f64) -> f64 {
    let v = if logarithmic_slider(field) && field.min > 0.0 {
        (field.min.ln() + t * (field.max.ln() - field.min.ln())).exp()
    } else {
        field.min + t * (field.max - field.min)
    };
    // exp(ln) rounds: the ends exactly, nothing beyond them.
    v.clamp(field.min, field.max)
}

impl SliderLimit {
    /// The limit of `f` for `params`, scanning its whole track evenly (in log space on a
    /// logarithmic slider); kept as it is when only this field changed since.
    pub(super) fn update(&mut self, params: &PairConfig, f: &LimitedField) {
        let LimitedField { field, get, set } = *f;
        let mut key = params.clone();
        set(&mut key, field.min);
        if self.key.as_ref() == Some(&key) {
            return;
        }
        let (lo, hi) = (field.min, field.max);
        // Evenly along the track: in track units from here on, values only to check.
        let step = 1.0 / (LIMIT_SAMPLES - 1) as f64;
        // (track position, value as set, check): one design per sample, set and checked.
        let samples: Vec<(f64, f64, Result<(), String>)> = (0..LIMIT_SAMPLES)
            .map(|i| {
                let t = step * i as f64;
                let mut p = params.clone();
                set(&mut p, slider_value(field, t));
                let checked = p
                    .to_gear_pair(std::path::Path::new("explorer"))
                    .map(|_| ())
                    .map_err(|e| in_words(&e.to_string()));
                (t, get(&p), checked)
            })
            .collect();
        let at = |t: f64| slider_value(field, t.clamp(0.0, 1.0));
        let mut invalid: Vec<(f64, f64)> = Vec::new();
        for (i, (t, _, r)) in samples.iter().enumerate() {
            if r.is_err() {
                let a = if i == 0 { lo } else { at(t - 0.5 * step) };
                let b = if i + 1 == samples.len() {
                    hi
                } else {
                    at(t + 0.5 * step)
                };
                match invalid.last_mut() {
                    Some(last) if (last.1 - a).abs() <= 1e-9 * (hi - lo) => last.1 = b,
                    _ => invalid.push((a, b)),
                }
            }
        }
        // The valid run around the current value, else the first.
        let mut runs: Vec<(usize, usize)> = Vec::new();
        for (i, (_, _, r)) in samples.iter().enumerate() {
            if r.is_ok() {
                match runs.last_mut() {
                    Some(run) if run.1 + 1 == i => run.1 = i,
                    _ => runs.push((i, i)),
                }
            }
        }
        let t_value = slider_position(field, get(params));
        let run = runs
            .iter()
            .find(|(a, b)| samples[*a].0 - step <= t_value && t_value <= samples[*b].0 + step)
            .or_else(|| runs.first())
            .copied();
        self.valid = run.map(|(a, b)| {
            (
                if a == 0 { lo } else { samples[a].1 },
                if b + 1 == samples.len() {
                    hi
                } else {
                    samples[b].1
                },
            )
        });
        self.reasons = match run {
            Some((a, b)) => [
                a.checked_sub(1).and_then(|i| samples[i].2.clone().err()),
                samples.get(b + 1).and_then(|s| s.2.clone().err()),
            ],
            None => [samples.first().and_then(|s| s.2.clone().err()), None],
        };
        self.invalid = invalid;
        self.key = Some(key);
    }
}

/// A geometry message as the editor shows it: without the file and the pair (the window shows
/// which design), the pair's fields by their names rather than their file keys, and the
/// bounds of a range to four figures ("addendum coefficient = 1.6 is outside the range this
/// design allows, 0.3 to 1.514").
pub fn in_words(message: &str) -> String {
    let mut m = message.replace("explorer: ", "");
    if m.starts_with("pair \"") {
        if let Some(i) = m.find("\": ") {
            m = m[i + 3..].to_string();
        }
    }
    use crate::study::fields::*;
    for f in [
        MODULE,
        TEETH,
        PRESSURE_ANGLE,
        ADDENDUM,
        CLEARANCE,
        PROFILE_SHIFT,
        FACE_WIDTH,
        RACK_TIP_RADIUS,
        BORE,
        CENTER_DISTANCE,
        BACKLASH,
        HELIX_ANGLE,
    ] {
        m = m.replace(&format!("{} = ", f.key), &format!("{} = ", f.what));
        m = m.replace(&format!("{}[", f.key), &format!("{}[", f.what));
    }
    const RANGE: &str = " is outside the allowed range [";
    if let Some(i) = m.find(RANGE) {
        let rest = &m[i + RANGE.len()..];
        if let Some(j) = rest.find(']') {
            let bounds: Vec<f64> = rest[..j]
                .split(',')
                .filter_map(|b| b.trim().parse().ok())
                .collect();
            if let [lo, hi] = bounds[..] {
                let four = |v: f64| crate::units::significant(v, 4);
                m = format!(
                    "{} is outside the range this design allows, {} to {}{}",
                    &m[..i],
                    four(lo),
                    four(hi),
                    &rest[j + 1..]
                );
            }
        }
    }
    m
}
