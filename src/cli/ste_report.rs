//! `hcr-explorer ste`: the loaded tooth contact of each pair (static transmission error, load
//! sharing, contact pressure) as a table, JSON or CSV; the Harris map as CSV and PNG; the relief
//! search.

use std::fmt::Write as _;
use std::process::ExitCode;

use anyhow::Context;
use serde::Serialize;

use super::args::{Format, ObjectiveArg, ShapeArg, SteArgs};
use super::{check_option, emit, file_stem};
use crate::output::plot::{family_colour, render_png, LinePlot, Series};
use crate::sim::harris::{
    default_bounds, harris_map, map_torques, optimise_relief, relief_family, HarrisMap, Objective,
    Optimum, MAP_RELIEFS, MAP_TORQUES,
};
use crate::sim::relief::{Relief, ReliefShape};
use crate::sim::ste::LoadedContact;
use crate::sim::tvms::Tvms;
use crate::sim::GearPair;
use crate::study::fields;
use crate::study::{Design, ReliefConfig, ReliefConfigError, Study};
use crate::units::rad_to_deg;

/// The loaded contact of one pair, and what `--optimise` and `--map` add.
#[derive(Debug, Clone)]
pub struct PairSte {
    /// Name.
    pub name: String,
    /// Geometry.
    pub pair: GearPair,
    /// Mesh stiffness.
    pub tvms: Tvms,
    /// The loaded contact with the relief reported.
    pub contact: LoadedContact,
    /// The same torque without relief.
    pub unmodified: LoadedContact,
    /// The relief search's result, if asked for.
    pub optimum: Option<(Optimum, Objective)>,
    /// The Harris map, if asked for.
    pub map: Option<HarrisMap>,
}

/// Runs the command.
pub fn ste_cmd(args: &SteArgs) -> anyhow::Result<ExitCode> {
    let study = args.study.load()?;
    let torque = check_option(
        "--torque",
        fields::TORQUE,
        args.torque.unwrap_or(study.gearbox_config.input_torque_nm),
    )?;
    if (args.map || args.optimise) && torque == 0.0 {
        anyhow::bail!(
            "--map and --optimise need a torque > 0 N·m (the map runs from 0 to 2 × the torque; the search minimises the STE under it)"
        );
    }
    let objective = match args.objective {
        ObjectiveArg::Pp => Objective::PeakToPeak,
        ObjectiveArg::H1 => Objective::FirstHarmonic,
    };
    let mut results = Vec::new();
    for d in study.select(&args.pair)? {
        let r = pair_ste(&study, d, args, torque, objective)
            .with_context(|| format!("pair \"{}\"", d.name))?;
        results.push(r);
    }
    // The report first: where it cannot be written, no map files are left behind either.
    let text = match args.format {
        Format::Table => ste_table(&results),
        Format::Json => ste_json(&results),
        Format::Csv => ste_csv(&results)?,
    };
    emit(&text, args.out.as_ref())?;
    if args.map || args.optimise {
        // Held until the files are written: a second run into the same folder is refused.
        let _claim = crate::output::write::claim_dir(&args.out_dir)?;
        // Every pair's CSV and plots appear together or not at all.
        let mut files = Vec::new();
        for r in &results {
            let Some(map) = &r.map else { continue };
            let stem = file_stem(&r.name);
            files.push((
                args.out_dir.join(format!("harris_{stem}.csv")),
                harris_csv(&r.name, map)?.into_bytes(),
            ));
            for (name, plot) in harris_plots(r, torque) {
                let path = args.out_dir.join(format!("{name}_{stem}.png"));
                files.push((path, render_png(&plot, 1000, 620)?));
            }
        }
        crate::output::write::write_set(&files)?;
        for (path, _) in &files {
            note!("wrote {}", path.display());
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// The design's relief with the command line's overrides, checked as the file's would be (the
/// file's values as written, so that an override of one field keeps the others); an error
/// names the option where the value came from the command line.
fn relief_of(d: &Design, args: &SteArgs) -> anyhow::Result<Relief> {
    let option = |key: &str| -> Option<&'static str> {
        match key {
            "pinion_um" => args.pinion_relief_um.map(|_| "--pinion-relief-um"),
            "pinion_length_mm" => args
                .pinion_relief_length_mm
                .map(|_| "--pinion-relief-length-mm"),
            "gear_um" => args.gear_relief_um.map(|_| "--gear-relief-um"),
            "gear_length_mm" => args
                .gear_relief_length_mm
                .map(|_| "--gear-relief-length-mm"),
            _ => None,
        }
    };
    let mut c = d.config.relief.unwrap_or_default();
    if let Some(v) = args.pinion_relief_um {
        c.pinion_um = v;
    }
    if let Some(v) = args.pinion_relief_length_mm {
        c.pinion_length_mm = v;
    }
    if let Some(v) = args.gear_relief_um {
        c.gear_um = v;
    }
    if let Some(v) = args.gear_relief_length_mm {
        c.gear_length_mm = v;
    }
    if let Some(s) = args.relief_shape {
        c.shape = match s {
            ShapeArg::Linear => ReliefShape::Linear,
            ShapeArg::Parabolic => ReliefShape::Parabolic,
        };
    }
    match c.to_relief(d.pair.path_length() * 1e3) {
        Ok(r) => Ok(r),
        Err(ReliefConfigError::Range(mut e)) => {
            if let Some(o) = option(e.key) {
                e.key = o;
            }
            Err(e.into())
        }
        Err(ReliefConfigError::NoLength {
            amount_key,
            amount,
            length_key,
        }) => {
            // Given on the command line: the length is asked for as an option too.
            let (amount_name, length_name) = match option(amount_key) {
                Some(o) => (o, o.replace("-um", "-length-mm")),
                None => (amount_key, length_key.to_string()),
            };
            anyhow::bail!(
                "{amount_name} = {amount} µm needs {length_name} > 0 mm: a relief spreads over a length"
            )
        }
    }
}

fn pair_ste(
    study: &Study,
    d: &Design,
    args: &SteArgs,
    torque: f64,
    objective: Objective,
) -> anyhow::Result<PairSte> {
    let tvms = crate::study::designs::tvms(study, d)?;
    let mut relief = relief_of(d, args)?;
    let unmodified = LoadedContact::compute(&d.pair, &tvms, &Relief::NONE, torque)?;
    let optimum = if args.optimise {
        let mut bounds = default_bounds(&d.pair, unmodified.ste.mean);
        if let Some(v) = args.max_relief_um {
            let f = fields::RELIEF_AMOUNT.keyed("--max-relief-um");
            bounds.max_amount = f.check_within(v, 1e-3, f.max)? * 1e-6;
        }
        if let Some(v) = args.max_relief_length_mm {
            let path_mm = d.pair.path_length() * 1e3;
            bounds.max_length = fields::RELIEF_LENGTH
                .keyed("--max-relief-length-mm")
                .check_within(v, 1e-3, path_mm)?
                * 1e-3;
        }
        let o = optimise_relief(&d.pair, &tvms, torque, &bounds, objective)?;
        relief = o.relief;
        Some((o, objective))
    } else {
        None
    };
    let contact = LoadedContact::compute(&d.pair, &tvms, &relief, torque)?;
    let map = if args.map || args.optimise {
        let family = relief_family(&d.pair, &relief, unmodified.ste.mean, MAP_RELIEFS);
        Some(harris_map(
            &d.pair,
            &tvms,
            &family,
            &map_torques(torque, MAP_TORQUES),
        )?)
    } else {
        None
    };
    Ok(PairSte {
        name: d.name.clone(),
        pair: d.pair.clone(),
        tvms,
        contact,
        unmodified,
        optimum,
        map,
    })
}

fn um(v: f64) -> f64 {
    v * 1e6
}

/// The relief in words: "pinion 8.00 µm over 3.20 mm, gear …, linear".
pub fn relief_words(r: &Relief) -> String {
    if r.is_none() {
        return "none (perfect involutes)".into();
    }
    let tip = |t: crate::sim::relief::TipRelief| {
        if t.amount == 0.0 {
            "none".to_string()
        } else {
            format!("{:.3} µm over {:.3} mm", um(t.amount), t.length * 1e3)
        }
    };
    format!(
        "pinion {}, gear {}, {}",
        tip(r.pinion),
        tip(r.gear),
        r.shape.name()
    )
}

/// The text report.
pub fn ste_table(results: &[PairSte]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "Loaded tooth contact: static transmission error (STE) along the line of action"
    );
    let _ = writeln!(
        out,
        "F = T / r_b1 shared by the pairs in contact: F_i = k_i (δ − e_i) where the relief gap e_i is closed\n"
    );
    for r in results {
        let c = &r.contact;
        let u = &r.unmodified;
        let _ = writeln!(
            out,
            "{}: ε = {:.4}, torque {:.1} N·m, F = {:.1} N, relief: {}",
            r.name,
            r.pair.contact_ratio,
            c.torque,
            c.force,
            relief_words(&c.relief)
        );
        if let Some((o, objective)) = &r.optimum {
            let _ = writeln!(
                out,
                "  optimised for the {} at this torque: {:.4} µm (unmodified {:.4} µm); {} reliefs tried",
                objective.label(),
                um(o.value),
                um(o.unmodified),
                o.evaluations
            );
        }
        let w = 13;
        // Without relief the two columns would be the same: one is shown.
        let both = !c.relief.is_none();
        if both {
            let _ = writeln!(out, "  {:<44}{:>w$}{:>w$}", "", "with relief", "unmodified");
        }
        // One row: `value` of the relieved contact, and beside it of the unmodified one.
        let mut row = |label: &str, value: &dyn Fn(&LoadedContact) -> String| {
            let a = value(c);
            if both {
                let b = value(u);
                let _ = writeln!(out, "  {label:<44}{a:>w$}{b:>w$}");
            } else {
                let _ = writeln!(out, "  {label:<44}{a:>w$}");
            }
        };
        let none = || "—".to_string();
        row("STE mean (µm)", &|x| format!("{:.3}", um(x.ste.mean)));
        row("STE peak to peak (µm)", &|x| {
            format!("{:.3}", um(x.ste.peak_to_peak))
        });
        for h in 0..3 {
            row(
                &format!("STE mesh harmonic {} amplitude (µm)", h + 1),
                &|x| format!("{:.3}", um(x.ste.harmonics[h])),
            );
        }
        row("loaded contact ratio (pairs carrying load)", &|x| {
            format!("{:.4}", x.loaded_contact_ratio)
        });
        row("loaded path, s from T₁ (mm)", &|x| {
            x.loaded_path
                .map_or_else(none, |(a, b)| format!("{:.2}–{:.2}", a * 1e3, b * 1e3))
        });
        row("largest load share of one pair", &|x| {
            format!("{:.3}", x.max_load_share)
        });
        row("largest pair force per face width (N/mm)", &|x| {
            x.max_force_per_width
                .map_or_else(none, |(f, _)| format!("{:.1}", f * 1e-3))
        });
        row("  Hertz pressure there (MPa)", &|x| {
            x.max_force_per_width
                .map_or_else(none, |_| format!("{:.0}", x.hertz_at_max_force * 1e-6))
        });
        row("largest Hertz pressure on the path (MPa)", &|x| {
            x.max_hertz_pressure
                .map_or_else(none, |(p, _)| format!("{:.0}", p * 1e-6))
        });
        row("  at s from T₁ (mm)", &|x| {
            x.max_hertz_pressure
                .map_or_else(none, |(_, s)| format!("{:.2}", s * 1e3))
        });
        row("mean loaded mesh stiffness dF/dδ (N/µm)", &|x| {
            format!("{:.1}", x.mean_stiffness * 1e-6)
        });
        let _ = writeln!(
            out,
            "  path of contact s_A–s_E = {:.2}–{:.2} mm; unmodified STE = F / K_total(θ)\n",
            r.pair.path_start * 1e3,
            r.pair.path_end * 1e3
        );
    }
    out
}

/// The JSON of one STE.
#[derive(Debug, Serialize)]
struct SteJson {
    mean_um: f64,
    pp_um: f64,
    harmonics_um: [f64; 3],
}

impl SteJson {
    fn of(c: &LoadedContact) -> Self {
        Self {
            mean_um: um(c.ste.mean),
            pp_um: um(c.ste.peak_to_peak),
            harmonics_um: c.ste.harmonics.map(um),
        }
    }
}

#[derive(Debug, Serialize)]
struct OptimumJson {
    objective: Objective,
    value_um: f64,
    unmodified_um: f64,
    evaluations: usize,
}

#[derive(Debug, Serialize)]
struct PairJson<'a> {
    name: &'a str,
    torque_nm: f64,
    force_n: f64,
    contact_ratio: f64,
    relief: ReliefConfig,
    ste: SteJson,
    unmodified_ste: SteJson,
    loaded_contact_ratio: f64,
    loaded_path_mm: Option<[f64; 2]>,
    max_load_share: f64,
    max_force_per_width_n_per_mm: Option<f64>,
    max_force_at_mm: Option<f64>,
    hertz_at_max_force_mpa: f64,
    max_hertz_pressure_mpa: Option<f64>,
    max_hertz_at_mm: Option<f64>,
    mean_mesh_stiffness_n_per_um: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    optimum: Option<OptimumJson>,
}

#[derive(Debug, Serialize)]
struct Doc<'a> {
    pairs: Vec<PairJson<'a>>,
}

/// The JSON report.
pub fn ste_json(results: &[PairSte]) -> String {
    let doc = Doc {
        pairs: results
            .iter()
            .map(|r| {
                let c = &r.contact;
                PairJson {
                    name: &r.name,
                    torque_nm: c.torque,
                    force_n: c.force,
                    contact_ratio: r.pair.contact_ratio,
                    relief: ReliefConfig::from_relief(&c.relief),
                    ste: SteJson::of(c),
                    unmodified_ste: SteJson::of(&r.unmodified),
                    loaded_contact_ratio: c.loaded_contact_ratio,
                    loaded_path_mm: c.loaded_path.map(|(a, b)| [a * 1e3, b * 1e3]),
                    max_load_share: c.max_load_share,
                    max_force_per_width_n_per_mm: c.max_force_per_width.map(|m| m.0 * 1e-3),
                    max_force_at_mm: c.max_force_per_width.map(|m| m.1 * 1e3),
                    hertz_at_max_force_mpa: c.hertz_at_max_force * 1e-6,
                    max_hertz_pressure_mpa: c.max_hertz_pressure.map(|m| m.0 * 1e-6),
                    max_hertz_at_mm: c.max_hertz_pressure.map(|m| m.1 * 1e3),
                    mean_mesh_stiffness_n_per_um: c.mean_stiffness * 1e-6,
                    optimum: r.optimum.as_ref().map(|(o, objective)| OptimumJson {
                        objective: *objective,
                        value_um: um(o.value),
                        unmodified_um: um(o.unmodified),
                        evaluations: o.evaluations,
                    }),
                }
            })
            .collect(),
    };
    serde_json::to_string_pretty(&doc).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}")) + "\n"
}

/// CSV: the STE and each pair's position, gap, force and share at every position of one mesh
/// cycle.
pub fn ste_csv(results: &[PairSte]) -> Result<String, csv::Error> {
    let max_pairs = results
        .iter()
        .flat_map(|r| r.contact.positions.iter().map(|p| p.pairs.len()))
        .max()
        .unwrap_or(1);
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header: Vec<String> = [
        "pair",
        "torque_nm",
        "pinion_angle_deg",
        "cycle_position_mm",
        "ste_um",
        "ste_unmodified_um",
        "mesh_stiffness_n_per_um",
        "pairs_loaded",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for j in 1..=max_pairs {
        for col in ["s_mm", "gap_um", "force_n", "share", "hertz_mpa"] {
            header.push(format!("pair{j}_{col}"));
        }
    }
    w.write_record(&header)?;
    for r in results {
        let c = &r.contact;
        for (p, q) in c.positions.iter().zip(&r.unmodified.positions) {
            let mut rec = vec![
                r.name.clone(),
                format!("{:.3}", c.torque),
                format!("{:.6}", rad_to_deg(p.sigma / r.tvms.pinion_base_radius)),
                format!("{:.6}", p.sigma * 1e3),
                format!("{:.6}", um(p.ste)),
                format!("{:.6}", um(q.ste)),
                format!("{:.3}", p.stiffness * 1e-6),
                p.pairs.iter().filter(|l| l.force > 0.0).count().to_string(),
            ];
            for j in 0..max_pairs {
                match p.pairs.get(j) {
                    Some(l) => {
                        let share = c.share(l.force);
                        rec.push(format!("{:.6}", l.s * 1e3));
                        rec.push(format!("{:.6}", um(l.gap)));
                        rec.push(format!("{:.3}", l.force));
                        rec.push(format!("{share:.6}"));
                        rec.push(format!("{:.1}", l.hertz_pressure * 1e-6));
                    }
                    None => rec.extend(std::iter::repeat_n(String::new(), 5)),
                }
            }
            w.write_record(&rec)?;
        }
    }
    crate::output::write::csv_text(w)
}

/// CSV of a Harris map: one row per (relief, torque).
pub fn harris_csv(name: &str, map: &HarrisMap) -> Result<String, csv::Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "pair",
        "pinion_relief_um",
        "pinion_relief_length_mm",
        "gear_relief_um",
        "gear_relief_length_mm",
        "shape",
        "torque_nm",
        "ste_pp_um",
        "ste_first_harmonic_um",
    ])?;
    for curve in &map.curves {
        let r = &curve.relief;
        for (i, t) in map.torques.iter().enumerate() {
            w.write_record([
                name.to_string(),
                format!("{:.4}", um(r.pinion.amount)),
                format!("{:.4}", r.pinion.length * 1e3),
                format!("{:.4}", um(r.gear.amount)),
                format!("{:.4}", r.gear.length * 1e3),
                r.shape.name().to_string(),
                format!("{t:.3}"),
                format!("{:.6}", um(curve.peak_to_peak[i])),
                format!("{:.6}", um(curve.first_harmonic[i])),
            ])?;
        }
    }
    crate::output::write::csv_text(w)
}

/// The Harris map's plots: STE P-P and first harmonic against torque, one curve per relief
/// amount, the design torque marked; (file name without extension, plot).
pub fn harris_plots(r: &PairSte, torque: f64) -> Vec<(String, LinePlot)> {
    let Some(map) = &r.map else {
        return Vec::new();
    };
    let n = map.curves.len();
    let plot =
        |title: String, y: &str, pick: fn(&crate::sim::harris::HarrisCurve) -> &[f64]| LinePlot {
            title,
            x_label: "pinion torque (N·m)".into(),
            y_label: y.into(),
            series: map
                .curves
                .iter()
                .enumerate()
                .map(|(i, c)| Series {
                    name: format!(
                        "C = {:.2}/{:.2} µm",
                        um(c.relief.pinion.amount),
                        um(c.relief.gear.amount)
                    ),
                    points: map
                        .torques
                        .iter()
                        .zip(pick(c))
                        .map(|(t, v)| (*t, Some(um(*v))))
                        .collect(),
                    color: if c.relief == r.contact.relief {
                        (0, 0, 0)
                    } else {
                        family_colour(i, n)
                    },
                    dashed: false,
                })
                .collect(),
            markers: vec![(torque, format!("design torque {torque:.0} N·m"))],
            shaded: Vec::new(),
            log_y: false,
            arrows: Vec::new(),
        };
    let shape = r.contact.relief.shape.name();
    let lengths = map.curves.last().map_or(String::new(), |c| {
        format!(
            "{:.2}/{:.2} mm",
            c.relief.pinion.length * 1e3,
            c.relief.gear.length * 1e3
        )
    });
    // Which relief the family scales: the reported one (its curve black), or, where none was
    // given, the long relief the map assumes.
    let family = if r.contact.relief.is_none() {
        format!("no relief given: long {shape} relief over {lengths} (pinion/gear) assumed")
    } else {
        format!("{shape} tip relief over {lengths} (pinion/gear); black: reported")
    };
    vec![
        (
            "harris".to_string(),
            plot(
                format!("{}: STE peak to peak, {family}", r.name),
                "STE peak to peak (µm)",
                |c| &c.peak_to_peak,
            ),
        ),
        (
            "harris_h1".to_string(),
            plot(
                format!("{}: STE first mesh harmonic, {family}", r.name),
                "STE 1st harmonic amplitude (µm)",
                |c| &c.first_harmonic,
            ),
        ),
    ]
}
