//! Mesh stiffness reports: the paper's Table 2 beside ours, as a text table, JSON or CSV.

use std::fmt::Write as _;

use serde::Serialize;

use crate::sim::iso6336::{iso6336, Iso6336Stiffness};
use crate::sim::stiffness::StiffnessOptions;
use crate::sim::tvms::{Tvms, TvmsError};
use crate::study::{baseline, Design, PaperRole, PaperTable2};
use crate::units::{
    group_thousands, n_per_m2_to_n_per_mm_um, n_per_m_to_n_per_mm, percent_difference, rad_to_deg,
};

/// The mesh stiffness results of one named pair.
#[derive(Debug, Clone)]
pub struct PairTvms {
    /// Name.
    pub name: String,
    /// The results.
    pub tvms: Tvms,
    /// ISO 6336 values.
    pub iso: Iso6336Stiffness,
    /// Face width, m.
    pub face_width: f64,
    /// The paper's values, if any.
    pub paper: Option<PaperTable2>,
    /// Which of the paper's designs it is, if any.
    pub role: Option<PaperRole>,
}

impl PairTvms {
    /// The model's warnings: the geometry's and the mesh stiffness model's own, and the ISO
    /// cross-check outside its band (the window shows the same).
    pub fn warnings(&self) -> Vec<String> {
        let mut out: Vec<String> = self.tvms.warnings.iter().map(ToString::to_string).collect();
        out.extend(crate::sim::iso6336::band_warning(
            &self.iso,
            self.face_width,
            self.tvms.total_stats.mean,
        ));
        out
    }

    /// Computes the mesh stiffness of `p`.
    pub fn compute(
        p: &Design,
        options: &StiffnessOptions,
        samples_per_cycle: usize,
    ) -> Result<Self, TvmsError> {
        Ok(Self {
            name: p.name.clone(),
            tvms: Tvms::compute(&p.pair, options, samples_per_cycle)?,
            iso: iso6336(&p.pair),
            face_width: p.pair.spec.face_width,
            paper: p.paper,
            role: p.role,
        })
    }
}

/// JSON: the statistics of one pair, stiffness in N/m.
#[derive(Debug, Serialize)]
pub struct PairJson<'a> {
    /// Pair name.
    pub name: &'a str,
    /// ε.
    pub contact_ratio: f64,
    /// Single pair max/min/mean, N/m.
    pub single_pair: StatsJson,
    /// Total max/min/mean/delta (N/m) and variation (ΔK/mean).
    pub total: TotalJson,
    /// ISO 6336-1 method B over the face width, N/m.
    pub iso6336: IsoJson,
    /// Warnings of the geometry checks.
    pub warnings: Vec<String>,
}

/// Max, min, mean, N/m.
#[derive(Debug, Serialize)]
pub struct StatsJson {
    /// Max, N/m.
    pub max: f64,
    /// Min, N/m.
    pub min: f64,
    /// Mean, N/m.
    pub mean: f64,
}

/// Total mesh stiffness statistics.
#[derive(Debug, Serialize)]
pub struct TotalJson {
    /// Max, N/m.
    pub max: f64,
    /// Min, N/m.
    pub min: f64,
    /// Time mean, N/m.
    pub mean: f64,
    /// ΔK = max − min, N/m.
    pub delta: f64,
    /// ΔK / mean.
    pub variation: f64,
}

/// ISO 6336 stiffness over the face width.
#[derive(Debug, Serialize)]
pub struct IsoJson {
    /// c' b, N/m.
    pub c_prime: f64,
    /// c_γα b, N/m.
    pub c_gamma_alpha: f64,
}

/// The JSON report.
#[derive(Debug, Serialize)]
pub struct TvmsJson<'a> {
    /// Root model name.
    pub root_model: &'static str,
    /// u_f convention name.
    pub uf: &'static str,
    /// One entry per pair.
    pub pairs: Vec<PairJson<'a>>,
}

/// Renders the report as JSON.
pub fn tvms_json(results: &[PairTvms], options: &StiffnessOptions) -> String {
    let doc = TvmsJson {
        root_model: options.root_model.name(),
        uf: options.uf.name(),
        pairs: results
            .iter()
            .map(|r| {
                let s = r.tvms.single_stats;
                let t = r.tvms.total_stats;
                PairJson {
                    name: &r.name,
                    contact_ratio: r.tvms.contact_ratio,
                    single_pair: StatsJson {
                        max: s.max,
                        min: s.min,
                        mean: s.mean,
                    },
                    total: TotalJson {
                        max: t.max,
                        min: t.min,
                        mean: t.mean,
                        delta: t.delta(),
                        variation: t.variation(),
                    },
                    iso6336: IsoJson {
                        c_prime: r.iso.single_stiffness(r.face_width),
                        c_gamma_alpha: r.iso.mesh_stiffness(r.face_width),
                    },
                    warnings: r.warnings(),
                }
            })
            .collect(),
    };
    // Serialising plain numbers and strings cannot fail.
    serde_json::to_string_pretty(&doc).unwrap_or_default() + "\n"
}

/// One row of the comparison: label, per-pair (ours, paper) values, and a unit scale.
struct Row {
    label: &'static str,
    ours: Vec<f64>,
    paper: Vec<Option<f64>>,
    decimals: usize,
}

fn rows(results: &[PairTvms]) -> Vec<Row> {
    let k = n_per_m_to_n_per_mm;
    let get = |f: &dyn Fn(&PairTvms) -> f64| results.iter().map(f).collect::<Vec<_>>();
    let pap = |f: &dyn Fn(&PaperTable2) -> f64| {
        results
            .iter()
            .map(|r| r.paper.as_ref().map(f))
            .collect::<Vec<_>>()
    };
    vec![
        Row {
            label: "Contact ratio ε",
            ours: get(&|r| r.tvms.contact_ratio),
            paper: pap(&|p| p.contact_ratio),
            decimals: 4,
        },
        Row {
            label: "Single pair stiffness, max (N/mm)",
            ours: get(&|r| k(r.tvms.single_stats.max)),
            paper: pap(&|p| p.single_max_n_per_mm),
            decimals: 0,
        },
        Row {
            label: "Single pair stiffness, min (N/mm)",
            ours: get(&|r| k(r.tvms.single_stats.min)),
            paper: pap(&|p| p.single_min_n_per_mm),
            decimals: 0,
        },
        Row {
            label: "Single pair stiffness, mean (N/mm)",
            ours: get(&|r| k(r.tvms.single_stats.mean)),
            paper: pap(&|p| p.single_mean_n_per_mm),
            decimals: 0,
        },
        Row {
            label: "Total mesh stiffness, max (N/mm)",
            ours: get(&|r| k(r.tvms.total_stats.max)),
            paper: pap(&|p| p.total_max_n_per_mm),
            decimals: 0,
        },
        Row {
            label: "Total mesh stiffness, min (N/mm)",
            ours: get(&|r| k(r.tvms.total_stats.min)),
            paper: pap(&|p| p.total_min_n_per_mm),
            decimals: 0,
        },
        Row {
            label: "Total mesh stiffness, mean (N/mm)",
            ours: get(&|r| k(r.tvms.total_stats.mean)),
            paper: pap(&|p| p.total_mean_n_per_mm),
            decimals: 0,
        },
        Row {
            label: "Fluctuation ΔK = max − min (N/mm)",
            ours: get(&|r| k(r.tvms.total_stats.delta())),
            paper: pap(&|p| p.delta_n_per_mm),
            decimals: 0,
        },
        Row {
            label: "Variation coefficient ΔK/mean",
            ours: get(&|r| r.tvms.total_stats.variation()),
            paper: pap(&|p| p.variation),
            decimals: 3,
        },
    ]
}

fn fmt_num(v: f64, decimals: usize) -> String {
    if decimals == 0 {
        group_thousands(v.round() as i64)
    } else {
        format!("{v:.decimals$}")
    }
}

fn pct(v: f64) -> String {
    if v.is_finite() {
        format!("{v:+.1}%")
    } else {
        "—".into()
    }
}

/// Renders the comparison with the paper's Table 2 as an aligned text table.
pub fn tvms_table(results: &[PairTvms], options: &StiffnessOptions) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "Mesh stiffness by the potential energy method (root model: {}, u_f: {})",
        options.root_model.name(),
        options.uf.name()
    );
    let _ = writeln!(
        out,
        "ours beside the paper's Table 2; diff = (ours − paper) / paper; stiffness in N/mm\n"
    );
    let label_w = 36;
    let col = 11;
    let mut header = format!("{:<label_w$}", "Metric");
    for r in results {
        let _ = write!(
            header,
            "{:>col$}{:>col$}{:>8}",
            format!("{} ours", short(&r.name)),
            "paper",
            "diff"
        );
    }
    // Every other design against the baseline (the paper's standard design, else the first).
    let base = baseline(results, |r| r.role).map_or(0, |b| {
        results.iter().position(|r| std::ptr::eq(r, b)).unwrap_or(0)
    });
    let others: Vec<usize> = (0..results.len()).filter(|&i| i != base).collect();
    for &i in &others {
        let _ = write!(
            header,
            "   {:>9}{:>9}",
            format!("{}/{}", short(&results[i].name), short(&results[base].name)),
            "paper"
        );
    }
    let _ = writeln!(out, "{header}");
    let _ = writeln!(out, "{}", "-".repeat(header.chars().count()));
    for row in rows(results) {
        let mut line = format!("{:<label_w$}", row.label);
        for (ours, paper) in row.ours.iter().zip(&row.paper) {
            let (p, d) = match paper {
                Some(p) => (
                    fmt_num(*p, row.decimals),
                    pct(percent_difference(*ours, *p)),
                ),
                None => ("—".into(), "—".into()),
            };
            let _ = write!(
                line,
                "{:>col$}{:>col$}{:>8}",
                fmt_num(*ours, row.decimals),
                p,
                d
            );
        }
        for &i in &others {
            let ours_change = pct(percent_difference(row.ours[i], row.ours[base]));
            let paper_change = match (row.paper[base], row.paper[i]) {
                (Some(a), Some(b)) => pct(percent_difference(b, a)),
                _ => "—".into(),
            };
            let _ = write!(line, "   {ours_change:>9}{paper_change:>9}");
        }
        let _ = writeln!(out, "{line}");
    }

    let _ = writeln!(
        out,
        "\nISO 6336-1 method B cross-check (a ±25 % sanity band, not a target)"
    );
    for r in results {
        let c_ga = r.iso.mesh_stiffness(r.face_width);
        let mean = r.tvms.total_stats.mean;
        let _ = writeln!(
            out,
            "  {:<10} c' = {:.3} N/(mm·µm) (c'·b = {} N/mm), c_γα = {:.3} N/(mm·µm) \
             (c_γα·b = {} N/mm); PEM mean vs c_γα·b: {}",
            r.name,
            n_per_m2_to_n_per_mm_um(r.iso.c_prime),
            fmt_num(n_per_m_to_n_per_mm(r.iso.single_stiffness(r.face_width)), 0),
            n_per_m2_to_n_per_mm_um(r.iso.c_gamma_alpha),
            fmt_num(n_per_m_to_n_per_mm(c_ga), 0),
            pct(percent_difference(mean, c_ga)),
        );
    }
    let mut notes = Vec::new();
    for r in results {
        let p = r.tvms.regions.iter().map(|g| g.pairs).max().unwrap_or(0);
        notes.push(format!(
            "  {:<10} up to {p} pairs in contact; mesh cycle {:.4}° of pinion rotation",
            r.name,
            rad_to_deg(r.tvms.cycle_angle())
        ));
        for w in r.warnings() {
            notes.push(format!("  {:<10} warning: {w}", r.name));
        }
    }
    let _ = writeln!(out, "\n{}", notes.join("\n"));
    if results.iter().any(|r| r.paper.is_some()) {
        let _ = writeln!(
            out,
            "\nThe paper's Table 2 is not self-consistent (its total means exceed ε × its single \
             means),\nso no consistent model matches it; compare directions, not digits."
        );
    }
    out
}

fn short(name: &str) -> String {
    name.chars().take(9).collect()
}

/// Renders the curves over one mesh cycle as CSV: pair, pinion angle (°), the stiffness of each
/// pair in contact (the pair that entered contact most recently
/// first, empty when not in contact), the total, the number of
/// pairs. Region boundaries appear twice, once as each one-sided limit of the jump.
pub fn tvms_csv(results: &[PairTvms]) -> Result<String, csv::Error> {
    let max_pairs = results
        .iter()
        .flat_map(|r| r.tvms.regions.iter().map(|g| g.pairs))
        .max()
        .unwrap_or(1);
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header = vec!["pair".to_string(), "pinion_angle_deg".to_string()];
    for j in 0..max_pairs {
        header.push(format!("k_pair{}_n_per_m", j + 1));
    }
    header.push("k_total_n_per_m".into());
    header.push("pairs_in_contact".into());
    w.write_record(&header)?;
    for r in results {
        let rb = r.tvms.pinion_base_radius;
        for region in &r.tvms.regions {
            for i in 0..region.len() {
                let mut rec = vec![
                    r.name.clone(),
                    format!("{:.6}", rad_to_deg(region.sigma(i) / rb)),
                ];
                for j in 0..max_pairs {
                    rec.push(
                        region
                            .pair_stiffness
                            .get(j)
                            .map_or(String::new(), |c| format!("{:.1}", c[i])),
                    );
                }
                rec.push(format!("{:.1}", region.total[i]));
                rec.push(region.pairs.to_string());
                w.write_record(&rec)?;
            }
        }
    }
    crate::output::write::csv_text(w)
}
