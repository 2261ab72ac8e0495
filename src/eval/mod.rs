//! Tracking and classification metrics against ground truth, as `vigil eval` prints them and
//! as tests and benchmarks compute them in-process.
//!
//! - **CLEAR MOT** (Bernardin & Stiefelhagen 2008): per frame, ground-truth and predicted boxes
//!   are paired where IoU ≥ the threshold (0.5). Correspondences from earlier frames are kept
//!   while they are still valid; the rest are assigned by the Hungarian algorithm (minimum
//!   total 1 − IoU among the assignments with the most pairs). A ground-truth object paired
//!   with a different prediction than last time is an ID switch. MOTA = 1 − (FN + FP +
//!   IDSW) / GT; MOTP is the mean IoU of the pairs (the MOTChallenge convention; py-motmetrics
//!   reports the mean distance 1 − IoU instead).
//! - **Identity measures** (Ristani et al. 2016): one global minimum-cost bipartite matching
//!   between ground-truth and predicted trajectories, where a pair's worth is the number of
//!   frames in which their boxes overlap by IoU ≥ the threshold; IDF1 = 2 IDTP / (GT + pred).
//! - **Classification**: each ground-truth track takes the majority class of the predictions
//!   CLEAR MOT paired with it (ties go to the lower class number), or "unmatched" when none was.
//!
//! **Don't-care ground truth** (flag 0) is handled the way the MOTChallenge kit (TrackEval,
//! and py-motmetrics' `preprocessResult`) handles *distractor classes*: in each frame, all
//! ground-truth boxes, don't-care ones included, are assigned to the predictions by the
//! Hungarian algorithm at the IoU threshold; predictions assigned to a don't-care box are
//! removed (neither TP nor FP, and part of no predicted trajectory for IDF1); then the
//! don't-care boxes are removed and scoring proceeds as above. Differences, on purpose:
//! - the kit marks distractors by class (2, 7, 8, 12) and drops flag-0 boxes of other classes
//!   *without* removing the predictions on them (those count as FP); vigil marks by flag
//!   alone, so a prediction on any flag-0 box is ignored, whatever its class;
//! - the kit scores pedestrians only; vigil scores every flag-1 box, whatever its class
//!   (classification is reported separately);
//! - py-motmetrics' combined MOTP is NaN as soon as one sequence has no pairs; vigil's is the
//!   IoU sum over all pairs of all sequences.
//!
//! Where the Hungarian algorithm has several optimal assignments with exactly equal cost, vigil
//! and py-motmetrics may pick different ones (and so count a switch differently); real boxes
//! almost never tie exactly.
//!
//! Counts add over sequences ([`Counts::merge`]); ratios are computed from the summed counts
//! ([`Counts::summary`]), as MOTChallenge computes its combined scores.
//!
//! ```
//! use vigil::eval::{EvalOptions, aggregate, evaluate};
//! use vigil::mot::{parse_gt, parse_pred};
//!
//! let gt = parse_gt("1,1,10,10,20,40,1,1,1\n2,1,12,10,20,40,1,1,1\n", "gt.txt").unwrap();
//! let pred = parse_pred("1,7,10,10,20,40,1,1,-1,-1\n", "pred.txt").unwrap();
//! let scene = evaluate(&gt, &pred, &EvalOptions::default()).unwrap();
//! assert_eq!((scene.tp, scene.fn_), (1, 1));
//! let all = aggregate([&scene, &scene]).summary();
//! assert_eq!(all.mota, 0.5);
//! println!("{all}"); // the table `vigil eval` prints
//! ```

mod classes;
mod clear;
pub mod hungarian;
mod identity;
pub mod pixel;
mod report;

use std::collections::{BTreeMap, HashSet};

use crate::mot::{GtRow, PredRow};

pub use classes::{Confusion, ConfusionTable, Predicted, class_name};
pub use report::Summary;

/// Evaluation settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EvalOptions {
    /// Boxes pair when their IoU is at least this (MOTChallenge: 0.5).
    pub iou: f64,
}

impl Default for EvalOptions {
    fn default() -> Self {
        EvalOptions { iou: 0.5 }
    }
}

/// Input the metrics are not defined for.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EvalError {
    #[error("IoU threshold {0} is not in (0, 1]")]
    BadThreshold(f64),
    #[error("{side}: id {id} appears more than once in frame {frame}")]
    DuplicateId {
        side: &'static str,
        frame: u64,
        id: u64,
    },
    #[error("{side}: frame {frame}, id {id}: box coordinates are not finite numbers")]
    NonFiniteBox {
        side: &'static str,
        frame: u64,
        id: u64,
    },
}

/// Everything the metrics are computed from. All fields add over sequences.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct Counts {
    /// Frames with any ground-truth or predicted row.
    pub frames: u64,
    /// Ground-truth boxes scored (don't-care boxes excluded).
    pub gt: u64,
    /// Predicted boxes scored (those on don't-care boxes excluded).
    pub pred: u64,
    /// Predicted boxes removed because they were assigned to a don't-care box.
    pub ignored_pred: u64,
    /// CLEAR MOT pairs (matches and switches).
    pub tp: u64,
    pub fp: u64,
    #[serde(rename = "fn")]
    pub fn_: u64,
    pub idsw: u64,
    /// Fragmentations: a tracked ground-truth object becomes untracked and is tracked again.
    pub frag: u64,
    /// Sum of the IoU over the CLEAR MOT pairs.
    pub iou_sum: f64,
    /// Ground-truth trajectories (ids with at least one scored box).
    pub gt_tracks: u64,
    /// Trajectories paired in at least 80 % of their frames.
    pub mostly_tracked: u64,
    /// Trajectories paired in 20-80 % of their frames.
    pub partially_tracked: u64,
    /// Trajectories paired in under 20 % of their frames.
    pub mostly_lost: u64,
    pub idtp: u64,
    pub idfp: u64,
    pub idfn: u64,
    /// Ground-truth track class against predicted majority class.
    #[serde(skip)]
    pub confusion: Confusion,
}

impl Counts {
    /// Adds another sequence's counts to these.
    pub fn merge(&mut self, other: &Counts) {
        self.frames += other.frames;
        self.gt += other.gt;
        self.pred += other.pred;
        self.ignored_pred += other.ignored_pred;
        self.tp += other.tp;
        self.fp += other.fp;
        self.fn_ += other.fn_;
        self.idsw += other.idsw;
        self.frag += other.frag;
        self.iou_sum += other.iou_sum;
        self.gt_tracks += other.gt_tracks;
        self.mostly_tracked += other.mostly_tracked;
        self.partially_tracked += other.partially_tracked;
        self.mostly_lost += other.mostly_lost;
        self.idtp += other.idtp;
        self.idfp += other.idfp;
        self.idfn += other.idfn;
        self.confusion.merge(&other.confusion);
    }

    /// The metrics these counts give.
    pub fn summary(&self) -> Summary {
        Summary::from_counts(self)
    }
}

/// Counts summed over several sequences (the MOTChallenge way of combining scenes: sum the
/// counts, then compute the ratios with [`Counts::summary`]).
pub fn aggregate<'a>(sequences: impl IntoIterator<Item = &'a Counts>) -> Counts {
    let mut total = Counts::default();
    for c in sequences {
        total.merge(c);
    }
    total
}

/// Scores one sequence of tracker output against its ground truth.
pub fn evaluate(
    gt: &[GtRow],
    pred: &[PredRow],
    options: &EvalOptions,
) -> Result<Counts, EvalError> {
    if !(options.iou > 0.0 && options.iou <= 1.0) {
        return Err(EvalError::BadThreshold(options.iou));
    }
    let frames = group_by_frame(gt, pred)?;
    let mut counts = Counts {
        frames: frames.len() as u64,
        ..Counts::default()
    };
    let mut clear = clear::ClearMot::default();
    let mut identity = identity::Overlaps::default();
    let mut classes = classes::Votes::default();
    for rows in frames.values() {
        let preds = drop_dont_care(&rows.gt, &rows.pred, options.iou);
        counts.ignored_pred += (rows.pred.len() - preds.len()) as u64;
        let gts: Vec<&GtRow> = rows.gt.iter().copied().filter(|g| g.flag != 0).collect();
        let dist = Distances::new(&gts, &preds, options.iou);
        let gt_ids: Vec<u64> = gts.iter().map(|g| g.id).collect();
        let pred_ids: Vec<u64> = preds.iter().map(|p| p.id).collect();
        let pairs = clear.update(&gt_ids, &pred_ids, &dist);
        identity.update(&gt_ids, &pred_ids, &dist);
        classes.update(&gts, &preds, &pairs);
    }
    clear.finish(&mut counts);
    identity.finish(&mut counts);
    counts.confusion = classes.finish();
    Ok(counts)
}

/// One frame's rows, in file order.
#[derive(Default)]
struct FrameRows<'a> {
    gt: Vec<&'a GtRow>,
    pred: Vec<&'a PredRow>,
}

fn group_by_frame<'a>(
    gt: &'a [GtRow],
    pred: &'a [PredRow],
) -> Result<BTreeMap<u64, FrameRows<'a>>, EvalError> {
    let mut frames: BTreeMap<u64, FrameRows<'a>> = BTreeMap::new();
    let mut seen = HashSet::new();
    for g in gt {
        check_row("ground truth", g.frame, g.id, &g.bbox, &mut seen)?;
        frames.entry(g.frame).or_default().gt.push(g);
    }
    seen.clear();
    for p in pred {
        check_row("prediction", p.frame, p.id, &p.bbox, &mut seen)?;
        frames.entry(p.frame).or_default().pred.push(p);
    }
    Ok(frames)
}

fn check_row(
    side: &'static str,
    frame: u64,
    id: u64,
    b: &crate::mot::MotBox,
    seen: &mut HashSet<(u64, u64)>,
) -> Result<(), EvalError> {
    if ![b.left, b.top, b.width, b.height]
        .iter()
        .all(|v| v.is_finite())
    {
        return Err(EvalError::NonFiniteBox { side, frame, id });
    }
    if !seen.insert((frame, id)) {
        return Err(EvalError::DuplicateId { side, frame, id });
    }
    Ok(())
}

/// The distance 1 − IoU of every ground-truth/prediction pair in a frame, `None` where the
/// pair may not be matched (IoU below the threshold).
pub(crate) struct Distances {
    cols: usize,
    d: Vec<Option<f64>>,
}

impl Distances {
    fn new(gts: &[&GtRow], preds: &[&PredRow], iou: f64) -> Self {
        // Compared as distances, 1 − IoU ≤ 1 − threshold, exactly as py-motmetrics does, so
        // that boxes at the threshold fall on the same side in both tools.
        let max_dist = 1.0 - iou;
        let mut d = Vec::with_capacity(gts.len() * preds.len());
        for g in gts {
            for p in preds {
                let dist = 1.0 - g.bbox.iou(&p.bbox);
                d.push((dist <= max_dist).then_some(dist));
            }
        }
        Distances {
            cols: preds.len(),
            d,
        }
    }

    pub(crate) fn get(&self, gt: usize, pred: usize) -> Option<f64> {
        self.d[gt * self.cols + pred]
    }
}

/// The predictions left once those assigned to a don't-care box are removed (see the module
/// documentation).
fn drop_dont_care<'a>(gts: &[&GtRow], preds: &[&'a PredRow], iou: f64) -> Vec<&'a PredRow> {
    if gts.iter().all(|g| g.flag != 0) {
        return preds.to_vec();
    }
    let dist = Distances::new(gts, preds, iou);
    let mut dropped = vec![false; preds.len()];
    for (g, p) in hungarian::assign_allowed(gts.len(), preds.len(), |g, p| dist.get(g, p)) {
        if gts[g].flag == 0 {
            dropped[p] = true;
        }
    }
    preds
        .iter()
        .zip(dropped)
        .filter(|(_, d)| !d)
        .map(|(p, _)| *p)
        .collect()
}

#[cfg(test)]
mod tests;
