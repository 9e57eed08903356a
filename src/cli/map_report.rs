//! `hcr-explorer map`: a design map computed whole or in shards, its CSV (one row per cell,
//! units in the header), heat maps per metric and a summary that names the best feasible cell
//! of each metric (docs/maps.md).
//!
//! The CSV is the single source of every other output: the heat maps and the summary are
//! drawn from its text, whether the cells were just computed or merged from shard files, so a
//! merged map gives the same files as one run, byte for byte.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Mutex;

use anyhow::Context;
use serde::{Deserialize, Serialize};

use super::args::{MapArgs, ReportFormat};
use super::check_option;
use crate::output::heatmap::{render_heatmap_png, HeatMap};
use crate::output::write::{csv_text, write_atomic};
use crate::sim::gearbox::speed_grid;
use crate::study::fields;
use crate::study::map::{
    best_of, metrics, shard_cells, study_points, Axis, CellResult, CellStatus, Map, MapSpec, Metric,
};
use crate::study::{PaperRole, Study, DEFAULT_STUDY_TOML};

/// Everything that decides a map's numbers, as the shard files and map.json record it: two
/// shards merge only when their definitions are equal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MapDefinition {
    /// The program that computed it.
    pub program: String,
    /// Horizontal axis, `FIELD=FROM:TO:COUNT`.
    pub x: String,
    /// Vertical axis.
    pub y: String,
    /// The base design.
    pub base: String,
    /// Speeds of the dynamics `FROM:TO:STEP` (rpm); none for a static map.
    pub speeds: Option<String>,
    /// Smallest tip thickness of a feasible cell, × m.
    pub min_tip: f64,
    /// Grid refinement of the steady states.
    pub refinement: usize,
    /// The study file's name (without its folder).
    pub study_file: String,
    /// The study file's text.
    pub study_text: String,
    /// The command line's overrides of the study.
    pub options: String,
    /// The study's designs at their values of the two variables (marked on the maps).
    pub designs: Vec<(String, f64, f64)>,
}

/// A shard file's companion: the definition and which shard it is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct ShardManifest {
    definition: MapDefinition,
    shard: [usize; 2],
}

/// The map command.
pub fn map_cmd(args: &MapArgs) -> anyhow::Result<ExitCode> {
    if let Some(dir) = &args.merge {
        return merge(dir, args);
    }
    let mut study = args.study.load()?;
    if let Some(r) = args.refinement {
        let r = check_option("--refinement", fields::REFINEMENT, r)?;
        anyhow::ensure!(
            r.fract() == 0.0,
            "--refinement = {r} must be a whole number from 1 to 256"
        );
        study.run_settings.refinement = r as usize;
    }
    let (x, y) = match (&args.x, &args.y) {
        (Some(x), Some(y)) => (Axis::parse("--x", x)?, Axis::parse("--y", y)?),
        _ => anyhow::bail!("a map needs --x and --y (or --merge DIR)"),
    };
    let speeds_text = if args.static_only {
        None
    } else {
        Some(match &args.speeds {
            Some(s) => s.trim().to_string(),
            None => format!(
                "{}:{}:{}",
                study.sweep.speed_min_rpm, study.sweep.speed_max_rpm, study.sweep.speed_step_rpm
            ),
        })
    };
    let speeds = match &speeds_text {
        Some(t) => parse_speeds(t)?,
        None => Vec::new(),
    };
    let base = match &args.pair {
        Some(p) => p.clone(),
        None => study
            .by_role(PaperRole::Hcr)
            .or_else(|| study.designs.first())
            .map(|d| d.name.clone())
            .unwrap_or_default(),
    };
    let spec = MapSpec {
        x,
        y,
        base,
        speeds,
        min_tip: args.min_tip,
    };
    let map = Map::new(&study, spec)?;
    if !map.spec().is_static()
        && study.run_settings.method == crate::sim::gearbox::SteadyMethod::Newmark
    {
        note!(
            "note: --method newmark integrates the full model at every speed of every cell (tens \
             of seconds each, against milliseconds for the periodic solver, the default): a map \
             of {} cells × {} speeds takes hours",
            map.spec().cells(),
            map.spec().speeds.len()
        );
    }
    let definition = definition(args, &study, &map, speeds_text)?;
    std::fs::create_dir_all(&args.out_dir)
        .with_context(|| format!("cannot create {}", args.out_dir.display()))?;
    // One map at a time in a folder (shards share theirs: each holds its own file).
    let _claim = match &args.shard {
        Some(_) => None,
        None => Some(crate::output::write::claim_dir(&args.out_dir)?),
    };
    match &args.shard {
        Some(s) => {
            let (k, n) = parse_shard(s)?;
            run_shard(&map, &definition, k, n, &args.out_dir)
        }
        None => {
            let cells: Vec<usize> = (0..map.spec().cells()).collect();
            let results = compute(&map, &cells, &|_| {}, &|| false);
            let mut text = csv_header(map.spec())?;
            for r in &results {
                text.push_str(&csv_line(map.spec(), r)?);
            }
            write_outputs(&definition, &text, args)
        }
    }
}

/// `FROM:TO:STEP` of `--speeds`, each checked.
fn parse_speeds(text: &str) -> anyhow::Result<Vec<f64>> {
    let parts: Vec<&str> = text.split(':').map(str::trim).collect();
    let [a, b, c] = parts[..] else {
        anyhow::bail!("--speeds = \"{text}\": expected FROM:TO:STEP in rpm, e.g. 1000:15000:100");
    };
    let num = |s: &str| {
        s.parse::<f64>().map_err(|_| {
            anyhow::anyhow!("--speeds = \"{text}\": \"{s}\" is not a number (FROM:TO:STEP, rpm)")
        })
    };
    let from = check_option("--speeds FROM", fields::SPEED, num(a)?)?;
    let to = check_option("--speeds TO", fields::SPEED, num(b)?)?;
    let step = check_option("--speeds STEP", fields::SPEED_STEP, num(c)?)?;
    anyhow::ensure!(
        to >= from,
        "--speeds = \"{text}\": TO {to} rpm is below FROM {from} rpm"
    );
    Ok(speed_grid(from, to, step))
}

/// `K/N` of `--shard`.
fn parse_shard(text: &str) -> anyhow::Result<(usize, usize)> {
    let bad = || {
        anyhow::anyhow!(
            "--shard = \"{text}\": expected K/N with 1 ≤ K ≤ N ≤ 100000, e.g. 3/16 (shard 3 of 16)"
        )
    };
    let (k, n) = text.split_once('/').ok_or_else(bad)?;
    let k: usize = k.trim().parse().map_err(|_| bad())?;
    let n: usize = n.trim().parse().map_err(|_| bad())?;
    if !(1..=n).contains(&k) || n > 100_000 {
        return Err(bad());
    }
    Ok((k, n))
}

fn definition(
    args: &MapArgs,
    study: &Study,
    map: &Map<'_>,
    speeds: Option<String>,
) -> anyhow::Result<MapDefinition> {
    let (study_file, study_text) = match &args.study.config {
        // The name alone: shards run on machines that mount the study at other paths merge.
        Some(p) => (
            p.file_name()
                .map_or_else(|| p.display().to_string(), |n| n.to_string_lossy().into()),
            std::fs::read_to_string(p).with_context(|| format!("cannot read {}", p.display()))?,
        ),
        None => (
            crate::study::DEFAULT_STUDY_NAME.to_string(),
            DEFAULT_STUDY_TOML.to_string(),
        ),
    };
    let s = &args.study;
    Ok(MapDefinition {
        program: format!("hcr-explorer {}", env!("CARGO_PKG_VERSION")),
        x: map.spec().x.text(),
        y: map.spec().y.text(),
        base: map.base().name.clone(),
        speeds,
        min_tip: map.spec().min_tip,
        refinement: study.run_settings.refinement,
        study_file,
        study_text,
        options: format!(
            "root_model {:?}, uf {:?}, method {:?}, contact {:?}, relief {:?}",
            s.root_model, s.uf, s.method, s.contact, s.relief
        ),
        designs: study_points(study, map.spec()),
    })
}

/// Computes `cells` with progress on standard error; `each` sees every cell as it lands.
fn compute(
    map: &Map<'_>,
    cells: &[usize],
    each: &(dyn Fn(&CellResult) + Sync),
    stop: &(dyn Fn() -> bool + Sync),
) -> Vec<CellResult> {
    let total = cells.len();
    let (bar, lines) = super::progress("map", "cells", total);
    let done = std::sync::atomic::AtomicUsize::new(0);
    let started = std::time::Instant::now();
    let observe = |r: &CellResult| {
        each(r);
        let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        bar.set_position(n as u64);
        lines.report(n, total);
    };
    let results = map.run_until(cells, &observe, stop);
    bar.finish_and_clear();
    note!(
        "computed {total} cells{} in {:.1} s",
        if map.spec().is_static() {
            String::new()
        } else {
            format!(" × {} speeds", map.spec().speeds.len())
        },
        started.elapsed().as_secs_f64()
    );
    results
}

/// The CSV columns of a map's cells, units in the names.
fn columns(spec: &MapSpec) -> Vec<String> {
    let mut c: Vec<String> = vec!["cell".into(), "ix".into(), "iy".into()];
    c.push(spec.x.variable.name().into());
    c.push(spec.y.variable.name().into());
    c.extend(
        [
            "status",
            "checks",
            "warnings",
            "contact_ratio",
            "tip_thickness_pinion_mm",
            "tip_thickness_gear_mm",
            "tip_thickness_per_module",
            "mean_stiffness_n_per_um",
            "stiffness_variation",
            "ste_pp_um",
        ]
        .map(String::from),
    );
    if !spec.is_static() {
        c.extend(
            [
                "dmf_rms_max_n",
                "dmf_rms_mean_n",
                "worst_speed_rpm",
                "unstable_share",
                "separating_share",
                "accel_rms_max_m_s2",
                "failed_speeds",
            ]
            .map(String::from),
        );
    }
    c.push("reason".into());
    c
}

fn csv_header(spec: &MapSpec) -> anyhow::Result<String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(columns(spec))?;
    Ok(csv_text(w)?)
}

/// `v` with `decimals` decimals; empty where not a number.
fn num(v: f64, decimals: usize) -> String {
    if v.is_finite() {
        format!("{v:.decimals$}")
    } else {
        String::new()
    }
}

/// One cell as a CSV line (with its newline).
fn csv_line(spec: &MapSpec, r: &CellResult) -> anyhow::Result<String> {
    let (ix, iy) = spec.position(r.index);
    let mut rec = vec![
        r.index.to_string(),
        ix.to_string(),
        iy.to_string(),
        format!("{}", r.x),
        format!("{}", r.y),
        r.status.key().to_string(),
        r.checks.join(" "),
        r.warnings.join(" "),
        num(r.contact_ratio, 5),
        num(r.tip_thickness_mm[0], 4),
        num(r.tip_thickness_mm[1], 4),
        num(r.tip_per_module[0].min(r.tip_per_module[1]), 4),
        num(r.mean_stiffness * 1e-6, 3),
        num(r.stiffness_variation, 5),
        num(r.ste_pp * 1e6, 4),
    ];
    if !spec.is_static() {
        match &r.dynamics {
            Some(d) => rec.extend([
                num(d.dmf_rms_max, 2),
                num(d.dmf_rms_mean, 2),
                num(d.worst_speed_rpm, 1),
                num(d.unstable_share, 4),
                num(d.separating_share, 4),
                num(d.accel_rms_max, 4),
                d.failed_speeds.to_string(),
            ]),
            None => rec.extend(std::iter::repeat_n(String::new(), 7)),
        }
    }
    rec.push(r.reason.clone());
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(&rec)?;
    Ok(csv_text(w)?)
}

/// A map's CSV read back: the header and the rows by cell number.
struct Table {
    header: Vec<String>,
    rows: BTreeMap<usize, Vec<String>>,
}

impl Table {
    /// Parses CSV text; a last line without its newline (a run cut off while writing it) and
    /// rows of the wrong width are left out.
    fn parse(text: &str) -> anyhow::Result<Self> {
        let whole = match text.rfind('\n') {
            Some(i) => &text[..=i],
            None => "",
        };
        let mut r = csv::ReaderBuilder::new()
            .flexible(true)
            .from_reader(whole.as_bytes());
        let header: Vec<String> = r.headers()?.iter().map(String::from).collect();
        let mut rows = BTreeMap::new();
        for rec in r.records() {
            let Ok(rec) = rec else { continue };
            if rec.len() != header.len() {
                continue;
            }
            let Ok(cell) = rec[0].parse::<usize>() else {
                continue;
            };
            rows.insert(cell, rec.iter().map(String::from).collect());
        }
        Ok(Self { header, rows })
    }

    /// The CSV text: the header, then the rows in cell order.
    fn text(&self) -> anyhow::Result<String> {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record(&self.header)?;
        for row in self.rows.values() {
            w.write_record(row)?;
        }
        Ok(csv_text(w)?)
    }

    fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    /// The values of column `name` by cell (NaN where empty or missing).
    fn values(&self, name: &str, cells: usize) -> Vec<f64> {
        let mut v = vec![f64::NAN; cells];
        if let Some(c) = self.column(name) {
            for (&i, row) in &self.rows {
                if i < cells {
                    v[i] = row[c].parse().unwrap_or(f64::NAN);
                }
            }
        }
        v
    }

    /// The status of each cell (`None` where the row is missing).
    fn statuses(&self, cells: usize) -> Vec<Option<CellStatus>> {
        let mut v = vec![None; cells];
        if let Some(c) = self.column("status") {
            for (&i, row) in &self.rows {
                if i < cells {
                    v[i] = CellStatus::from_key(&row[c]);
                }
            }
        }
        v
    }
}

fn shard_name(k: usize, n: usize) -> String {
    format!("map_shard_{k}_of_{n}")
}

/// Computes shard `k` of `n` into its file, skipping the cells already there.
fn run_shard(
    map: &Map<'_>,
    definition: &MapDefinition,
    k: usize,
    n: usize,
    dir: &Path,
) -> anyhow::Result<ExitCode> {
    let csv_path = dir.join(format!("{}.csv", shard_name(k, n)));
    let manifest_path = dir.join(format!("{}.json", shard_name(k, n)));
    let manifest = ShardManifest {
        definition: definition.clone(),
        shard: [k, n],
    };
    let header = csv_header(map.spec())?;
    let manifest_text = serde_json::to_string_pretty(&manifest)?;
    if !csv_path.exists() {
        write_atomic(&manifest_path, manifest_text.as_bytes())?;
        write_atomic(&csv_path, header.as_bytes())?;
    }
    // The shard file is held for the whole run: a second process of the same shard (the same
    // task submitted twice) is refused instead of writing into it too.
    let mut file = std::fs::OpenOptions::new()
        .read(true)
        .append(true)
        .open(&csv_path)
        .with_context(|| format!("cannot open {}", csv_path.display()))?;
    crate::output::write::lock_file(&file, &csv_path)?;
    // Compared as written: the same map writes the same text (a number read back from JSON
    // may differ in its last bit from the one computed).
    let old = std::fs::read_to_string(&manifest_path).map_err(|_| {
        anyhow::anyhow!(
            "{} exists without its {} (remove it, or use another --out-dir)",
            csv_path.display(),
            manifest_path.display()
        )
    })?;
    anyhow::ensure!(
        old == manifest_text,
        "{} holds shard {k}/{n} of a different map (other axes, speeds, study or options); \
         remove it or use another --out-dir",
        csv_path.display()
    );
    let mut text = String::new();
    std::io::Read::read_to_string(&mut file, &mut text)
        .with_context(|| format!("cannot read {}", csv_path.display()))?;
    let table = Table::parse(&text)?;
    anyhow::ensure!(
        text.starts_with(&header),
        "{} has other columns than this map's; remove it or use another --out-dir",
        csv_path.display()
    );
    // A line a stopped run left half written is cut off (the file is this shard's own).
    let whole = text.rfind('\n').map_or(0, |i| i + 1);
    if whole < text.len() {
        file.set_len(whole as u64)
            .with_context(|| format!("cannot write {}", csv_path.display()))?;
    }
    let kept = table;
    let todo: Vec<usize> = shard_cells(map.spec().cells(), k, n)
        .into_iter()
        .filter(|c| !kept.rows.contains_key(c))
        .collect();
    let already = shard_cells(map.spec().cells(), k, n).len() - todo.len();
    if already > 0 {
        note!(
            "shard {k}/{n}: {already} cells already in {}, {} to compute",
            csv_path.display(),
            todo.len()
        );
    }
    let file = Mutex::new(file);
    let failed: Mutex<Option<anyhow::Error>> = Mutex::new(None);
    let spec = map.spec().clone();
    let stop = || failed.lock().map_or(true, |f| f.is_some());
    compute(
        map,
        &todo,
        &|r| {
            // Each cell's line in one write, flushed: a node that fails loses only the cells it
            // was computing. After a failed write (a full disk) no new cell starts.
            if stop() {
                return;
            }
            let line = csv_line(&spec, r);
            let written = line.and_then(|l| {
                let mut f = file
                    .lock()
                    .map_err(|_| anyhow::anyhow!("the shard file's lock was poisoned"))?;
                f.write_all(l.as_bytes())?;
                f.flush()?;
                Ok(())
            });
            if let Err(e) = written {
                if let Ok(mut slot) = failed.lock() {
                    slot.get_or_insert(e);
                }
            }
        },
        &stop,
    );
    if let Some(e) = failed.into_inner().ok().flatten() {
        return Err(e.context(format!("cannot write {}", csv_path.display())));
    }
    note!(
        "wrote {} ({} cells); merge the shards with: hcr-explorer map --merge {} --out-dir DIR",
        csv_path.display(),
        todo.len() + already,
        dir.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// Merges the shard files of `dir` into one map.
fn merge(dir: &Path, args: &MapArgs) -> anyhow::Result<ExitCode> {
    let entries =
        std::fs::read_dir(dir).with_context(|| format!("cannot read {}", dir.display()))?;
    let mut shards: BTreeMap<usize, (usize, PathBuf)> = BTreeMap::new();
    for e in entries {
        let path = e?.path();
        let Some(name) = path.file_name().and_then(|n| n.to_str()) else {
            continue;
        };
        let Some(rest) = name
            .strip_prefix("map_shard_")
            .and_then(|r| r.strip_suffix(".json"))
        else {
            continue;
        };
        let Some((k, n)) = rest.split_once("_of_") else {
            continue;
        };
        if let (Ok(k), Ok(n)) = (k.parse::<usize>(), n.parse::<usize>()) {
            if let Some((other, _)) = shards.values().next() {
                anyhow::ensure!(
                    *other == n,
                    "{} holds shards of {other} and of {n}: merge one split at a time",
                    dir.display()
                );
            }
            shards.insert(k, (n, path));
        }
    }
    let Some(&(n, _)) = shards.values().next() else {
        anyhow::bail!("{} holds no map_shard_K_of_N files", dir.display());
    };
    let missing: Vec<String> = (1..=n)
        .filter(|k| !shards.contains_key(k))
        .map(|k| k.to_string())
        .collect();
    anyhow::ensure!(
        missing.is_empty(),
        "{}: shards {} of {n} are missing",
        dir.display(),
        missing.join(", ")
    );
    let mut definition: Option<MapDefinition> = None;
    let mut table: Option<Table> = None;
    for (k, (_, manifest_path)) in &shards {
        let m: ShardManifest = serde_json::from_str(
            &std::fs::read_to_string(manifest_path)
                .with_context(|| format!("cannot read {}", manifest_path.display()))?,
        )
        .with_context(|| format!("{} is not a shard manifest", manifest_path.display()))?;
        anyhow::ensure!(
            m.shard == [*k, n] && (1..=n).contains(k),
            "{} says it is shard {}/{}, not {k}/{n} as its name",
            manifest_path.display(),
            m.shard[0],
            m.shard[1]
        );
        match &definition {
            None => definition = Some(m.definition.clone()),
            Some(d) => anyhow::ensure!(
                *d == m.definition,
                "shard {k}/{n} belongs to a different map than shard 1 (other axes, speeds, \
                 study or options)"
            ),
        }
        let csv_path = manifest_path.with_extension("csv");
        let t = Table::parse(
            &std::fs::read_to_string(&csv_path)
                .with_context(|| format!("cannot read {}", csv_path.display()))?,
        )?;
        match &mut table {
            None => table = Some(t),
            Some(all) => {
                anyhow::ensure!(
                    all.header == t.header,
                    "{} has other columns than shard 1",
                    csv_path.display()
                );
                all.rows.extend(t.rows);
            }
        }
    }
    let (Some(definition), Some(table)) = (definition, table) else {
        anyhow::bail!("{} holds no shard", dir.display());
    };
    let (x, y) = axes(&definition)?;
    let cells = x.count * y.count;
    let have = table.rows.keys().filter(|&&c| c < cells).count();
    anyhow::ensure!(
        have == cells,
        "{}: {} of {cells} cells are missing (a shard not finished? rerun it: it computes only \
         the missing cells)",
        dir.display(),
        cells - have
    );
    let _claim = crate::output::write::claim_dir(&args.out_dir)?;
    write_outputs(&definition, &table.text()?, args)
}

fn axes(d: &MapDefinition) -> anyhow::Result<(Axis, Axis)> {
    Ok((Axis::parse("--x", &d.x)?, Axis::parse("--y", &d.y)?))
}

/// The best feasible cell of one metric, as map.json gives it.
#[derive(Debug, Serialize)]
struct BestJson {
    metric: &'static str,
    what: &'static str,
    unit: &'static str,
    larger_is_better: bool,
    value: f64,
    cell: usize,
    x: f64,
    y: f64,
}

/// map.json: the definition, the counts, the best cells and the files.
#[derive(Debug, Serialize)]
struct SummaryJson<'a> {
    definition: &'a MapDefinition,
    cells: usize,
    status: BTreeMap<&'static str, usize>,
    failing_checks: BTreeMap<String, usize>,
    best: Vec<BestJson>,
    files: Vec<String>,
}

/// Writes map.csv, the heat maps and map.json (last: a folder with map.json holds a whole
/// map) from the CSV text, and prints the summary.
fn write_outputs(
    definition: &MapDefinition,
    csv: &str,
    args: &MapArgs,
) -> anyhow::Result<ExitCode> {
    let table = Table::parse(csv)?;
    let (x, y) = axes(definition)?;
    let cells = x.count * y.count;
    let dynamic = definition.speeds.is_some();
    let dir = &args.out_dir;
    let mut files = vec!["map.csv".to_string()];
    write_atomic(&dir.join("map.csv"), csv.as_bytes())?;
    let statuses = table.statuses(cells);
    let xs = table.values(x.variable.name(), cells);
    let ys = table.values(y.variable.name(), cells);
    let best: Vec<BestJson> = metrics(dynamic)
        .filter_map(|m| {
            let values = table.values(m.key, cells);
            let ok = statuses.iter().map(|s| *s == Some(CellStatus::Ok));
            let i = best_of(
                ok.zip(&values).enumerate().map(|(i, (ok, v))| (i, ok, *v)),
                m.larger_is_better,
            )?;
            Some(BestJson {
                metric: m.key,
                what: m.what,
                unit: m.unit,
                larger_is_better: m.larger_is_better,
                value: values[i],
                cell: i,
                x: xs[i],
                y: ys[i],
            })
        })
        .collect();
    if !args.no_plots {
        for m in metrics(dynamic) {
            let file = format!("map_{}.png", m.key);
            let map = heat_map(definition, &table, &statuses, (&x, &y), m, &best);
            let png = render_heatmap_png(&map, 1100, 820)?;
            write_atomic(&dir.join(&file), &png)?;
            files.push(file);
        }
    }
    let mut status = BTreeMap::new();
    for s in statuses.iter().flatten() {
        *status.entry(s.key()).or_insert(0) += 1;
    }
    let mut failing_checks = BTreeMap::new();
    if let Some(c) = table.column("checks") {
        for row in table.rows.values() {
            for check in row[c].split_whitespace() {
                *failing_checks.entry(check.to_string()).or_insert(0) += 1;
            }
        }
    }
    files.push("map.json".into());
    let summary = SummaryJson {
        definition,
        cells,
        status,
        failing_checks,
        best,
        files,
    };
    let json = serde_json::to_string_pretty(&summary)? + "\n";
    write_atomic(&dir.join("map.json"), json.as_bytes())?;
    let text = match args.format {
        ReportFormat::Json => json,
        ReportFormat::Table => summary_table(&summary, &x, &y),
    };
    super::emit(&text, None)?;
    note!(
        "wrote {} files to {}: {}",
        summary.files.len(),
        dir.display(),
        summary.files.join(", ")
    );
    Ok(ExitCode::SUCCESS)
}

fn heat_map(
    definition: &MapDefinition,
    table: &Table,
    statuses: &[Option<CellStatus>],
    (x, y): (&Axis, &Axis),
    m: &Metric,
    best: &[BestJson],
) -> HeatMap {
    let cells = x.count * y.count;
    let best = best.iter().find(|b| b.metric == m.key).map(|b| (b.x, b.y));
    let direction = if m.larger_is_better {
        "larger is better"
    } else {
        "smaller is better"
    };
    HeatMap {
        title: format!(
            "{}{}: {} ({direction})",
            definition.base,
            match &definition.speeds {
                Some(s) => format!(", speeds {s} rpm"),
                None => String::new(),
            },
            m.what
        ),
        subtitle: "pale: a geometry check fails; grey: not computed; black line: feasibility \
                   boundary; white lines: contours; ⊗ best feasible cell; red rings: the study's designs"
            .into(),
        x_label: x.variable.label(),
        y_label: y.variable.label(),
        value_label: if m.unit.is_empty() {
            m.key.to_string()
        } else {
            format!("{} ({})", m.key, m.unit)
        },
        xs: x.values(),
        ys: y.values(),
        values: table.values(m.key, cells),
        feasible: statuses
            .iter()
            .map(|s| s.is_some_and(CellStatus::is_feasible))
            .collect(),
        markers: definition.designs.clone(),
        best,
    }
}

fn summary_table(s: &SummaryJson<'_>, x: &Axis, y: &Axis) -> String {
    let d = s.definition;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "Design map about {}: {} from {} to {} ({} values) × {} from {} to {} ({} values), {} cells{}",
        d.base,
        x.variable.name(),
        x.from,
        x.to,
        x.count,
        y.variable.name(),
        y.from,
        y.to,
        y.count,
        s.cells,
        match &d.speeds {
            Some(sp) => format!("; dynamics at speeds {sp} rpm"),
            None => "; static (geometry and stiffness)".into(),
        }
    );
    let counts: Vec<String> = s.status.iter().map(|(k, v)| format!("{v} {k}")).collect();
    let _ = writeln!(out, "cells: {}", counts.join(", "));
    if !s.failing_checks.is_empty() {
        let checks: Vec<String> = s
            .failing_checks
            .iter()
            .map(|(k, v)| format!("{k} {v}"))
            .collect();
        let _ = writeln!(out, "failing checks (cells): {}", checks.join(", "));
    }
    let _ = writeln!(out, "\nbest feasible cell of each metric:");
    let _ = writeln!(
        out,
        "  {:<44} {:>14}  {:>22} {:>22}  cell",
        "metric",
        "value",
        x.variable.name(),
        y.variable.name()
    );
    for b in &s.best {
        let unit = if b.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", b.unit)
        };
        let _ = writeln!(
            out,
            "  {:<44} {:>14}  {:>22} {:>22}  {}",
            format!(
                "{} ({})",
                b.what,
                if b.larger_is_better { "max" } else { "min" }
            ),
            format!("{}{unit}", crate::units::significant(b.value, 5)),
            crate::units::significant(b.x, 6),
            crate::units::significant(b.y, 6),
            b.cell
        );
    }
    if s.best.is_empty() {
        let _ = writeln!(out, "  (no feasible cell)");
    }
    if !d.designs.is_empty() {
        let marks: Vec<String> = d
            .designs
            .iter()
            .map(|(n, a, b)| {
                format!(
                    "{n} ({}, {})",
                    crate::units::significant(*a, 6),
                    crate::units::significant(*b, 6)
                )
            })
            .collect();
        let _ = writeln!(
            out,
            "\nthe study's designs on the map: {}",
            marks.join(", ")
        );
    }
    out
}
