# Training from Python: the iterator and the callback, checkpoints and resume, validation, the GIL
# released while the device works, and Ctrl-C stopping after the current epoch.
import inspect
import os
import re
import signal
import subprocess
import sys
import textwrap
import threading
import time
import warnings

import numpy as np
import pytest

import crbm

SMALL = dict(hidden=24, order=3, factors=8, style_features=6, cd_steps=2, batch_size=50)
SMALL_DBN = {"layer1.hidden": 20, "layer1.order": 2, "layer2.hidden": 10, "layer2.order": 2}


def test_iterator_reports_every_epoch(gaits, backend_name):
    run = crbm.Training(gaits, "fcrbm", epochs=3, backend=backend_name, **SMALL)
    reports = list(run)
    assert [r.epoch for r in reports] == [1, 2, 3] and run.finished and run.epoch == 3
    assert all(r.epochs == 3 and r.stage == "fcrbm" and np.isfinite(r.reconstruction_error) for r in reports)
    assert reports[-1]["elapsed_seconds"] >= reports[0].elapsed_seconds
    model = run.finish()
    assert model.info["epochs"] == "3" and set(model.seeds) == set(gaits.styles)
    with pytest.raises(crbm.InvalidArgument, match="finish"):
        run.finish()


def test_callback_stops(gaits, backend_name):
    seen = []
    model = crbm.train(gaits, "crbm", epochs=50, hidden=16, backend=backend_name, progress=False,
                       callback=lambda r: seen.append(r.epoch) or r.epoch < 4)
    assert seen == [1, 2, 3, 4] and model.info["epochs"] == "4"


def test_resume_continues_exactly(gaits, tmp_path, backend_name):
    whole = crbm.train(gaits, "fcrbm", epochs=4, backend=backend_name, progress=False, **SMALL)
    ckpt = tmp_path / "half.ckpt"
    first = crbm.Training(gaits, "fcrbm", epochs=4, backend=backend_name, checkpoint=ckpt, checkpoint_every=2, **SMALL)
    for r in first:
        if r.epoch == 2:
            assert r.checkpointed
            break
    resumed = crbm.train(gaits, "fcrbm", epochs=4, backend=backend_name, resume=ckpt, progress=False, **SMALL)
    for name, value in whole.parameters().items():
        np.testing.assert_allclose(resumed.parameters()[name], value, rtol=1e-5, atol=1e-6)


def test_parameter_averaging(gaits, tmp_path, backend_name):
    last = crbm.train(gaits, "fcrbm", epochs=4, backend=backend_name, progress=False, **SMALL)
    reports = []
    averaged = crbm.train(gaits, "fcrbm", epochs=4, average_epochs=2, backend=backend_name, progress=False,
                          callback=reports.append, **SMALL)
    assert [r.averaged_steps > 0 for r in reports] == [False, False, False, True]
    assert averaged.info["averaged_steps"] == str(reports[-1].averaged_steps)
    assert averaged.info["average_epochs"] == "2" and "averaged_steps" not in last.info
    assert any(not np.allclose(averaged.parameters()[n], v) for n, v in last.parameters().items())
    # Stopped inside the window and resumed: the running mean is in the checkpoint.
    ckpt = tmp_path / "inside.ckpt"
    first = crbm.Training(gaits, "fcrbm", epochs=4, average_epochs=2, backend=backend_name, checkpoint=ckpt,
                          checkpoint_every=3, **SMALL)
    for r in first:
        if r.epoch == 3:
            break
    resumed = crbm.train(gaits, "fcrbm", epochs=4, average_epochs=2, backend=backend_name, resume=ckpt,
                         progress=False, **SMALL)
    for name, value in averaged.parameters().items():
        np.testing.assert_allclose(resumed.parameters()[name], value, rtol=1e-5, atol=1e-6)
    with pytest.raises(crbm.InvalidArgument, match="average epochs must be in"):
        crbm.train(gaits, "fcrbm", epochs=2, average_epochs=3, backend=backend_name, **SMALL)


def test_root_past_noise(gaits, backend_name):
    base = crbm.train(gaits, "fcrbm", epochs=2, past_noise=0.4, backend=backend_name, progress=False, **SMALL)
    same = crbm.train(gaits, "fcrbm", epochs=2, past_noise=0.4, root_past_noise=0.4, backend=backend_name,
                      progress=False, **SMALL)
    louder = crbm.train(gaits, "fcrbm", epochs=2, past_noise=0.4, root_past_noise=1.5, backend=backend_name,
                        progress=False, **SMALL)
    assert louder.info["root_past_noise"] == "1.5" and "root_past_noise" not in base.info
    assert base.info["past_noise"] == louder.info["past_noise"] == "0.4"  # the others' noise
    for name, value in base.parameters().items():  # the root's noise equal to the others': as before
        np.testing.assert_allclose(same.parameters()[name], value, rtol=1e-5, atol=1e-6)
    assert any(not np.allclose(louder.parameters()[n], v) for n, v in base.parameters().items())
    with pytest.raises(ValueError, match="root's past noise must be finite and >= 0"):
        crbm.train(gaits, "fcrbm", epochs=1, root_past_noise=-0.5, backend=backend_name, **SMALL)
    dbn = crbm.train(gaits, "cdbn", epochs=1, root_past_noise=1.0, backend=backend_name, progress=False,
                     hyperparameters=SMALL_DBN)  # its first layer takes it
    assert dbn.info["root_past_noise"] == "1"


def test_root_level_noise(gaits, backend_name):
    base = crbm.train(gaits, "fcrbm", epochs=2, past_noise=0.4, backend=backend_name, progress=False, **SMALL)
    zero = crbm.train(gaits, "fcrbm", epochs=2, past_noise=0.4, root_level_noise=0.0, backend=backend_name,
                      progress=False, **SMALL)
    level = crbm.train(gaits, "fcrbm", epochs=2, past_noise=0.4, root_level_noise=0.3, backend=backend_name,
                       progress=False, **SMALL)
    assert level.info["root_level_noise"] == "0.3" and "root_level_noise" not in base.info
    for name, value in base.parameters().items():  # no level noise draws nothing: as before, bit for bit
        np.testing.assert_array_equal(zero.parameters()[name], value)
    assert any(not np.allclose(level.parameters()[n], v) for n, v in base.parameters().items())
    with pytest.raises(ValueError, match="root's level noise must be finite and >= 0"):
        crbm.train(gaits, "fcrbm", epochs=1, root_level_noise=-0.5, backend=backend_name, **SMALL)
    dbn = crbm.train(gaits, "cdbn", epochs=1, root_level_noise=0.3, backend=backend_name, progress=False,
                     hyperparameters=SMALL_DBN)
    assert dbn.info["root_level_noise"] == "0.3"


def test_blend_takes(gaits, backend_name):
    """Blends of two styles' takes: one per pair of styles, their frames trained after the takes'."""
    base_reports, reports = [], []
    base = crbm.train(gaits, "fcrbm", epochs=2, backend=backend_name, progress=False,
                      callback=base_reports.append, **SMALL)
    blended = crbm.train(gaits, "fcrbm", epochs=2, blend_takes=True, backend=backend_name, progress=False,
                         callback=reports.append, **SMALL)
    count, frames = map(int, re.fullmatch(r"(\d+) sequences, (\d+) frames", blended.info["blend_takes"]).groups())
    styles = len(gaits.styles)
    assert count == styles * (styles - 1) // 2 and "blend_takes" not in base.info
    # The same blends, as the dataset gives them: halfway labels on the named takes' styles.
    blends = gaits.blends()
    assert len(blends) == count and sum(len(f) for _, f, _ in blends) == frames
    style_of = dict(zip(gaits.takes, gaits.sequence_styles))
    for name, features, labels in blends:
        a, b = name[len("blend "):].split(" + ")
        assert features.shape == (len(labels), gaits.dim) and labels.shape[1] == styles
        expected = np.zeros(styles, dtype=np.float32)
        expected[[gaits.styles.index(style_of[a]), gaits.styles.index(style_of[b])]] = 0.5
        np.testing.assert_array_equal(labels, np.tile(expected, (len(labels), 1)))
    # Each blend trains its frames that have the model's history (order 3), once.
    assert reports[0]["frames"] == base_reports[0]["frames"] + frames - count * SMALL["order"]
    assert any(not np.allclose(blended.parameters()[n], v) for n, v in base.parameters().items())
    again = crbm.train(gaits, "fcrbm", epochs=2, blend_takes=True, backend=backend_name, progress=False, **SMALL)
    for name, value in blended.parameters().items():  # one seed, one run
        np.testing.assert_array_equal(again.parameters()[name], value)
    with pytest.raises(crbm.InvalidArgument, match=r"need a model with style labels .*, not crbm"):
        crbm.train(gaits, "crbm", epochs=1, hidden=16, blend_takes=True, backend=backend_name, progress=False)


def test_blend_takes_resume(gaits, tmp_path, backend_name):
    """A run with blends resumes exactly with them; resuming it without them, or a run without them with them, is refused."""
    whole = crbm.train(gaits, "fcrbm", epochs=4, blend_takes=True, backend=backend_name, progress=False, **SMALL)
    ckpt = tmp_path / "blended.ckpt"
    first = crbm.Training(gaits, "fcrbm", epochs=4, blend_takes=True, backend=backend_name, checkpoint=ckpt,
                          checkpoint_every=2, **SMALL)
    for r in first:
        if r.epoch == 2:
            assert r.checkpointed
            break
    resumed = crbm.train(gaits, "fcrbm", epochs=4, blend_takes=True, backend=backend_name, resume=ckpt,
                         progress=False, **SMALL)
    assert resumed.info["blend_takes"] == whole.info["blend_takes"]
    for name, value in whole.parameters().items():
        np.testing.assert_allclose(resumed.parameters()[name], value, rtol=1e-5, atol=1e-6)
    with pytest.raises(crbm.InvalidArgument,
                       match=r"blended.ckpt was trained with blended takes \(\d+ sequences, \d+ frames\): resume with blended takes too"):
        crbm.train(gaits, "fcrbm", epochs=4, backend=backend_name, resume=ckpt, progress=False, **SMALL)
    plain = tmp_path / "plain.ckpt"
    for _ in crbm.Training(gaits, "fcrbm", epochs=2, backend=backend_name, checkpoint=plain, checkpoint_every=1, **SMALL):
        pass
    with pytest.raises(crbm.InvalidArgument, match=r"plain.ckpt was trained without blended takes: resume without them"):
        crbm.train(gaits, "fcrbm", epochs=3, blend_takes=True, backend=backend_name, resume=plain, progress=False, **SMALL)


def test_rollout_levels(gaits, backend_name):
    """Extra rows from the model's own rollouts: from a fifth of the epochs, every twentieth (at least 1)."""
    reports = []
    base = crbm.train(gaits, "fcrbm", epochs=5, backend=backend_name, progress=False, **SMALL)
    rolled = crbm.train(gaits, "fcrbm", epochs=5, rollout_levels=6, backend=backend_name, progress=False,
                        callback=reports.append, **SMALL)
    assert rolled.info["rollout_levels"] == "6 frames, 0.2 of the rows, every 1 epochs from epoch 2"
    assert "rollout_levels" not in base.info
    assert [r["extra_rows"] for r in reports][0] == 0
    rows = round(0.2 * reports[0]["frames"])
    assert [r["extra_rows"] for r in reports][1:] == [rows] * 4
    assert any(not np.allclose(rolled.parameters()[n], v) for n, v in base.parameters().items())
    again = crbm.train(gaits, "fcrbm", epochs=5, rollout_levels=6, backend=backend_name, progress=False, **SMALL)
    for name, value in rolled.parameters().items():  # one seed, one run
        np.testing.assert_array_equal(again.parameters()[name], value)
    with pytest.raises(ValueError, match="rollout levels are not supported for cdbn"):
        crbm.train(gaits, "cdbn", epochs=1, rollout_levels=6, backend=backend_name, progress=False,
                   hyperparameters=SMALL_DBN)
    with pytest.raises(ValueError, match="the length must be >= 0 frames"):
        crbm.train(gaits, "fcrbm", epochs=1, rollout_levels=-1, backend=backend_name, **SMALL)
    # Fewer rollouts, refreshed less often: the count follows the fraction.
    fewer = []
    sparse = crbm.train(gaits, "fcrbm", epochs=5, rollout_levels=6, rollout_fraction=0.1, rollout_every=2,
                        backend=backend_name, progress=False, callback=fewer.append, **SMALL)
    assert sparse.info["rollout_levels"] == "6 frames, 0.1 of the rows, every 2 epochs from epoch 2"
    assert [r["extra_rows"] for r in fewer] == [0] + [round(0.1 * fewer[0]["frames"])] * 4
    with pytest.raises(ValueError, match="the fraction must be positive"):
        crbm.train(gaits, "fcrbm", epochs=1, rollout_levels=6, rollout_fraction=0, backend=backend_name, **SMALL)
    with pytest.raises(ValueError, match="every must be >= 1 epoch"):
        crbm.train(gaits, "fcrbm", epochs=1, rollout_levels=6, rollout_every=-1, backend=backend_name, **SMALL)


def test_validation_and_early_stop(gaits, backend_name):
    held_out = crbm.dataset(gaits.motions[:5], gaits.sequence_styles[:5])  # its own pipeline: refit below
    validation = crbm.load_data  # noqa: F841 (files not needed: map the clips through the model's pipeline)
    run = crbm.Training(gaits, "fcrbm", epochs=4, validate_every=2, backend=backend_name,
                        validation=gaits, early_stop=True, **SMALL)
    reports = list(run)
    assert [r.epoch for r in reports if r.validation is not None] == [2, 4]
    assert reports[-1].best_epoch in (2, 4)
    model = run.finish()
    assert model.info["validation_best_epoch"] in ("2", "4") and "2:" in model.info["validation_curve"]
    assert len(held_out) == 5
    with pytest.raises(crbm.InvalidArgument, match="held-out data"):
        crbm.Training(gaits, "fcrbm", epochs=2, early_stop=True, backend=backend_name, **SMALL)


def test_cdbn_trains_layer_by_layer(gaits, backend_name):
    run = crbm.Training(gaits, "cdbn", epochs=2, backend=backend_name,
                        hyperparameters={"layer1.hidden": 16, "layer2.hidden": 8})
    stages = [r.stage for r in run]
    assert stages == ["layer 1", "layer 1", "layer 2", "layer 2"]
    assert run.finish().generate(5).frames == 5


def test_bad_settings(gaits, backend_name):
    with pytest.raises(crbm.InvalidArgument, match="needs style labels"):
        crbm.train(crbm.dataset(gaits.motions[:2]), "fcrbm", epochs=1, backend=backend_name)
    with pytest.raises(ValueError, match="unknown training setting|chain"):
        crbm.train(gaits, "crbm", epochs=1, chain_start="middle", backend=backend_name)
    with pytest.raises(crbm.InvalidArgument, match="is not one of a fcrbm's"):
        crbm.train(gaits, "fcrbm", epochs=1, layers=3, backend=backend_name)
    # A misspelt training keyword is taken for a hyperparameter: the message names both kinds.
    with pytest.raises(crbm.InvalidArgument,
                       match=r"'epoch' is not one of a fcrbm's: .*hidden.*; crbm.train's own keywords: .*epochs"):
        crbm.train(gaits, "fcrbm", epoch=1, backend=backend_name)
    # The keywords it names are exactly crbm.train's and crbm.Training's (the native module lists
    # its wrapper's own by hand: this holds the two together).
    keywords = {p.name for f in (crbm.Training.__init__, crbm.train)
                for p in inspect.signature(f).parameters.values() if p.kind == p.KEYWORD_ONLY}
    with pytest.raises(crbm.InvalidArgument) as error:
        crbm.train(gaits, "fcrbm", epoch=1, backend=backend_name)
    named = str(error.value).split("crbm.train's own keywords: ")[1].split(", ")
    assert sorted(named) == sorted(keywords)
    with pytest.raises(TypeError, match="crbm.Dataset"):
        crbm.train([1, 2, 3], "crbm")


def test_the_gil_is_released_while_training(gaits, backend_name):
    ticks = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    run = crbm.Training(gaits, "fcrbm", epochs=1000, backend=backend_name, hidden=200, factors=60, cd_steps=10)
    thread = threading.Thread(target=count)
    thread.start()
    inside, during = 0.0, []
    while inside < 0.3:  # epochs until 0.3 s were spent inside the native call
        start = time.perf_counter()
        next(run)
        end = time.perf_counter()
        inside += end - start
        during += [t for t in list(ticks) if start < t < end]
    stop.set()
    thread.join()
    assert len(during) >= 30, "the other thread ran %d times during %.2f s of training" % (len(during), inside)


def test_ctrl_c_stops_after_the_epoch(tmp_path, backend_name):
    script = tmp_path / "train.py"
    ckpt = tmp_path / "run.ckpt"
    script.write_text(textwrap.dedent("""
        import sys, crbm
        data = crbm.synthetic_gaits(2, 240, 1)
        try:
            crbm.train(data, "fcrbm", epochs=100000, hidden=200, factors=60, cd_steps=10, backend=sys.argv[2],
                       checkpoint=sys.argv[1], progress=False,
                       callback=lambda r: print("epoch", r.epoch, flush=True))
        except KeyboardInterrupt as e:
            print("interrupted", e.model.info["epochs"], flush=True)
            sys.exit(3)
    """))
    p = subprocess.Popen([sys.executable, str(script), str(ckpt), backend_name], stdout=subprocess.PIPE, text=True)
    lines = []
    for line in p.stdout:
        lines.append(line.strip())
        if line.startswith("epoch 2"):
            p.send_signal(signal.SIGINT)
    assert p.wait(timeout=120) == 3, lines
    printed = int([x for x in lines if x.startswith("epoch")][-1].split()[1])
    # The epoch running when the signal came finishes (its report is not printed: the interrupt
    # comes first), and the model keeps it.
    kept = int(lines[-1].split()[1])
    assert lines[-1].startswith("interrupted") and kept in (printed, printed + 1), lines
    assert os.path.getsize(ckpt) > 0
    resumed = crbm.Training(crbm.synthetic_gaits(2, 240, 1), "fcrbm", epochs=kept + 1, resume=ckpt,
                            backend=backend_name, hidden=200, factors=60, cd_steps=10)
    assert resumed.epoch == kept and next(resumed).epoch == kept + 1


def test_divergence_repeats_at_half_the_rate(gaits, backend_name):
    tiny = dict(hidden=20, order=3, factors=10, style_features=5)
    with pytest.raises(crbm.TrainingDiverged, match=r"diverged in epoch \d+: "):
        crbm.train(gaits, "fcrbm", epochs=30, learning_rate_scale=200, divergence_retries=0,
                   backend=backend_name, progress=False, **tiny)
    # Just past stable, a run diverges and finishes at a lower rate (which rate's runs do depends
    # on the arithmetic: the first one saved is checked).
    saved = None
    for rate in (20, 25, 30, 35, 40, 50):
        run = crbm.Training(gaits, "fcrbm", epochs=30, learning_rate_scale=rate, backend=backend_name, **tiny)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                reports = list(run)
            except crbm.TrainingDiverged as e:
                assert "halved 3 times after divergences" in str(e)
                continue
        if any(r.repeats for r in reports):
            saved = (run.finish(), reports, caught, rate)
            break
    assert saved is not None, "no run was saved by the repeats"
    model, reports, caught, saved_rate = saved
    halved_at = model.info["rate_halved_at"].split(",")
    assert reports[-1].rate_halvings == len(halved_at) == sum(r.repeats for r in reports)
    went_back = [r.repeated_from for r in reports if r.repeats]  # the last time, per epoch
    assert all(str(e) in halved_at for e in went_back)
    assert all(r.repeated_from == max(1, r.epoch - 1) for r in reports if r.repeats)
    messages = [str(w.message) for w in caught if issubclass(w.category, RuntimeWarning)]
    assert len(messages) == sum(1 for r in reports if r.repeats)
    assert all("diverged (NaN or Inf): training went back to the start of epoch" in m and
               "and on from there at half the learning rate" in m for m in messages)
    assert all(np.isfinite(v).all() for v in model.parameters().values())
    with pytest.raises(ValueError, match="divergence retries must be >= 0"):
        crbm.train(gaits, "fcrbm", epochs=1, divergence_retries=-1, backend=backend_name, **tiny)
    assert all(r.rate_fraction == 0.5 ** r.rate_halvings and r.halved_until == 0 for r in reports)

    # The same run with each halving held for 2 epochs: it diverges where it did, the rate returns
    # after the halving's last epoch (named in the report and the warning, when inside the run),
    # and it finishes or stops at the limit.
    run = crbm.Training(gaits, "fcrbm", epochs=30, learning_rate_scale=saved_rate, halved_rate_epochs=2,
                        backend=backend_name, **tiny)
    held = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            for r in run:
                held.append(r)
        except crbm.TrainingDiverged as e:
            assert "halved 3 times after divergences" in str(e)
    first = next(r for r in reports if r.repeats)
    assert next(r for r in held if r.repeats).epoch == first.epoch
    for r in held:
        if r.repeats:
            until = r.repeated_from + 1
            assert r.halved_until == (until if until < 30 else 0)
    messages = [str(w.message) for w in caught if issubclass(w.category, RuntimeWarning)]
    assert all(("until epoch %d" % r.halved_until in m) == (r.halved_until > 0)
               for r, m in zip([r for r in held if r.repeats], messages))
    if run.finished:
        assert run.finish().info["halved_rate_epochs"] == "2"
    with pytest.raises(ValueError, match="halved-rate epochs must be >= 0"):
        crbm.train(gaits, "fcrbm", epochs=1, halved_rate_epochs=-1, backend=backend_name, **tiny)
