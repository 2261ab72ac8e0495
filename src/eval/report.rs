//! The metrics computed from [`Counts`], as `vigil eval` prints them (a table, or JSON).

use std::fmt;

use super::{ConfusionTable, Counts};
use crate::mot::{CLASS_PERSON, CLASS_VEHICLE};

/// The metrics of one sequence or of several summed. Ratios whose denominator is zero are
/// NaN (JSON `null`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Summary {
    /// 1 − (FN + FP + IDSW) / GT.
    pub mota: f64,
    /// Mean IoU of the CLEAR MOT pairs (MOTChallenge's MOTP; py-motmetrics' `motp` is
    /// 1 − this).
    pub motp: f64,
    pub idf1: f64,
    pub idp: f64,
    pub idr: f64,
    /// TP / (TP + FP).
    pub precision: f64,
    /// TP / GT.
    pub recall: f64,
    #[serde(flatten)]
    pub counts: Counts,
    pub classification: Classification,
}

/// Per-class accuracy of the paired ground-truth tracks, and the confusion matrix.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Classification {
    pub person_accuracy: f64,
    pub vehicle_accuracy: f64,
    pub overall_accuracy: f64,
    pub confusion: ConfusionTable,
}

fn ratio(num: f64, den: f64) -> f64 {
    if den == 0.0 { f64::NAN } else { num / den }
}

impl Summary {
    pub fn from_counts(c: &Counts) -> Self {
        let f = |x: u64| x as f64;
        Summary {
            mota: 1.0 - ratio(f(c.fn_ + c.fp + c.idsw), f(c.gt)),
            motp: ratio(c.iou_sum, f(c.tp)),
            idf1: ratio(2.0 * f(c.idtp), f(c.gt + c.pred)),
            idp: ratio(f(c.idtp), f(c.idtp + c.idfp)),
            idr: ratio(f(c.idtp), f(c.idtp + c.idfn)),
            precision: ratio(f(c.tp), f(c.tp + c.fp)),
            recall: ratio(f(c.tp), f(c.gt)),
            counts: c.clone(),
            classification: Classification {
                person_accuracy: c.confusion.accuracy(CLASS_PERSON),
                vehicle_accuracy: c.confusion.accuracy(CLASS_VEHICLE),
                overall_accuracy: c.confusion.overall_accuracy(),
                confusion: c.confusion.table(),
            },
        }
    }
}

fn pct(x: f64) -> String {
    if x.is_nan() {
        "-".to_string()
    } else {
        format!("{:.1} %", 100.0 * x)
    }
}

impl fmt::Display for Summary {
    fn fmt(&self, out: &mut fmt::Formatter<'_>) -> fmt::Result {
        let c = &self.counts;
        writeln!(out, "Tracking (CLEAR MOT and identity, IoU-paired)")?;
        let rows: [(&str, String); 10] = [
            ("MOTA", pct(self.mota)),
            ("MOTP (mean IoU)", pct(self.motp)),
            ("IDF1", pct(self.idf1)),
            (
                "IDP / IDR",
                format!("{} / {}", pct(self.idp), pct(self.idr)),
            ),
            (
                "precision / recall",
                format!("{} / {}", pct(self.precision), pct(self.recall)),
            ),
            ("ID switches", c.idsw.to_string()),
            ("false positives", c.fp.to_string()),
            ("false negatives", c.fn_.to_string()),
            ("fragmentations", c.frag.to_string()),
            (
                "GT tracks (MT / PT / ML)",
                format!(
                    "{} ({} / {} / {})",
                    c.gt_tracks, c.mostly_tracked, c.partially_tracked, c.mostly_lost
                ),
            ),
        ];
        for (name, value) in rows {
            writeln!(out, "  {name:<26} {value}")?;
        }
        writeln!(
            out,
            "  {:<26} {} GT, {} predicted, {} on don't-care boxes, {} frames",
            "boxes", c.gt, c.pred, c.ignored_pred, c.frames
        )?;
        let k = &self.classification;
        writeln!(
            out,
            "Classification (majority class of each GT track's pairs)"
        )?;
        writeln!(
            out,
            "  {:<26} {}",
            "person accuracy",
            pct(k.person_accuracy)
        )?;
        writeln!(
            out,
            "  {:<26} {}",
            "vehicle accuracy",
            pct(k.vehicle_accuracy)
        )?;
        writeln!(
            out,
            "  {:<26} {}",
            "overall accuracy",
            pct(k.overall_accuracy)
        )?;
        write_confusion(out, &k.confusion)
    }
}

fn write_confusion(out: &mut fmt::Formatter<'_>, t: &ConfusionTable) -> fmt::Result {
    if t.rows.is_empty() {
        return writeln!(out, "  (no ground-truth tracks)");
    }
    let width = t.columns.iter().map(String::len).max().unwrap_or(0).max(6);
    write!(out, "  {:<14}", "GT \\ predicted")?;
    for col in &t.columns {
        write!(out, " {col:>width$}")?;
    }
    writeln!(out)?;
    for (name, row) in t.rows.iter().zip(&t.counts) {
        write!(out, "  {name:<14}")?;
        for n in row {
            write!(out, " {n:>width$}")?;
        }
        writeln!(out)?;
    }
    Ok(())
}
