//! The paper's printed dynamic results (its Tables 3–5), looked up by a design's role. They
//! are shown beside ours for their trends; nothing is tuned to them. Its Table 2 (mesh
//! stiffness) is per pair, in the study file's `[pair.paper]`.

use super::file::PaperRole;
use crate::sim::gearbox::Axis;

/// What a table reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Quantity {
    /// The dynamic mesh force, N.
    Dmf,
    /// The acceleration of a measurement point in one direction, m/s².
    Acceleration {
        /// The point's name.
        point: &'static str,
        /// The direction.
        axis: Axis,
    },
}

/// One of the paper's Tables 3–5.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperTable {
    /// Its title.
    pub title: &'static str,
    /// What it reports.
    pub quantity: Quantity,
    /// Unit of its values.
    pub unit: &'static str,
    /// Decimals as printed.
    pub decimals: usize,
    /// (rpm, Standard RMS, Standard P-P, HCR RMS, HCR P-P).
    pub rows: &'static [(f64, f64, f64, f64, f64)],
}

impl PaperTable {
    /// The printed (RMS, P-P) of the paper's `role` design at `rpm`.
    pub fn value(&self, role: PaperRole, rpm: f64) -> Option<(f64, f64)> {
        self.rows
            .iter()
            .find(|r| (r.0 - rpm).abs() < 1e-6)
            .map(|r| match role {
                PaperRole::Standard => (r.1, r.2),
                PaperRole::Hcr => (r.3, r.4),
            })
    }

    /// The speeds of its rows, rpm.
    pub fn speeds(&self) -> impl Iterator<Item = f64> + '_ {
        self.rows.iter().map(|r| r.0)
    }

    /// The paper's reduction (Standard − HCR) / Standard of RMS and P-P at `rpm`.
    pub fn reduction(&self, rpm: f64) -> Option<(f64, f64)> {
        let (s, h) = (
            self.value(PaperRole::Standard, rpm)?,
            self.value(PaperRole::Hcr, rpm)?,
        );
        Some((1.0 - h.0 / s.0, 1.0 - h.1 / s.1))
    }
}

/// The paper's Tables 3, 4 and 5.
pub const TABLES: [PaperTable; 3] = [
    PaperTable {
        title: "Table 3: dynamic mesh force",
        quantity: Quantity::Dmf,
        unit: "N",
        decimals: 1,
        rows: &[
            (1000.0, 145.2, 810.5, 131.9, 612.3),
            (3000.0, 412.7, 2850.1, 328.5, 694.8),
            (5000.0, 255.1, 1520.4, 215.8, 1460.2),
            (10000.0, 188.3, 1120.8, 158.6, 850.9),
            (15000.0, 205.5, 1250.3, 179.2, 980.6),
        ],
    },
    PaperTable {
        title: "Table 4: housing acceleration at M1, x",
        quantity: Quantity::Acceleration {
            point: "M1",
            axis: Axis::X,
        },
        unit: "m/s²",
        decimals: 2,
        rows: &[
            (1000.0, 0.85, 5.10, 0.52, 3.15),
            (3000.0, 9.25, 56.0, 2.26, 18.4),
            (10000.0, 3.15, 19.8, 1.98, 12.5),
        ],
    },
    PaperTable {
        title: "Table 5: housing acceleration at M4, y",
        quantity: Quantity::Acceleration {
            point: "M4",
            axis: Axis::Y,
        },
        unit: "m/s²",
        decimals: 2,
        rows: &[
            (1000.0, 0.78, 4.65, 0.48, 2.95),
            (3000.0, 12.45, 78.5, 2.65, 17.7),
            (10000.0, 2.88, 18.2, 1.75, 11.1),
        ],
    },
];
