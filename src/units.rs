//! Unit conversions at the edges of the program.
//!
//! Everything inside [`crate::sim`] is SI (m, kg, s, N, rad, Pa). Files, the command line and the
//! GUI speak engineering units (mm, degrees, GPa, rpm, N/mm, N/(mm·µm)); this module is the only
//! place that converts between the two.

use std::f64::consts::PI;

/// Millimetres to metres.
pub fn mm_to_m(mm: f64) -> f64 {
    mm * 1e-3
}

/// Metres to millimetres.
pub fn m_to_mm(m: f64) -> f64 {
    m * 1e3
}

/// Degrees to radians.
pub fn deg_to_rad(deg: f64) -> f64 {
    deg * PI / 180.0
}

/// Radians to degrees.
pub fn rad_to_deg(rad: f64) -> f64 {
    rad * 180.0 / PI
}

/// Gigapascals to pascals.
pub fn gpa_to_pa(gpa: f64) -> f64 {
    gpa * 1e9
}

/// Pascals to gigapascals.
pub fn pa_to_gpa(pa: f64) -> f64 {
    pa * 1e-9
}

/// Stiffness N/m to N/mm (the unit of the paper's Table 2).
pub fn n_per_m_to_n_per_mm(k: f64) -> f64 {
    k * 1e-3
}

/// Stiffness N/mm to N/m.
pub fn n_per_mm_to_n_per_m(k: f64) -> f64 {
    k * 1e3
}

/// Stiffness per face width N/(mm·µm) (ISO 6336's unit for c' and c_γα) to N/m².
pub fn n_per_mm_um_to_n_per_m2(c: f64) -> f64 {
    c * 1e9
}

/// Stiffness per face width N/m² to N/(mm·µm).
pub fn n_per_m2_to_n_per_mm_um(c: f64) -> f64 {
    c * 1e-9
}

/// Revolutions per minute to rad/s.
pub fn rpm_to_rad_s(rpm: f64) -> f64 {
    rpm * 2.0 * PI / 60.0
}

/// Revolutions per minute to revolutions per second, Hz.
pub fn rpm_to_hz(rpm: f64) -> f64 {
    rpm / 60.0
}

/// rad/s to revolutions per minute.
pub fn rad_s_to_rpm(w: f64) -> f64 {
    w * 60.0 / (2.0 * PI)
}

/// Relative difference in per cent, `(ours - reference) / reference * 100`.
pub fn percent_difference(ours: f64, reference: f64) -> f64 {
    (ours - reference) / reference * 100.0
}

/// An integer with its thousands separated by commas: 1286885 → "1,286,885".
pub fn group_thousands(v: i64) -> String {
    let digits = v.unsigned_abs().to_string();
    let mut out = String::with_capacity(digits.len() + digits.len() / 3 + 1);
    if v < 0 {
        out.push('-');
    }
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i) % 3 == 0 {
            out.push(',');
        }
        out.push(c);
    }
    out
}

/// An axis tick `v` on a scale whose ticks are `step` apart: as many decimals as the step
/// needs (none from 1 up), thousands separated ("12,500", "0.25", "-1,000"); a value within
/// round-off of zero reads "0".
pub fn tick_label(v: f64, step: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    let step = step.abs();
    let decimals = if step > 0.0 && step.is_finite() {
        (-(step.log10() + 1e-9).floor()).clamp(0.0, 9.0) as usize
    } else {
        2
    };
    let v = if v.abs() < 1e-9 * step.max(f64::MIN_POSITIVE) {
        0.0
    } else {
        v
    };
    let text = format!("{:.decimals$}", v.abs());
    let (whole, frac) = text.split_once('.').unwrap_or((&text, ""));
    let grouped = whole
        .parse::<i64>()
        .map_or_else(|_| whole.to_string(), group_thousands);
    let sign = if v < 0.0 && text.chars().any(|c| c.is_ascii_digit() && c != '0') {
        "-"
    } else {
        ""
    };
    if frac.is_empty() {
        format!("{sign}{grouped}")
    } else {
        format!("{sign}{grouped}.{frac}")
    }
}

/// `x` to six significant figures without trailing zeros, as messages show numbers: a bound
/// computed as 1.291430686488283 reads 1.29143; 0.3 stays 0.3 and 100000 stays 100000.
pub fn six_figures(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    significant(x, 6)
}

/// Keeps glibc's threshold for serving an allocation by its own mapping at 128 KiB. Left to
/// itself glibc raises it each time such a block is freed, and the per-speed temporaries of a
/// sweep (the monodromy matrix and its factors: 160 KiB each when the reduced model had 143
/// states, 42 KiB at today's 73) then stay in fragmented heap arenas: the 10 rpm sweep's peak
/// memory grew to 54 MB; with the threshold fixed it is
/// 12 MB and does not grow with the number of speeds. For the command line only: the explorer
/// builds buffers of that size every frame, and mapping them afresh each time (page faults)
/// made its frames 12 % slower on a software renderer. Elsewhere a no-op.
pub fn return_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only sets an allocator parameter; called before any thread starts.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 128 * 1024);
    }
}

/// `value` as a message shows it beside a `bound` it violates: six significant figures, or as
/// many more as it takes to read different from the bound (1.5000015 beside 1.5, not "1.5").
pub fn figures_apart(value: f64, bound: f64) -> String {
    if !value.is_finite() {
        return format!("{value}");
    }
    let shown_bound: f64 = six_figures(bound).parse().unwrap_or(bound);
    for figures in 6..=17 {
        let s = significant(value, figures);
        if s.parse::<f64>() != Ok(shown_bound) {
            return s;
        }
    }
    format!("{value}")
}

/// `x` to `figures` significant figures, trailing zeros dropped; beyond 10⁷ and below 10⁻⁶ in
/// powers of ten (1e14, not a fifteen-digit integer; 2.5e-9, not nine zeros).
pub fn significant(x: f64, figures: i32) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    if x == 0.0 {
        return "0".into();
    }
    let magnitude = x.abs().log10().floor() as i32;
    if !(-6..7).contains(&magnitude) {
        let digits = (figures - 1).clamp(0, 16) as usize;
        let s = format!("{x:.digits$e}");
        return match s.split_once('e') {
            Some((m, e)) if m.contains('.') => {
                format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.'))
            }
            _ => s,
        };
    }
    let decimals = (figures - 1 - x.abs().log10().floor() as i32).clamp(0, 17) as usize;
    let s = format!("{x:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_have_the_decimals_of_their_step_and_separated_thousands() {
        assert_eq!(tick_label(12_500.0, 2_500.0), "12,500");
        assert_eq!(tick_label(-1_000.0, 500.0), "-1,000");
        assert_eq!(tick_label(0.25, 0.05), "0.25");
        assert_eq!(tick_label(0.3, 0.1), "0.3");
        assert_eq!(tick_label(2.0, 1.0), "2");
        assert_eq!(tick_label(1e-17, 0.2), "0.0");
        assert_eq!(tick_label(-0.001, 0.5), "0.0");
        assert_eq!(tick_label(1_286_885.0, 100_000.0), "1,286,885");
    }

    #[test]
    fn round_trips() {
        assert!((rad_to_deg(deg_to_rad(24.0)) - 24.0).abs() < 1e-12);
        assert!((rad_s_to_rpm(rpm_to_rad_s(3000.0)) - 3000.0).abs() < 1e-9);
        assert!((m_to_mm(mm_to_m(2.75)) - 2.75).abs() < 1e-12);
    }

    #[test]
    fn a_value_beside_its_bound_reads_different_from_it() {
        assert_eq!(figures_apart(1.5000015, 1.5), "1.500001");
        assert_eq!(figures_apart(40.0, 35.0), "40");
        assert_eq!(figures_apart(-1e-9, 0.0), "-1e-9");
        assert_eq!(six_figures(1e14), "1e14");
        assert_eq!(six_figures(1e300), "1e300");
        assert_eq!(six_figures(2.5e8), "2.5e8");
        assert_eq!(six_figures(1_000_000.0), "1000000");
    }
}
