# Models from Python on the test's backend: constructors, files shared with the CLI, generation
# with the CLI's numbers, streaming, prediction and evaluation equal to the CLI's JSON.
import json
import os

import numpy as np
import pytest

import crbm


@pytest.mark.parametrize("type_", crbm.model_types)
def test_constructors_have_the_cli_defaults(type_, backend_name):
    labels = 3 if type_ in ("style-crbm", "gated-crbm", "fcrbm") else 0
    m = crbm.Model(type_, visible=12, labels=labels, backend=backend_name)
    assert m.type == type_ and m.frame_dim == 12 and m.label_dim == labels
    h = m.hyperparameters
    if type_ == "fcrbm":
        assert h["hidden"] == "600" and h["order"] == "12" and h["style_features"] == "100"
    if type_ == "crbm":
        assert h["hidden"] == "150" and h["order"] == "3"
    if type_ == "cdbn":
        assert h["layers"] == "2" and h["layer1.hidden"] == "150"
    assert all(a.dtype == np.float32 and a.ndim == 2 for a in m.parameters().values())


def test_constructor_errors(backend_name):
    with pytest.raises(crbm.InvalidArgument, match="is not one of"):
        crbm.Model("lstm", visible=4, backend=backend_name)
    with pytest.raises(crbm.InvalidArgument, match="'factors' is not one of a crbm's"):
        crbm.Model("crbm", visible=4, factors=3, backend=backend_name)
    m = crbm.Model("crbm", visible=4, hidden=7, order=2, backend=backend_name)
    assert m.parameters()["W"].shape in ((4, 7), (7, 4))


def test_model_files_python_to_cli(quick_model, tmp_path, cli):
    path = tmp_path / "py.crbm"
    quick_model.save(path)
    again = crbm.load(path, backend=quick_model.backend)
    for name, value in quick_model.parameters().items():
        np.testing.assert_array_equal(again.parameters()[name], value)
    assert again.styles == quick_model.styles and again.type == "fcrbm"
    out = tmp_path / "cli.bvh"
    cli("generate", path, "--frames", 20, "--style", quick_model.styles[1], "-o", out)
    assert crbm.read_bvh(out).frames == 20


def test_model_files_cli_to_python(gait_folder, tmp_path, cli, backend_name):
    path = tmp_path / "cli.crbm"
    cli("train", "--model", "crbm", "--data", gait_folder, "--hidden", 16, "--order", 2, "--epochs", 3, "-o", path)
    m = crbm.load(path, backend=backend_name)
    assert m.type == "crbm" and m.history_frames == 2 and m.info["epochs"] == "3"
    assert m.generate(10).frames == 10


def test_root_children_in_the_heading_frame(gait_folder, tmp_path, cli, backend_name):
    local = crbm.load_data([gait_folder])
    heading = crbm.load_data([gait_folder], root_children="heading")
    assert local.pipeline.root_children == "local" and heading.pipeline.root_children == "heading"
    # The built-in thighs swing about one axis of the body root, so their other two exponential-map
    # dimensions are constant and dropped; in the heading frame the root's sway enters them.
    assert "LeftUpperLeg.ey" in heading.pipeline.names and "LeftUpperLeg.ey" not in local.pipeline.names
    assert heading.pipeline.to_features(heading.motions[0]).shape[1] == heading.pipeline.dim
    model = crbm.train(heading, "crbm", hidden=16, order=2, epochs=2, backend=backend_name, progress=False)
    assert model.info["root_children"] == "heading" and model.pipeline.root_children == "heading"
    path = tmp_path / "heading.crbm"
    crbm.save(model, path)
    assert crbm.load(path).pipeline.root_children == "heading"
    clip = model.generate(20, seed=3)
    assert np.isfinite(clip.values).all()
    ours = cli.json("train", "--model", "crbm", "--data", gait_folder, "--hidden", 16, "--order", 2, "--epochs", 2,
                    "--root-children", "heading", "-o", tmp_path / "cli.crbm")
    assert crbm.load(tmp_path / "cli.crbm").pipeline.root_children == "heading", ours
    with pytest.raises(ValueError, match="root_children': 'sideways' is not local or heading"):
        crbm.load_data([gait_folder], root_children="sideways")
    with pytest.raises(crbm.InvalidArgument, match="its frame for the body root's children holds"):
        crbm.load_data([gait_folder], like=model, root_children="heading")


def test_root_velocity_of_the_feet(gait_folder, tmp_path, cli, backend_name):
    root = crbm.load_data([gait_folder])
    foot = crbm.load_data([gait_folder], root_velocity="foot")
    assert root.pipeline.root_velocity == "root" and foot.pipeline.root_velocity == "foot"
    # Only the two ground velocity features differ: the pose features are the same numbers.
    assert foot.pipeline.names == root.pipeline.names
    fr, ff = root.pipeline.to_features(root.motions[0]), foot.pipeline.to_features(foot.motions[0])
    moving = [i for i, n in enumerate(root.pipeline.names) if n.endswith((".forward", ".lateral"))]
    assert len(moving) == 2
    still = [i for i in range(root.pipeline.dim) if i not in moving]
    np.testing.assert_array_equal(fr[:, still], ff[:, still])
    assert np.abs(fr[:, moving] - ff[:, moving]).max() > 0.1
    # The way back gives the take again, from the same origin (the root's).
    clip = foot.motions[0]
    assert foot.pipeline.origin(clip) == root.pipeline.origin(clip)
    back = foot.pipeline.from_features(ff, foot.pipeline.origin(clip), clip.frame_time)
    turn = (back.values - clip.values + 180) % 360 - 180  # rotations equal up to whole turns
    assert np.abs(turn).max() < 1e-2
    model = crbm.train(foot, "crbm", hidden=16, order=2, epochs=2, backend=backend_name, progress=False)
    assert model.info["root_velocity"] == "foot" and model.pipeline.root_velocity == "foot"
    assert "root_velocity" not in crbm.train(root, "crbm", hidden=16, order=2, epochs=1, backend=backend_name,
                                             progress=False).info
    path = tmp_path / "foot.crbm"
    crbm.save(model, path)
    assert crbm.load(path, backend=backend_name).pipeline.root_velocity == "foot"
    assert np.isfinite(model.generate(20, seed=3).values).all()
    cli("train", "--model", "crbm", "--data", gait_folder, "--hidden", 16, "--order", 2, "--epochs", 2,
        "--root-velocity", "foot", "-o", tmp_path / "cli.crbm")
    assert crbm.load(tmp_path / "cli.crbm").pipeline.root_velocity == "foot"
    with pytest.raises(ValueError, match="not one of: root, foot"):
        crbm.load_data([gait_folder], root_velocity="feet")
    with pytest.raises(crbm.InvalidArgument, match="its root velocity holds"):
        crbm.load_data([gait_folder], like=model, root_velocity="foot")
    clips = crbm.dataset(foot.motions, foot.sequence_styles, root_velocity="foot")
    np.testing.assert_array_equal(clips.pipeline.to_features(foot.motions[2]), foot.pipeline.to_features(foot.motions[2]))


def test_kinematic_feature_scale(gait_folder, tmp_path, cli, backend_name):
    unit = crbm.load_data([gait_folder])
    kin = crbm.load_data([gait_folder], feature_scale="kinematic")
    assert unit.pipeline.feature_scale == "unit" and kin.pipeline.feature_scale == "kinematic"
    # The same features, each z-score times its weight: a thigh's weighs more than a foot's.
    names = kin.pipeline.names
    assert names == unit.pipeline.names
    fu = np.concatenate([unit.pipeline.to_features(m) for m in unit.motions])
    fk = np.concatenate([kin.pipeline.to_features(m) for m in kin.motions])
    weight = {n: np.std(fk[:, i]) / np.std(fu[:, i]) for i, n in enumerate(names)}
    thigh = max(w for n, w in weight.items() if n.startswith("LeftUpperLeg."))
    foot = max(w for n, w in weight.items() if n.startswith("LeftFoot."))
    assert thigh > 2 * foot
    model = crbm.train(kin, "crbm", hidden=16, order=2, epochs=2, backend=backend_name, progress=False)
    assert model.info["feature_scale"] == "kinematic" and model.pipeline.feature_scale == "kinematic"
    assert "feature_scale" not in crbm.train(unit, "crbm", hidden=16, order=2, epochs=1, backend=backend_name,
                                             progress=False).info
    path = tmp_path / "kinematic.crbm"
    crbm.save(model, path)
    again = crbm.load(path, backend=backend_name)
    assert again.pipeline.feature_scale == "kinematic"
    np.testing.assert_array_equal(again.pipeline.to_features(kin.motions[1]), kin.pipeline.to_features(kin.motions[1]))
    assert np.isfinite(again.generate(20, seed=3).values).all()
    cli("train", "--model", "crbm", "--data", gait_folder, "--hidden", 16, "--order", 2, "--epochs", 2,
        "--feature-scale", "kinematic", "-o", tmp_path / "cli.crbm")
    assert crbm.load(tmp_path / "cli.crbm").info["feature_scale"] == "kinematic"
    with pytest.raises(ValueError, match="not one of: unit, kinematic"):
        crbm.load_data([gait_folder], feature_scale="joint")
    # Clips in memory take the same choice.
    clips = crbm.dataset(kin.motions, kin.sequence_styles, feature_scale="kinematic")
    np.testing.assert_array_equal(clips.pipeline.to_features(kin.motions[2]), kin.pipeline.to_features(kin.motions[2]))
    with pytest.raises(crbm.InvalidArgument, match="its feature scale holds"):
        crbm.load_data([gait_folder], like=model, feature_scale="kinematic")


def test_smoothing_matches_the_cli(gait_folder, tmp_path, cli, backend_name):
    take = os.path.join(gait_folder, "synthetic_normal_1.bvh")
    cli("data", "smooth", take, "-o", tmp_path / "s.bvh", "--sigma", 0.05)
    ours = crbm.smooth(crbm.read_bvh(take), 0.05)
    np.testing.assert_allclose(ours.values, crbm.read_bvh(tmp_path / "s.bvh").values, atol=1e-6)
    assert crbm.smooth(crbm.read_bvh(take), 0).values.tolist() == crbm.read_bvh(take).values.tolist()
    with pytest.raises(crbm.InvalidArgument, match="must be finite and >= 0 seconds"):
        crbm.smooth(ours, -1)
    # load_data(smooth_data=) smooths every take before the pipeline is fitted; the model records it.
    data = crbm.load_data([gait_folder], smooth_data=0.05)
    first = sorted(p for p in os.listdir(gait_folder) if p.endswith(".bvh"))[0]
    np.testing.assert_allclose(data.motions[0].values,
                               crbm.smooth(crbm.read_bvh(os.path.join(gait_folder, first)), 0.05).values, atol=1e-9)
    model = crbm.train(data, "crbm", hidden=16, order=2, epochs=2, backend=backend_name, progress=False)
    assert model.info["smooth_data"] == "0.05"


def test_generation_matches_the_cli(quick_model, tmp_path, cli):
    path = tmp_path / "m.crbm"
    quick_model.save(path)
    style = quick_model.styles[2]
    csv = tmp_path / "f.csv"
    cli("generate", path, "--frames", 25, "--style", style, "--seed", 7, "--features", csv)
    theirs = np.loadtxt(csv, delimiter=",", dtype=np.float32)
    ours = quick_model.generate_features(25, style=style, seed=7)
    assert ours.shape == (1, 25, quick_model.frame_dim)
    np.testing.assert_allclose(ours[0], theirs, rtol=1e-6, atol=1e-6)
    bvh = tmp_path / "g.bvh"
    cli("generate", path, "--frames", 25, "--style", style, "--seed", 7, "-o", bvh)
    np.testing.assert_allclose(quick_model.generate(25, style=style, seed=7).values, crbm.read_bvh(bvh).values, atol=1e-6)


def test_styles_blends_transitions(quick_model):
    s = quick_model.styles
    labels = quick_model.labels(50, transition=[(s[0], 0), (s[1], 30)], crossfade=10)
    assert labels.shape == (50, len(s))
    np.testing.assert_allclose(labels[0], np.eye(len(s))[0])
    np.testing.assert_allclose(labels[-1], np.eye(len(s))[1])
    assert 0 < labels[25, 1] < 1
    blend = quick_model.labels(3, blend={s[0]: 1, s[2]: 1})
    np.testing.assert_allclose(blend[0, [0, 2]], [0.5, 0.5])
    clips = quick_model.generate(30, blend={s[0]: 0.5, s[2]: 0.5}, streams=3, seed=2)
    assert len(clips) == 3 and all(c.frames == 30 for c in clips)
    assert not np.allclose(clips[0].values, clips[1].values)  # independent streams
    raw = quick_model.generate(10, labels=np.full(len(s), 0.2))
    assert raw.frames == 10
    with pytest.raises(crbm.InvalidArgument, match="unknown style 'hopping'"):
        quick_model.generate(10, style="hopping")
    with pytest.raises(ValueError, match="give one of"):
        quick_model.generate(10, style=s[0], blend={s[1]: 1})
    with pytest.raises(ValueError, match="labels must be %d numbers" % len(s)):
        quick_model.generate(10, labels=[1, 2])


def test_init_continues_a_clip(quick_model, gaits):
    clip = gaits.motions[0]
    out = quick_model.generate(20, style=quick_model.styles[0], init=clip, prepend=True)
    assert out.frames == clip.frames + 20
    np.testing.assert_allclose(out.values[: clip.frames], clip.values, atol=1e-6)
    history = quick_model.seeds[quick_model.styles[1]]
    assert history.shape == (quick_model.history_frames, quick_model.frame_dim)
    assert quick_model.generate(5, init=history).frames == 5
    with pytest.raises(ValueError, match=r"init must have shape \(%d, %d\)" % history.shape):
        quick_model.generate(5, init=history[:2])


def test_stream_matches_batch_generation(quick_model):
    style = quick_model.styles[1]
    s = quick_model.stream(seed=3, style=style)
    frames = [s.step() for _ in range(12)]
    assert s.frames == 12 and frames[0].shape == (quick_model.pipeline.skeleton.channel_count,)
    batch = quick_model.generate(12, style=style, seed=3)
    np.testing.assert_allclose(np.stack(frames), batch.values, atol=1e-6)
    np.testing.assert_allclose(s.motion.values, batch.values, atol=1e-6)
    s.step(quick_model.styles[0])
    s.step({quick_model.styles[0]: 0.3, quick_model.styles[2]: 0.7})
    assert s.features.shape == (quick_model.frame_dim,)


def test_prediction_matches_the_cli(quick_model, gait_folder, tmp_path, cli):
    path = tmp_path / "m.crbm"
    quick_model.save(path)
    data = crbm.load_data([gait_folder], like=quick_model)
    ours = quick_model.predict(data, chains=3)
    theirs = cli.json("predict", path, "--data", gait_folder, "--chains", 3)
    assert ours == theirs
    assert [r["predictor"] for r in ours["results"]][:2] == ["previous frame", theirs["results"][1]["predictor"]]
    # Each dimension named by the model's pipeline, and each row's error per dimension, whose
    # squares add up to its summed error (to the JSON's six decimals).
    assert len(ours["features"]) == ours["dims"] == quick_model.frame_dim
    assert len(set(ours["features"])) == ours["dims"]
    for r in ours["results"]:
        assert len(r["rms_per_dim"]) == ours["dims"]
        assert sum(v * v for v in r["rms_per_dim"]) == pytest.approx(r["mean_sum_squared"], rel=1e-4, abs=1e-5)


def test_evaluation_matches_the_cli(quick_model, gait_folder, tmp_path, cli):
    gen = tmp_path / "gen"
    gen.mkdir()
    for style in quick_model.styles[:3]:
        crbm.write_bvh(gen / (style + ".bvh"), quick_model.generate(90, style=style))
    a, b = quick_model.styles[:2]
    crbm.write_bvh(gen / f"blend_{a}_{b}.bvh", quick_model.generate(90, blend={a: 0.5, b: 0.5}))
    ours = crbm.evaluate([gen], [gait_folder], html=tmp_path / "q.html")
    theirs = cli.json("evaluate", gen, "--reference", gait_folder)
    assert ours == theirs and len(ours["styles"]) == 3
    # The blend's styles were generated alone too: its positions between them are there.
    (blend,) = ours["blends"]
    assert (blend["a"], blend["b"]) == (a, b)
    assert {"own_speed_position", "own_pose_position"} <= blend.keys()
    # The verdict over everything: every target met only when no style, blend or transition misses.
    t = ours["targets"]
    assert t["blends_missed"] == ([] if blend["between"] else [blend["clip"]])
    assert t["transitions_missed"] == []
    assert t["all_met"] == (not t["missed"] and blend["between"])
    assert (tmp_path / "q.html").read_text().lower().startswith("<!doctype html>")
    # The stride rate and the ground level count when asked for, as `--target-strides` and
    # `--target-level-drift` do: a style meets them only when its measure stays within the bound
    # (and no page is written without html=).
    for target, bound, measure in (("strides", 0.25, "stride_error"), ("level_drift", 0.5, "level_drift")):
        strict = crbm.evaluate([gen], [gait_folder], **{"target_" + target: bound})
        option = "--target-" + target.replace("_", "-")
        assert strict == cli.json("evaluate", gen, "--reference", gait_folder, option, bound)
        assert t[target] == 0 and strict["targets"][target] == bound
        assert set(strict["targets"]["missed"]) >= set(t["missed"])
        for s in strict["styles"]:
            if s["style"] in strict["targets"]["met"]:
                assert abs(s[measure]) <= bound
        with pytest.raises(crbm.InvalidArgument, match="strides and level drift at least 0"):
            crbm.evaluate([gen], [gait_folder], **{"target_" + target: -1})


def test_viewer(quick_model, tmp_path):
    walk = quick_model.generate(30, style=quick_model.styles[0])
    labels = quick_model.labels(30, style=quick_model.styles[0])
    crbm.write_viewer(tmp_path / "v.html", [("walk", walk), ("labelled", walk, quick_model.styles, labels)], "test")
    assert "walk" in (tmp_path / "v.html").read_text()
    with pytest.raises(ValueError, match="each clip is"):
        crbm.write_viewer(tmp_path / "w.html", [("walk",)])


def test_two_threads_share_a_backend(quick_model):
    import threading
    style = quick_model.styles[3]
    expected = quick_model.generate_features(40, style=style, seed=5)
    results = [None] * 4

    def work(i):
        results[i] = quick_model.generate_features(40, style=style, seed=5)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for r in results:
        np.testing.assert_array_equal(r, expected)


def test_stream_keeps_the_last_frames(quick_model):
    s = quick_model.stream(seed=3, style=quick_model.styles[1], keep=5)
    frames = [s.step() for _ in range(12)]
    assert s.motion.frames == 5
    np.testing.assert_allclose(s.motion.values, np.stack(frames[-5:]), atol=1e-6)
    with pytest.raises(ValueError, match="keep"):
        quick_model.stream(keep=-1)
