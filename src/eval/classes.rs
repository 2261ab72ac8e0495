//! Classification of ground-truth tracks by the majority class of their paired predictions.

use std::collections::BTreeMap;

use crate::mot::{CLASS_PERSON, CLASS_VEHICLE, GtRow, PredRow};

/// What a ground-truth track was classified as.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Predicted {
    Class(u32),
    /// No prediction was ever paired with the track.
    Unmatched,
}

/// A readable name for a MOT class number.
pub fn class_name(class: u32) -> String {
    match class {
        0 => "unknown".to_string(),
        CLASS_PERSON => "person".to_string(),
        CLASS_VEHICLE => "vehicle".to_string(),
        n => format!("class {n}"),
    }
}

impl Predicted {
    pub fn name(self) -> String {
        match self {
            Predicted::Class(c) => class_name(c),
            Predicted::Unmatched => "unmatched".to_string(),
        }
    }
}

/// Ground-truth tracks counted by (ground-truth class, predicted class).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Confusion {
    cells: BTreeMap<u32, BTreeMap<Predicted, u64>>,
}

/// The confusion matrix as a table: rows are ground-truth classes, columns predicted ones.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ConfusionTable {
    pub rows: Vec<String>,
    pub columns: Vec<String>,
    pub counts: Vec<Vec<u64>>,
}

impl Confusion {
    pub fn add(&mut self, gt_class: u32, predicted: Predicted, n: u64) {
        *self
            .cells
            .entry(gt_class)
            .or_default()
            .entry(predicted)
            .or_default() += n;
    }

    pub fn merge(&mut self, other: &Confusion) {
        for (gt, row) in &other.cells {
            for (p, n) in row {
                self.add(*gt, *p, *n);
            }
        }
    }

    /// Tracks of ground-truth class `gt_class` classified as `predicted`.
    pub fn get(&self, gt_class: u32, predicted: Predicted) -> u64 {
        self.cells
            .get(&gt_class)
            .and_then(|row| row.get(&predicted))
            .copied()
            .unwrap_or(0)
    }

    /// Share of the *paired* tracks of `gt_class` classified correctly (NaN when none was
    /// paired). Unmatched tracks are a detection failure, not a classification one: they show
    /// in the confusion matrix's `unmatched` column and in MOTA, not here.
    pub fn accuracy(&self, gt_class: u32) -> f64 {
        let Some(row) = self.cells.get(&gt_class) else {
            return f64::NAN;
        };
        let paired: u64 = row
            .iter()
            .filter(|(p, _)| **p != Predicted::Unmatched)
            .map(|(_, n)| n)
            .sum();
        self.get(gt_class, Predicted::Class(gt_class)) as f64 / paired as f64
    }

    /// Share of all paired tracks classified correctly.
    pub fn overall_accuracy(&self) -> f64 {
        let (mut right, mut paired) = (0, 0);
        for (gt, row) in &self.cells {
            for (p, n) in row {
                if *p != Predicted::Unmatched {
                    paired += n;
                }
                if *p == Predicted::Class(*gt) {
                    right += n;
                }
            }
        }
        right as f64 / paired as f64
    }

    /// The table: every ground-truth class present; person and vehicle columns always, then
    /// every other predicted class, then `unmatched`.
    pub fn table(&self) -> ConfusionTable {
        let gt_classes: Vec<u32> = self.cells.keys().copied().collect();
        let mut columns: Vec<Predicted> = vec![
            Predicted::Class(CLASS_PERSON),
            Predicted::Class(CLASS_VEHICLE),
        ];
        for row in self.cells.values() {
            for p in row.keys() {
                if !columns.contains(p) && *p != Predicted::Unmatched {
                    columns.push(*p);
                }
            }
        }
        columns[2..].sort_unstable();
        columns.push(Predicted::Unmatched);
        ConfusionTable {
            rows: gt_classes.iter().map(|c| class_name(*c)).collect(),
            columns: columns.iter().map(|p| p.name()).collect(),
            counts: gt_classes
                .iter()
                .map(|gt| columns.iter().map(|p| self.get(*gt, *p)).collect())
                .collect(),
        }
    }
}

/// Per ground-truth track: the classes of its own rows and of its paired predictions.
#[derive(Debug, Default)]
pub(super) struct Votes {
    gt_class: BTreeMap<u64, BTreeMap<u32, u64>>,
    predicted: BTreeMap<u64, BTreeMap<u32, u64>>,
}

impl Votes {
    pub(super) fn update(&mut self, gts: &[&GtRow], preds: &[&PredRow], pairs: &[(usize, usize)]) {
        for g in gts {
            *self
                .gt_class
                .entry(g.id)
                .or_default()
                .entry(g.class)
                .or_default() += 1;
        }
        for &(i, j) in pairs {
            *self
                .predicted
                .entry(gts[i].id)
                .or_default()
                .entry(preds[j].class)
                .or_default() += 1;
        }
    }

    pub(super) fn finish(self) -> Confusion {
        let mut confusion = Confusion::default();
        for (id, classes) in &self.gt_class {
            let gt = majority(classes).unwrap_or(0);
            let predicted = self
                .predicted
                .get(id)
                .and_then(majority)
                .map_or(Predicted::Unmatched, Predicted::Class);
            confusion.add(gt, predicted, 1);
        }
        confusion
    }
}

/// The most frequent class; ties go to the lower class number.
fn majority(votes: &BTreeMap<u32, u64>) -> Option<u32> {
    // BTreeMap iterates in ascending class order and max_by_key keeps the last maximum, so
    // iterate in reverse to keep the lowest class among equals.
    votes.iter().rev().max_by_key(|(_, n)| **n).map(|(c, _)| *c)
}
