//! The Harris map (STE peak to peak and first harmonic against torque, for a family of relief
//! amounts) and the search for the tip relief that minimises the STE at one torque.

use super::geometry::GearPair;
use super::relief::{Relief, ReliefShape, TipRelief};
use super::ste::{LoadedContact, SteError};
use super::tvms::Tvms;

/// One curve of the map: a relief and its STE at each torque.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct HarrisCurve {
    /// The relief of this curve.
    pub relief: Relief,
    /// STE peak to peak at each torque, m.
    pub peak_to_peak: Vec<f64>,
    /// Amplitude of the first mesh harmonic at each torque, m.
    pub first_harmonic: Vec<f64>,
}

/// A Harris map.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct HarrisMap {
    /// Pinion torques, N·m.
    pub torques: Vec<f64>,
    /// One curve per relief amount.
    pub curves: Vec<HarrisCurve>,
}

/// The map of `pair` over `torques` for each relief of `reliefs`.
pub fn harris_map(
    pair: &GearPair,
    tvms: &Tvms,
    reliefs: &[Relief],
    torques: &[f64],
) -> Result<HarrisMap, SteError> {
    Ok(HarrisMap {
        torques: torques.to_vec(),
        curves: reliefs
            .iter()
            .map(|relief| harris_curve(pair, tvms, relief, torques))
            .collect::<Result<_, _>>()?,
    })
}

/// [`harris_map`], asking `go_on` before each curve: `None` where it said stop (the explorer's
/// map thread, once a newer release no longer wants its map).
pub fn harris_map_while(
    pair: &GearPair,
    tvms: &Tvms,
    reliefs: &[Relief],
    torques: &[f64],
    go_on: impl Fn() -> bool,
) -> Result<Option<HarrisMap>, SteError> {
    let mut curves = Vec::with_capacity(reliefs.len());
    for relief in reliefs {
        if !go_on() {
            return Ok(None);
        }
        curves.push(harris_curve(pair, tvms, relief, torques)?);
    }
    Ok(Some(HarrisMap {
        torques: torques.to_vec(),
        curves,
    }))
}

/// One curve of a Harris map: the STE of `relief` at each of `torques`.
fn harris_curve(
    pair: &GearPair,
    tvms: &Tvms,
    relief: &Relief,
    torques: &[f64],
) -> Result<HarrisCurve, SteError> {
    let mut peak_to_peak = Vec::with_capacity(torques.len());
    let mut first_harmonic = Vec::with_capacity(torques.len());
    for &t in torques {
        let c = LoadedContact::compute(pair, tvms, relief, t)?;
        peak_to_peak.push(c.ste.peak_to_peak);
        first_harmonic.push(c.ste.harmonics[0]);
    }
    Ok(HarrisCurve {
        relief: *relief,
        peak_to_peak,
        first_harmonic,
    })
}

/// What the relief search minimises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Objective {
    /// STE peak to peak.
    PeakToPeak,
    /// Amplitude of the STE's first mesh harmonic.
    FirstHarmonic,
}

impl Objective {
    /// Its name in words.
    pub fn label(self) -> &'static str {
        match self {
            Self::PeakToPeak => "STE peak to peak",
            Self::FirstHarmonic => "STE first harmonic",
        }
    }
}

/// The bounds of the relief search, m.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ReliefBounds {
    /// Largest amount of either tip.
    pub max_amount: f64,
    /// Longest extent of either tip (at most the path of contact).
    pub max_length: f64,
    /// Shapes to try.
    pub shapes: &'static [ReliefShape],
}

/// The best relief found.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Optimum {
    /// The relief.
    pub relief: Relief,
    /// Its objective value, m.
    pub value: f64,
    /// The objective without relief, m.
    pub unmodified: f64,
    /// Loaded contacts evaluated.
    pub evaluations: usize,
}

/// Grid points per bound in the symmetric start search.
const GRID: usize = 21;

/// Finds the relief within `bounds` that minimises `objective` at `torque`: for each shape a
/// grid over equal relief of both tips (amount × length), then a compass search over the
/// four values (each tip's amount and length) from the best grid point, the step halved until
/// it is 1/1000 of the bounds. The STE is not smooth in the relief (the sorted gaps switch),
/// which is why no gradient is used.
pub fn optimise_relief(
    pair: &GearPair,
    tvms: &Tvms,
    torque: f64,
    bounds: &ReliefBounds,
    objective: Objective,
) -> Result<Optimum, SteError> {
    let path = tvms.path_end - tvms.path_start;
    let max_length = bounds.max_length.min(path);
    let max_amount = bounds.max_amount;
    if !(max_length > 0.0 && max_amount > 0.0) {
        return Err(SteError::Bounds {
            max_amount_um: max_amount * 1e6,
            max_length_mm: max_length * 1e3,
        });
    }
    let mut evaluations = 0;
    let mut eval = |r: &Relief| -> Result<f64, SteError> {
        evaluations += 1;
        let c = LoadedContact::compute(pair, tvms, r, torque)?;
        Ok(match objective {
            Objective::PeakToPeak => c.ste.peak_to_peak,
            Objective::FirstHarmonic => c.ste.harmonics[0],
        })
    };
    let unmodified = eval(&Relief::NONE)?;
    let mut best = (Relief::NONE, unmodified);
    for &shape in bounds.shapes {
        let mut start = (Relief::NONE, unmodified);
        for a in 1..GRID {
            for l in 1..GRID {
                let r = Relief::symmetric(
                    max_amount * a as f64 / (GRID - 1) as f64,
                    max_length * l as f64 / (GRID - 1) as f64,
                    shape,
                );
                let v = eval(&r)?;
                if v < start.1 {
                    start = (r, v);
                }
            }
        }
        // Compass search over [C1, L1, C2, L2].
        let upper = [max_amount, max_length, max_amount, max_length];
        let mut x = to_vector(&start.0);
        let mut fx = start.1;
        let mut step = [
            max_amount / (GRID - 1) as f64,
            max_length / (GRID - 1) as f64,
            max_amount / (GRID - 1) as f64,
            max_length / (GRID - 1) as f64,
        ];
        while step[0] > 1e-3 * max_amount.max(f64::MIN_POSITIVE)
            || step[1] > 1e-3 * max_length.max(f64::MIN_POSITIVE)
        {
            let mut improved = false;
            for d in 0..4 {
                for sign in [1.0, -1.0] {
                    let mut y = x;
                    y[d] = (y[d] + sign * step[d]).clamp(0.0, upper[d]);
                    if y == x {
                        continue;
                    }
                    let r = from_vector(&y, shape);
                    let v = eval(&r)?;
                    if v < fx {
                        (x, fx) = (y, v);
                        improved = true;
                    }
                }
            }
            if !improved {
                for s in &mut step {
                    *s *= 0.5;
                }
            }
        }
        if fx < best.1 {
            best = (from_vector(&x, shape), fx);
        }
    }
    Ok(Optimum {
        relief: best.0,
        value: best.1,
        unmodified,
        evaluations,
    })
}

fn to_vector(r: &Relief) -> [f64; 4] {
    [
        r.pinion.amount,
        r.pinion.length,
        r.gear.amount,
        r.gear.length,
    ]
}

/// A relief from [C1, L1, C2, L2]; a tip with no length has no amount either.
fn from_vector(x: &[f64; 4], shape: ReliefShape) -> Relief {
    let tip = |amount: f64, length: f64| TipRelief {
        amount: if length > 0.0 { amount } else { 0.0 },
        length,
    };
    Relief {
        pinion: tip(x[0], x[1]),
        gear: tip(x[2], x[3]),
        shape,
    }
}

/// Torques of the Harris map the command line and the explorer draw (0 to 2× in steps of 5 %).
pub const MAP_TORQUES: usize = 41;
/// Relief amounts of the Harris map (0 to 2× the relief in steps of 0.2×).
pub const MAP_RELIEFS: usize = 11;

/// The default bounds of the relief search for a pair whose unmodified mean STE at the torque
/// is `mean_ste` (m): amounts up to 4 × that, lengths up to half the path of contact, both
/// shapes.
pub fn default_bounds(pair: &GearPair, mean_ste: f64) -> ReliefBounds {
    ReliefBounds {
        max_amount: 4.0 * mean_ste,
        max_length: 0.5 * pair.path_length(),
        shapes: &[ReliefShape::Linear, ReliefShape::Parabolic],
    }
}

/// The length of the "long" relief: (ε − ⌈ε⌉ + 1) p_b, the zone at each end of the path where
/// one pair more is in contact than in the middle, m.
pub fn long_relief_length(pair: &GearPair) -> f64 {
    let n = pair.max_pairs_in_contact() as f64;
    ((pair.contact_ratio - (n - 1.0)) * pair.base_pitch).clamp(0.0, pair.path_length())
}

/// `count` torques from 0 to `2 × design`, N·m (the Harris map's axis).
pub fn map_torques(design: f64, count: usize) -> Vec<f64> {
    let n = count.max(2);
    (0..n)
        .map(|i| 2.0 * design * i as f64 / (n - 1) as f64)
        .collect()
}

/// A family of `count` reliefs for the Harris map: `base` with its amounts scaled from 0 to
/// 2 × (so `base` itself is in the family when `count` is odd); where `base` has no relief,
/// the long symmetric relief of `shape` with amounts from 0 to 2 × `reference` (m).
pub fn relief_family(pair: &GearPair, base: &Relief, reference: f64, count: usize) -> Vec<Relief> {
    let n = count.max(2);
    let base = if base.is_none() {
        Relief::symmetric(reference, long_relief_length(pair), base.shape)
    } else {
        *base
    };
    (0..n)
        .map(|i| base.scaled(2.0 * i as f64 / (n - 1) as f64))
        .collect()
}
