#!/usr/bin/env python3
"""Prints py-motmetrics' scores for a ground-truth / tracker-output pair as JSON.

    motmetrics_eval.py [--iou T] GT.txt PRED.txt [GT2.txt PRED2.txt ...]

With one pair it prints that pair's scores; with several, {"combined": ...}: py-motmetrics'
OVERALL row, which sums the counts of all sequences before computing ratios.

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


NAMES = [
    "mota", "motp", "idf1", "idp", "idr", "num_switches", "num_false_positives",
    "num_misses", "num_fragmentations", "precision", "recall", "num_unique_objects",
    "mostly_tracked", "partially_tracked", "mostly_lost", "num_objects",
    "num_predictions", "num_detections", "idtp", "idfp", "idfn",
]


def main():
    args = sys.argv[1:]
    iou = 0.5
    if args[:1] == ["--iou"]:
        iou = float(args[1])
        args = args[2:]
    if not args or len(args) % 2:
        sys.exit("usage: motmetrics_eval.py [--iou T] GT PRED [GT PRED ...]")
    max_dist = 1.0 - iou
    accs, ignored = [], 0
    for gt_path, pred_path in zip(args[0::2], args[1::2]):
        gt = mm.io.loadtxt(gt_path, fmt="mot16")
        dt = mm.io.loadtxt(pred_path, fmt="mot16")
        gt, dt, dropped = drop_dont_care(gt, dt, max_dist)
        ignored += dropped
        accs.append(mm.utils.compare_to_groundtruth(gt, dt, "iou", distth=max_dist))
    names = [str(i) for i in range(len(accs))]
    summary = mm.metrics.create().compute_many(
        accs, metrics=NAMES, names=names, generate_overall=len(accs) > 1
    )
    row = summary.loc["OVERALL" if len(accs) > 1 else "0"]
    out = {name: float(row[name]) for name in NAMES}
    out["ignored_predictions"] = ignored
    print(json.dumps(out if len(accs) == 1 else {"combined": out}))


if __name__ == "__main__":
    main()
