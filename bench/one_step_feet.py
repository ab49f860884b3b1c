#!/usr/bin/env python3
"""How far one predicted frame moves a planted foot (docs/quality.md, 2026-12-22).

For every frame t of a held-out take whose foot is planted at t - 1 and at t (contact weight
w > 0.9, docs/evaluation.md), the model predicts frame t from the take's own history (one chain,
as `crbm generate` steps). The frame's root move is the one the history already holds (a frame's
velocity is its step to the next frame), so the move of the planted foot from the real frame
t - 1 to the predicted frame t is what the predicted pose adds: the legs' error, seen at the foot.
Beside it the same for the real frame t and for the mean of an AR(n) least-squares fit on the
training takes (the model's features, ridge 1e-3 per frame). Printed per style: the mean
horizontal move of the planted foot-frames in the skeleton's units per second.

    PYTHONPATH=build/python python3 bench/one_step_feet.py MODEL.crbm --train "TAKE.bvh ..." TAKE.bvh...

The takes' styles come as `crbm train` labels them (a labels.csv beside them, ...). Lengths in the
skeleton's unit (cm for Bandai). The feet and their contact weights are `crbm.measure`'s.
"""
import argparse
import sys

import numpy as np

import crbm


def planted(motion):
    """Per frame and foot: the contact weight w of docs/evaluation.md (crbm.measure), and the
    feet's joint indices."""
    m = crbm.measure(motion)
    return m["contact_weight"].T, [motion.skeleton.find(name) for name in m["feet"]]


def foot_move(pipeline, before, after, frame_time, feet):
    """Horizontal move per second of each foot from frame `before` to frame `after`."""
    p = pipeline.from_features(np.stack([before, after]).astype(np.float32), None, frame_time)
    d = p.world_positions()[:, feet, :]
    step = d[1] - d[0]
    return np.hypot(step[:, 0], step[:, 2]) / frame_time


def fit_ar(pipeline, motions, n):
    x, y = [], []
    for m in motions:
        f = pipeline.to_features(m).astype(np.float64)
        for t in range(n, len(f)):
            x.append(np.concatenate([f[t - n:t].ravel(), [1.0]]))
            y.append(f[t])
    x, y = np.array(x), np.array(y)
    return np.linalg.solve(x.T @ x + 1e-3 * len(x) * np.eye(x.shape[1]), x.T @ y)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("model")
    ap.add_argument("takes", nargs="+", help="held-out BVH takes")
    ap.add_argument("--train", required=True, help="the training takes (for the AR(n) fit), one string")
    ap.add_argument("--seed", type=int, default=1, help="generation seed of frame t: seed + t")
    a = ap.parse_args()
    model = crbm.load(a.model)
    n, pipe = model.history_frames, model.pipeline
    if pipe is None:
        sys.exit(f"{a.model} was trained on feature files: it has no motion pipeline")
    ar = fit_ar(pipe, crbm.load_data(a.train.split(), like=model).motions, n)
    held = crbm.load_data(a.takes, like=model)
    if not held.sequence_styles or not model.styles:
        sys.exit("the takes need style labels (a labels.csv beside them, ...) and the model styles")
    print(f"{a.model}: history {n} frames, feature scale {pipe.feature_scale}")
    print("planted foot's move into one predicted frame (w > 0.9 at t - 1 and t), per second")
    print(f"{'style':12s} {'take':>8s} {'AR(n)':>8s} {'model':>8s} {'model/AR':>9s}  foot-frames")
    rows = {}
    for motion, style in zip(held.motions, held.sequence_styles):
        w, feet = planted(motion)
        f = pipe.to_features(motion).astype(np.float32)
        r = rows.setdefault(style, {"take": [], "ar": [], "model": []})
        for t in range(n, len(f)):
            keep = (w[t - 1] > 0.9) & (w[t] > 0.9)
            if not keep.any():
                continue
            mean = (np.concatenate([f[t - n:t].ravel(), [1.0]]) @ ar).astype(np.float32)
            frame = model.generate_features(1, style=style, init=f[t - n:t], seed=a.seed + t)[0, 0]
            for key, after in (("take", f[t]), ("ar", mean), ("model", frame)):
                r[key].extend(foot_move(pipe, f[t - 1], after, motion.frame_time, feet)[keep])
    for style, r in rows.items():
        if r["take"]:
            t, ar_, m = (np.mean(r[k]) for k in ("take", "ar", "model"))
            print(f"{style:12s} {t:8.1f} {ar_:8.1f} {m:8.1f} {m / ar_:9.2f}  {len(r['take'])}")


if __name__ == "__main__":
    try:
        main()
    except (crbm.Error, OSError) as e:  # a missing or malformed file: one line, no traceback
        sys.exit(f"one_step_feet.py: error: {e}")
