//! Identity measures (IDF1, IDP, IDR): one global matching of trajectories.

use std::collections::{BTreeMap, HashMap};

use super::hungarian::{CostMatrix, min_cost_assignment};
use super::{Counts, Distances};

/// Per pair of trajectories, the frames in which their boxes overlap enough.
#[derive(Debug, Default)]
pub(super) struct Overlaps {
    gt_frames: BTreeMap<u64, u64>,
    pred_frames: BTreeMap<u64, u64>,
    both: HashMap<(u64, u64), u64>,
}

impl Overlaps {
    pub(super) fn update(&mut self, gt_ids: &[u64], pred_ids: &[u64], dist: &Distances) {
        for oid in gt_ids {
            *self.gt_frames.entry(*oid).or_default() += 1;
        }
        for hid in pred_ids {
            *self.pred_frames.entry(*hid).or_default() += 1;
        }
        for (i, oid) in gt_ids.iter().enumerate() {
            for (j, hid) in pred_ids.iter().enumerate() {
                if dist.get(i, j).is_some() {
                    *self.both.entry((*oid, *hid)).or_default() += 1;
                }
            }
        }
    }

    /// IDTP is the largest total overlap any one-to-one pairing of trajectories achieves
    /// (the same optimum as minimising IDFP + IDFN); every other box is an IDFN or IDFP.
    pub(super) fn finish(self, counts: &mut Counts) {
        let gt_index: HashMap<u64, usize> = self
            .gt_frames
            .keys()
            .enumerate()
            .map(|(i, id)| (*id, i))
            .collect();
        let pred_index: HashMap<u64, usize> = self
            .pred_frames
            .keys()
            .enumerate()
            .map(|(i, id)| (*id, i))
            .collect();
        let mut cost = CostMatrix::new(gt_index.len(), pred_index.len(), 0.0);
        for ((oid, hid), n) in &self.both {
            cost.set(gt_index[oid], pred_index[hid], -(*n as f64));
        }
        let idtp: f64 = min_cost_assignment(&cost)
            .into_iter()
            .map(|(r, c)| -cost.get(r, c))
            .sum();
        let gt: u64 = self.gt_frames.values().sum();
        let pred: u64 = self.pred_frames.values().sum();
        counts.idtp = idtp.round() as u64;
        counts.idfn = gt - counts.idtp;
        counts.idfp = pred - counts.idtp;
    }
}
