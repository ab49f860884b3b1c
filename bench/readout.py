#!/usr/bin/env python3
"""How much of a trained model's one-step prediction is the hiddens' doing (docs/quality.md).

For a CRBM or an FCRBM (Gaussian visibles), the mean-field prediction of `crbm predict` is
    v^ = a^(past, labels) + c(h),   h = P(h = 1 | v = previous frame, past, labels)
with a^ the dynamic visible bias (the directed, autoregressive part) and c(h) the hiddens'
contribution (h W^T for the CRBM, ((h Wh) .* (z Wz)) Wv^T for the FCRBM). This script recomputes
it in NumPy from the model file's parameters (and checks the figure against crbm's own), then
asks what a least-squares readout makes of the same hidden features:

    v ~ [1, past] C + s c(h),   C fitted by least squares on the training frames,

for scales s on a grid: s = 0 is the AR(n) fit, s = 1 keeps the model's own hidden contribution
and refits only the directed part. The scale is chosen on the validation data and reported on the
test data. The model's tied weights fix s = 1; a better figure at s < 1 says the hiddens carry
information the model's own prediction overweights.

    PYTHONPATH=build/python python3 bench/readout.py MODEL.crbm --train F... --validate F... --test F...
    (MAT feature files: --variable NAME per set, e.g. --test-variable test_data)
"""
import argparse
import sys

import numpy as np

import crbm


def frames_of(data, order, styles):
    """Every frame with a full history: targets V, pasts (oldest first), one-hot labels."""
    v, past, y = [], [], []
    names = list(data.sequence_styles) if styles else [None] * len(data.sequences)
    for seq, style in zip(data.sequences, names):
        x = np.asarray(seq, dtype=np.float64)
        label = np.zeros(len(styles))
        if styles:
            label[styles.index(style)] = 1.0
        for t in range(order, len(x)):
            v.append(x[t])
            past.append(x[t - order:t].reshape(-1))
            y.append(label)
    return np.array(v), np.array(past), np.array(y)


def sigmoid(x):
    return 1.0 / (1.0 + np.exp(-x))


def parts(p, kind, past, y, d):
    """(a^, c(h)) of the mean-field step started at the previous frame, in double precision."""
    v0 = past[:, -d:]
    if kind == "crbm":
        ahat = p["a"] + past @ p["A"]
        h = sigmoid(p["b"] + past @ p["B"] + v0 @ p["W"])
        return ahat, h @ p["W"].T
    yz = (y @ p["R"]) @ p["Wz"]  # the release's sharing: Az = Bz = Wz
    ahat = p["a"] + ((past @ p["Ap"]) * yz) @ p["Av"].T
    if "A" in p:
        ahat = ahat + past @ p["A"]
    h = sigmoid(p["b"] + ((past @ p["Bp"]) * yz) @ p["Bh"].T + ((v0 @ p["Wv"]) * yz) @ p["Wh"].T)
    return ahat, ((h @ p["Wh"]) * yz) @ p["Wv"].T


def error(pred, truth):
    return float(np.mean(np.sum((pred - truth) ** 2, axis=1)))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("model")
    for part in ("train", "validate", "test"):
        ap.add_argument("--" + part, nargs="+", required=True)
        ap.add_argument("--" + part + "-variable", default="")
    ap.add_argument("--scales", default="0,0.1,0.2,0.3,0.4,0.5,0.6,0.7,0.8,0.9,1")
    args = ap.parse_args()

    model = crbm.load(args.model)
    kind = "crbm" if "W" in model.parameters() else "fcrbm"
    sharing = model.hyperparameters.get("sharing", "style")
    if kind == "fcrbm" and sharing != "style":
        sys.exit("readout.py: only the release's factor sharing (style) is written here, not " + sharing)
    p = {k: np.asarray(v, dtype=np.float64) for k, v in model.parameters().items()}
    order = int(model.hyperparameters["order"])
    styles = list(model.styles)
    sets = {}
    for part in ("train", "validate", "test"):
        # BVH takes go through the model's pipeline; feature files (MIT) are used as they are.
        like = {"like": model} if model.pipeline is not None else {}
        data = crbm.load_data(getattr(args, part), variable=getattr(args, part + "_variable"),
                              **like)
        v, past, y = frames_of(data, order, styles)
        ahat, contribution = parts(p, kind, past, y, v.shape[1])
        sets[part] = (data, v, np.hstack([np.ones((len(v), 1)), past]), ahat, contribution)

    # The check: this script's mean-field prediction is crbm's (same frames, same predictor).
    data, v, x, ahat, c = sets["validate"]
    own = error(ahat + c, v)
    report = model.predict(data, chains=1)
    theirs = [r for r in report["results"] if "mean-field" in r["predictor"]][0]["mean_sum_squared"]
    print(f"validation, the model's mean-field step: {own:.4f} here, {theirs:.4f} by crbm predict")
    if abs(own - theirs) > 1e-3 * max(1.0, theirs):
        sys.exit("readout.py: the NumPy prediction does not match crbm's; the figures would mean nothing")

    _, vt, xt, _, ct = sets["train"]
    gram = xt.T @ xt
    print(f"frames: train {len(vt)}, validate {len(v)}, test {len(sets['test'][1])}")
    print("scale s   train     validate  test      (s = 0: AR(n) least squares; s = 1: the model's hiddens, directed part refit)")
    best = None
    for s in [float(t) for t in args.scales.split(",")]:
        coef = np.linalg.solve(gram, xt.T @ (vt - s * ct))
        row = [error(xx @ coef + s * cc, vv) for _, vv, xx, _, cc in
               (sets["train"], sets["validate"], sets["test"])]
        print(f"{s:7.2f}   {row[0]:8.4f}  {row[1]:8.4f}  {row[2]:8.4f}")
        if best is None or row[1] < best[1][1]:
            best = (s, row)
    _, vv, _, ah, cc = sets["test"]
    print(f"chosen on validation: s = {best[0]:.2f}; test {best[1][2]:.4f} against AR(n) "
          f"(s = 0) and the model's own mean-field step {error(ah + cc, vv):.4f}")


if __name__ == "__main__":
    try:
        main()
    except (crbm.Error, OSError) as e:  # a missing or malformed file: one line, no traceback
        sys.exit(f"readout.py: error: {e}")
