//! CLEAR MOT: per-frame pairing with kept correspondences, misses, false positives, ID
//! switches, fragmentations and the mostly tracked / lost split.

use std::collections::{BTreeMap, HashMap};

use super::hungarian::assign_allowed;
use super::{Counts, Distances};

/// What one ground-truth trajectory went through.
#[derive(Debug, Default)]
struct Trajectory {
    frames: u64,
    tracked: u64,
    /// Missed since it was last tracked (and it has been tracked before).
    in_gap: bool,
    fragmentations: u64,
}

impl Trajectory {
    fn record(&mut self, tracked: bool) {
        self.frames += 1;
        if tracked {
            // A gap between two tracked spans is one fragmentation (py-motmetrics counts the
            // tracked-to-missed transitions between the first and last tracked frame).
            if self.in_gap {
                self.fragmentations += 1;
                self.in_gap = false;
            }
            self.tracked += 1;
        } else if self.tracked > 0 {
            self.in_gap = true;
        }
    }
}

#[derive(Debug, Default)]
pub(super) struct ClearMot {
    /// The prediction each ground-truth object was last paired with. It outlives gaps: a
    /// later pairing with another prediction is an ID switch however long the gap.
    last_pair: HashMap<u64, u64>,
    trajectories: BTreeMap<u64, Trajectory>,
    tp: u64,
    fp: u64,
    fn_: u64,
    idsw: u64,
    iou_sum: f64,
}

impl ClearMot {
    /// Pairs one frame's ground truth with its predictions; returns the pairs as
    /// (ground-truth index, prediction index).
    pub(super) fn update(
        &mut self,
        gt_ids: &[u64],
        pred_ids: &[u64],
        dist: &Distances,
    ) -> Vec<(usize, usize)> {
        let mut gt_paired = vec![false; gt_ids.len()];
        let mut pred_paired = vec![false; pred_ids.len()];
        let mut pairs = Vec::new();

        // 1. Keep last frame's correspondences that are still valid.
        for (i, oid) in gt_ids.iter().enumerate() {
            let Some(&hid) = self.last_pair.get(oid) else {
                continue;
            };
            let Some(j) = (0..pred_ids.len()).find(|&j| !pred_paired[j] && pred_ids[j] == hid)
            else {
                continue;
            };
            if dist.get(i, j).is_some() {
                gt_paired[i] = true;
                pred_paired[j] = true;
                pairs.push((i, j));
            }
        }

        // 2. Assign the rest; a pairing that contradicts an earlier one is an ID switch.
        let free_gt: Vec<usize> = (0..gt_ids.len()).filter(|&i| !gt_paired[i]).collect();
        let free_pred: Vec<usize> = (0..pred_ids.len()).filter(|&j| !pred_paired[j]).collect();
        let assigned = assign_allowed(free_gt.len(), free_pred.len(), |a, b| {
            dist.get(free_gt[a], free_pred[b])
        });
        for (a, b) in assigned {
            let (i, j) = (free_gt[a], free_pred[b]);
            if let Some(prev) = self.last_pair.insert(gt_ids[i], pred_ids[j]) {
                if prev != pred_ids[j] {
                    self.idsw += 1;
                }
            }
            gt_paired[i] = true;
            pred_paired[j] = true;
            pairs.push((i, j));
        }

        // 3. Count.
        for &(i, j) in &pairs {
            self.iou_sum += 1.0 - dist.get(i, j).unwrap_or(1.0);
        }
        self.tp += pairs.len() as u64;
        self.fn_ += gt_paired.iter().filter(|p| !**p).count() as u64;
        self.fp += pred_paired.iter().filter(|p| !**p).count() as u64;
        for (oid, paired) in gt_ids.iter().zip(&gt_paired) {
            self.trajectories.entry(*oid).or_default().record(*paired);
        }
        pairs
    }

    pub(super) fn finish(self, counts: &mut Counts) {
        counts.gt += self.tp + self.fn_;
        counts.pred += self.tp + self.fp;
        counts.tp = self.tp;
        counts.fp = self.fp;
        counts.fn_ = self.fn_;
        counts.idsw = self.idsw;
        counts.iou_sum = self.iou_sum;
        counts.gt_tracks = self.trajectories.len() as u64;
        for t in self.trajectories.values() {
            counts.frag += t.fragmentations;
            let ratio = t.tracked as f64 / t.frames as f64;
            if ratio >= 0.8 {
                counts.mostly_tracked += 1;
            } else if ratio >= 0.2 {
                counts.partially_tracked += 1;
            } else {
                counts.mostly_lost += 1;
            }
        }
    }
}
