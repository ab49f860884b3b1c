# The shared bandai2 takes on the CPU (marked `data`: skipped where the data is absent): labelled
# loading as the CLI does it, training, generation of every style, prediction on held-out takes.
import glob
import os

import numpy as np
import pytest

import crbm

pytestmark = pytest.mark.data


def takes(root, number):
    return sorted(glob.glob(os.path.join(root, "bandai2-walk", "dataset-2_walk_*_%03d.bvh" % number)))


def test_bandai2_train_generate_predict(shared_data, tmp_path, cli):
    train = crbm.load_data(takes(shared_data, 1) + takes(shared_data, 2))
    assert len(train.styles) == 7 and train.pipeline.downsample == 1 and len(train) == 14
    model = crbm.train(train, preset="quick", epochs=3, backend="cpu", progress=False)
    assert model.styles == train.styles and abs(model.frame_time - 1 / 30) < 1e-6
    for style in model.styles:
        walk = model.generate(60, style=style)
        assert walk.frames == 60 and np.all(np.isfinite(walk.values))
    held_out = crbm.load_data(takes(shared_data, 5), like=model)
    report = model.predict(held_out, chains=2)
    assert report["dims"] == model.frame_dim and report["frames"] > 100
    path = tmp_path / "bandai2.crbm"
    model.save(path)
    assert report == cli.json("predict", path, "--data", *takes(shared_data, 5), "--chains", 2)
