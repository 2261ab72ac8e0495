#!/usr/bin/env python3
"""Prints py-motmetrics' scores for a ground-truth / tracker-output pair as JSON.

    motmetrics_eval.py GT.txt PRED.txt [IOU]

The reference `vigil eval` is checked against (tests/eval_motmetrics.rs). Don't-care ground
truth (flag 0) is handled as the MOTChallenge devkit handles distractors, with py-motmetrics'
own pieces (`preprocessResult` in motmetrics/preprocess.py does the same for distractor
classes): per frame, predictions that the Hungarian assignment at the IoU threshold pairs with
a don't-care box are dropped, then the don't-care boxes are dropped, then
`compare_to_groundtruth` scores the rest.
"""

import json
import sys

import numpy as np

# motmetrics 1.4 calls np.asfarray, which NumPy 2 removed.
if not hasattr(np, "asfarray"):
    np.asfarray = lambda a, dtype=np.float64: np.asarray(a, dtype=dtype)

import motmetrics as mm  # noqa: E402
from motmetrics.lap import linear_sum_assignment  # noqa: E402


def drop_dont_care(gt, dt, max_dist):
    """Removes predictions assigned to flag-0 ground truth; returns (gt, dt) to score."""
    todrop = []
    gt_frames = set(gt.index.get_level_values("FrameId"))
    for fid in sorted(set(dt.index.get_level_values("FrameId")) & gt_frames):
        g = gt.loc[fid]
        d = dt.loc[fid]
        dist = mm.distances.iou_matrix(
            g[["X", "Y", "Width", "Height"]].values,
            d[["X", "Y", "Width", "Height"]].values,
            max_iou=max_dist,
        )
        rows, cols = linear_sum_assignment(dist)
        flags = g["Confidence"].values
        hids = d.index.values
        for i, j in zip(rows, cols):
            if np.isfinite(dist[i, j]) and flags[i] == 0:
                todrop.append((fid, hids[j]))
    return gt[gt["Confidence"] != 0], dt.drop(index=todrop), len(todrop)


def main():
    gt_path, pred_path = sys.argv[1], sys.argv[2]
    iou = float(sys.argv[3]) if len(sys.argv) > 3 else 0.5
    max_dist = 1.0 - iou
    gt = mm.io.loadtxt(gt_path, fmt="mot16")
    dt = mm.io.loadtxt(pred_path, fmt="mot16")
    gt, dt, ignored = drop_dont_care(gt, dt, max_dist)
    acc = mm.utils.compare_to_groundtruth(gt, dt, "iou", distth=max_dist)
    names = [
        "mota", "motp", "idf1", "idp", "idr", "num_switches", "num_false_positives",
        "num_misses", "num_fragmentations", "precision", "recall", "num_unique_objects",
        "mostly_tracked", "partially_tracked", "mostly_lost", "num_objects",
        "num_predictions", "num_detections", "idtp", "idfp", "idfn",
    ]
    summary = mm.metrics.create().compute(acc, metrics=names, name="seq")
    out = {name: float(summary[name].iloc[0]) for name in names}
    out["ignored_predictions"] = ignored
    print(json.dumps(out))


if __name__ == "__main__":
    main()
