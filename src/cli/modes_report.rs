//! The modes report: natural frequencies at the mean mesh stiffness, their energy labels and the
//! predicted critical speeds, as a table or JSON.

use std::fmt::Write as _;

use serde::Serialize;

use crate::sim::gearbox::{CriticalSpeed, PreparedDesign};
use crate::study::designs::{critical_speeds, CRITICAL_MESH_SHARE, CRITICAL_RANGE_RPM};
use crate::units::n_per_m_to_n_per_mm;

pub(crate) fn pct(x: f64) -> String {
    format!("{:>3.0}%", 100.0 * x)
}

/// The modes table of one design, up to `max_freq_hz`.
pub fn modes_table(d: &PreparedDesign, max_freq_hz: f64) -> String {
    let mut out = String::new();
    let m = &d.model.mesh;
    let _ = writeln!(
        out,
        "{}: natural frequencies at the mean mesh stiffness k̄ = {:.0} N/mm (mesh damping c_m = {:.0} N·s/m, gyroscopic terms off)",
        d.name,
        n_per_m_to_n_per_mm(m.mean_stiffness),
        m.damping
    );
    let _ = writeln!(
        out,
        "{} DOF; {} rigid-body mode(s) (the drivetrain's free rotation), not listed.\n",
        d.model.len(),
        d.modes.rigid.len()
    );
    let _ = writeln!(
        out,
        "{:>4} {:>10} {:>7}   {:>9} {:>9} {:>9} {:>7} {:>7}   description",
        "mode", "f (Hz)", "ζ", "lateral", "axial", "torsion", "housing", "mesh"
    );
    let _ = writeln!(
        out,
        "{:>4} {:>10} {:>7}   {:>9} {:>9} {:>9} {:>7} {:>7}",
        "", "", "", "in / out", "in / out", "in / out", "KE", "strain"
    );
    for (i, mode) in d.modes.elastic.iter().enumerate() {
        if mode.frequency_hz > max_freq_hz {
            break;
        }
        let l = &mode.label;
        let _ = writeln!(
            out,
            "{:>4} {:>10.1} {:>7.4}   {}/{} {}/{} {}/{} {:>7} {:>7}   {}",
            i + 1,
            mode.frequency_hz,
            mode.damping_ratio,
            pct(l.lateral[0]),
            pct(l.lateral[1]),
            pct(l.axial[0]),
            pct(l.axial[1]),
            pct(l.torsional[0]),
            pct(l.torsional[1]),
            pct(l.housing),
            pct(l.mesh_strain),
            l.describe()
        );
    }
    let crit = critical_speeds(d);
    let _ = writeln!(
        out,
        "\nPredicted critical speeds in {:.0}–{:.0} rpm: mesh harmonic h at h·z₁·n/60 = f of a mode with ≥ {:.0} % of its strain energy in the mesh",
        CRITICAL_RANGE_RPM.0,
        CRITICAL_RANGE_RPM.1,
        100.0 * CRITICAL_MESH_SHARE
    );
    let _ = writeln!(
        out,
        "{:>12} {:>9} {:>5} {:>10} {:>12}",
        "speed (rpm)", "harmonic", "mode", "f (Hz)", "mesh strain"
    );
    for c in &crit {
        let _ = writeln!(
            out,
            "{:>12.0} {:>9} {:>5} {:>10.1} {:>12}",
            c.speed_rpm,
            c.harmonic,
            c.mode,
            c.frequency_hz,
            pct(c.mesh_strain)
        );
    }
    out
}

/// JSON of the modes of several designs.
pub fn modes_json(designs: &[PreparedDesign], max_freq_hz: f64) -> String {
    #[derive(Serialize)]
    struct ModeJson<'a> {
        frequency_hz: f64,
        damping_ratio: f64,
        label: &'a crate::sim::gearbox::modes::ModeLabel,
        description: String,
    }
    #[derive(Serialize)]
    struct DesignJson<'a> {
        name: &'a str,
        dofs: usize,
        rigid_body_modes: usize,
        mean_mesh_stiffness_n_per_m: f64,
        mesh_damping_ns_per_m: f64,
        modes: Vec<ModeJson<'a>>,
        critical_speeds: Vec<CriticalSpeed>,
    }
    let doc: Vec<DesignJson<'_>> = designs
        .iter()
        .map(|d| DesignJson {
            name: &d.name,
            dofs: d.model.len(),
            rigid_body_modes: d.modes.rigid.len(),
            mean_mesh_stiffness_n_per_m: d.model.mesh.mean_stiffness,
            mesh_damping_ns_per_m: d.model.mesh.damping,
            modes: d
                .modes
                .elastic
                .iter()
                .take_while(|m| m.frequency_hz <= max_freq_hz)
                .map(|m| ModeJson {
                    frequency_hz: m.frequency_hz,
                    damping_ratio: m.damping_ratio,
                    label: &m.label,
                    description: m.label.describe(),
                })
                .collect(),
            critical_speeds: critical_speeds(d),
        })
        .collect();
    serde_json::to_string_pretty(&doc).unwrap_or_default() + "\n"
}
