#!/usr/bin/env python3
"""An FCRBM's mean-field prediction trained on its own error: a test of issue 18's last remedy.

Starting from a CD-trained FCRBM (the release's factor sharing), every parameter is moved by
minibatch gradient descent with momentum on the one-step prediction error of the mean-field step
crbm predict runs (from the previous frame: h = P(h | v = previous frame, past, labels), then
v^ = E[v | h, past, labels]), in double precision in NumPy, and the error is printed per epoch on
the training, validation and test data. An experiment, not a training mode of crbm (docs/quality.md
says what it showed); bench/readout.py shares its data handling.

    PYTHONPATH=build/python python3 bench/finetune_prediction.py MODEL.crbm --train F... \\
        --validate F... --test F... [--rate 1e-3] [--epochs 8] [--batch 100] [--seed 1]
"""
import argparse
import os
import sys

import numpy as np

import crbm

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from readout import error, frames_of, sigmoid  # noqa: E402


def forward(p, past, y, d):
    """v^ and what the gradient needs."""
    v0 = past[:, -d:]
    z = y @ p["R"]
    yz = z @ p["Wz"]  # shared as Az and Bz
    pa, pb, vw = past @ p["Ap"], past @ p["Bp"], v0 @ p["Wv"]
    h = sigmoid(p["b"] + (pb * yz) @ p["Bh"].T + (vw * yz) @ p["Wh"].T)
    hw = h @ p["Wh"]
    vhat = p["a"] + (pa * yz) @ p["Av"].T + (hw * yz) @ p["Wv"].T
    return vhat, (z, yz, pa, pb, vw, h, hw, v0)


def gradient(p, v, past, y):
    """d(mean over rows of |v^ - v|^2) / d(every parameter)."""
    vhat, (z, yz, pa, pb, vw, h, hw, v0) = forward(p, past, y, v.shape[1])
    e = 2.0 * (vhat - v) / len(v)
    g = {"a": e.sum(0, keepdims=True), "Av": e.T @ (pa * yz), "Wv": e.T @ (hw * yz)}
    ea = e @ p["Av"]
    g["Ap"] = past.T @ (ea * yz)
    dyz = ea * pa
    g1 = e @ p["Wv"]
    g["Wh"] = h.T @ (g1 * yz)
    dyz += g1 * hw
    du = ((g1 * yz) @ p["Wh"].T) * h * (1.0 - h)
    g["b"] = du.sum(0, keepdims=True)
    g["Bh"] = du.T @ (pb * yz)
    db = du @ p["Bh"]
    g["Bp"] = past.T @ (db * yz)
    dyz += db * pb
    g["Wh"] += du.T @ (vw * yz)
    dw = du @ p["Wh"]
    g["Wv"] += v0.T @ (dw * yz)
    dyz += dw * vw
    g["Wz"] = z.T @ dyz
    g["R"] = y.T @ (dyz @ p["Wz"].T)
    return g


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("model")
    for part in ("train", "validate", "test"):
        ap.add_argument("--" + part, nargs="+", required=True)
    ap.add_argument("--rate", type=float, default=1e-3)
    ap.add_argument("--epochs", type=int, default=8)
    ap.add_argument("--batch", type=int, default=100)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    model = crbm.load(args.model)
    p = {k: np.asarray(v, dtype=np.float64) for k, v in model.parameters().items()}
    if "W" in p or "A" in p or model.hyperparameters.get("sharing", "style") != "style":
        sys.exit("finetune_prediction.py: an FCRBM with the release's sharing and no linear term only")
    order, styles = int(model.hyperparameters["order"]), list(model.styles)
    like = {"like": model} if model.pipeline is not None else {}  # feature files as they are
    sets = {part: frames_of(crbm.load_data(getattr(args, part), **like), order, styles)
            for part in ("train", "validate", "test")}
    score = lambda part: error(forward(p, sets[part][1], sets[part][2], sets[part][0].shape[1])[0],
                               sets[part][0])
    print(f"epoch 0: train {score('train'):.4f}  validate {score('validate'):.4f}  test {score('test'):.4f}")
    v, past, y = sets["train"]
    velocity = {k: np.zeros_like(x) for k, x in p.items()}
    rng = np.random.default_rng(args.seed)
    best = None
    for epoch in range(1, args.epochs + 1):
        order_ = rng.permutation(len(v))
        for i in range(0, len(order_), args.batch):
            rows = order_[i:i + args.batch]
            g = gradient(p, v[rows], past[rows], y[rows])
            for k in p:
                velocity[k] = 0.9 * velocity[k] - args.rate * g[k]
                p[k] += velocity[k]
        row = (score("train"), score("validate"), score("test"))
        print(f"epoch {epoch}: train {row[0]:.4f}  validate {row[1]:.4f}  test {row[2]:.4f}", flush=True)
        if best is None or row[1] < best[1][1]:
            best = (epoch, row)
    print(f"best on validation: epoch {best[0]}, validate {best[1][1]:.4f}, test {best[1][2]:.4f}")


if __name__ == "__main__":
    try:
        main()
    except (crbm.Error, OSError) as e:  # a missing or malformed file: one line, no traceback
        sys.exit(f"finetune_prediction.py: error: {e}")
