#!/usr/bin/env python3
"""How far the body root's levels drift in generated clips (docs/quality.md, 2026-12-22, later).

For each model and style, one clip of FRAMES frames (generation seed SEED, the model's features as
`crbm generate` makes them) and, for the root's three features measured against gravity (its
height and its forward and sideways tilt), the mean over the clip's last quarter minus the mean
over its first quarter, in standard deviations of that feature over the training takes. A model
that carries a displaced level forward lets it grow over a long clip (a crouch when the forward
tilt drifts). It compares models on the same frames and seed; it is not a test against the takes,
whose quarters differ too (the bandai2 takes, 7-8 s each: a median 0.8, at most 2.1).

Beside them, how far the feet's stance level moves (docs/quality.md, 2026-12-23): per foot joint
of `crbm.measure`, the 10th percentile of its height above the clip's lowest level over the last
quarter minus the same over the first, in the clip's units (cm for bandai2), the mean over the
feet. In the 42 bandai2 walk takes it moves by 0.6 cm at most; a foot whose stance sinks or
rises over the clip is planted (within the contact height of its lowest level) in only part of
it.

    PYTHONPATH=build/python python3 bench/root_drift.py [--frames N] [--seed S] --train "TAKE.bvh ..." MODEL.crbm...
    PYTHONPATH=build/python python3 bench/root_drift.py TAKE.bvh...     # the stance level of real takes

Printed per model: a row per style with the three drifts and the stance level's change, then the
largest |drift| and its style.
"""
import argparse
import sys

import numpy as np

import crbm


def stance_change(motion):
    """The feet's stance level over the last quarter minus the first (see the module's text)."""
    r = crbm.measure(motion)
    if not r["finite"]:
        return float("nan")
    h = np.asarray(r["foot_height"])
    q = h.shape[1] // 4
    if q < 2:
        sys.exit(f"root_drift.py: error: a clip of {h.shape[1]} frames is too short (at least 8)")
    return float(np.mean(np.percentile(h[:, -q:], 10, axis=1) - np.percentile(h[:, :q], 10, axis=1)))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("models", nargs="+")
    ap.add_argument("--train", help="the training takes (for the spread), one string; needed for models")
    ap.add_argument("--frames", type=int, default=600)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    if a.frames < 8:
        sys.exit("--frames must be at least 8 (four quarters of two frames)")
    for path in a.models:
        if path.endswith(".bvh"):
            print(f"{path}: stance {stance_change(crbm.read_bvh(path)):+6.2f}")
            continue
        if not a.train:
            sys.exit("--train is needed for a model (the training takes' spread)")
        model = crbm.load(path)
        pipe = model.pipeline
        if pipe is None:
            sys.exit(f"{path} was trained on feature files: it has no body root")
        if not model.styles:
            sys.exit(f"{path} has no styles")
        root = pipe.names[0].split(".")[0]
        dims = [pipe.names.index(root + s) for s in (".height", ".tilt_x", ".tilt_z") if root + s in pipe.names]
        spread = np.concatenate([pipe.to_features(m) for m in crbm.load_data(a.train.split(), like=model).motions])
        spread = spread[:, dims].astype(np.float64).std(axis=0)
        q = a.frames // 4
        print(f"{path}: {a.frames} frames, generation seed {a.seed}; drift of {', '.join(pipe.names[d] for d in dims)}"
              " (last quarter - first, in training-take standard deviations); the feet's stance level"
              " (last quarter - first, in the clip's units)")
        worst = (0.0, "")
        for style in model.styles:
            features = model.generate_features(a.frames, style=style, seed=a.seed)[0]
            f = features[:, dims].astype(np.float64)
            drift = (f[-q:].mean(axis=0) - f[:q].mean(axis=0)) / np.where(spread > 0, spread, 1.0)
            # The clip `crbm generate` writes, from the same features (one sampling per style).
            stance = stance_change(pipe.from_features(features, frame_time=model.frame_time))
            print(f"  {style:12s} " + " ".join(f"{d:+6.2f}" for d in drift) + f"   stance {stance:+6.2f}")
            i = int(np.argmax(np.abs(drift)))
            if abs(drift[i]) > worst[0]:
                worst = (abs(drift[i]), f"{style} {pipe.names[dims[i]]}")
        print(f"  largest |drift| {worst[0]:.2f} ({worst[1]})")


if __name__ == "__main__":
    try:
        main()
    except (crbm.Error, OSError) as e:  # a missing or malformed file: one line, no traceback
        sys.exit(f"root_drift.py: error: {e}")
