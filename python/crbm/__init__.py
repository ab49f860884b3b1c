"""crbm: conditional RBMs, factored conditional RBMs and conditional deep belief nets for human motion.

The library's own API with NumPy arrays in and out, on the same backends as the command line
(CRBM_BACKEND=cpu|opencl, or backend= arguments). docs/python.md is the guide; in short::

    import crbm
    data = crbm.load_data(["walks/"])                   # BVH takes labelled by style
    model = crbm.train(data, "fcrbm", epochs=200)       # CD-k with a progress bar
    walk = model.generate(300, style="brisk")           # a crbm.Motion
    crbm.write_bvh("brisk.bvh", walk)
"""

import os as _os
import sys as _sys
import warnings as _warnings

try:
    import numpy as _numpy  # noqa: F401  (the native module's arrays)
except ImportError as _e:  # pragma: no cover
    raise ImportError("crbm needs NumPy for %s (Debian: python3-numpy; crbm's build names its interpreter with "
                      "-DPython3_EXECUTABLE)" % _sys.executable) from _e
try:
    from . import _crbm  # noqa: F401
except ImportError as _e:  # pragma: no cover
    raise ImportError("crbm's native module does not load in %s (Python %d.%d): it is built for one interpreter, "
                      "chosen with -DPython3_EXECUTABLE when configuring crbm (%s)"
                      % (_sys.executable, _sys.version_info[0], _sys.version_info[1], _e)) from _e
from ._crbm import (  # noqa: F401  (the native module; re-exported)
    Backend,
    BackendLoadError,
    BuildError,
    Dataset,
    DeviceError,
    Error,
    FeaturePipeline,
    FormatError,
    InvalidArgument,
    Joint,
    Model,
    Motion,
    Skeleton,
    Stream,
    TrainingDiverged,
    __version__,
    backend,
    backends,
    clean_feet,
    dataset,
    evaluate,
    format_bvh,
    info,
    load,
    load_data,
    measure,
    model_types,
    parse_bvh,
    read_bvh,
    smooth,
    synthetic_gaits,
    write_bvh,
    write_viewer,
)

__all__ = [
    "Backend", "BackendLoadError", "BuildError", "Dataset", "DeviceError", "EpochReport", "Error",
    "FeaturePipeline", "FormatError", "InvalidArgument", "Joint", "Model", "Motion", "Skeleton", "Stream",
    "Training", "TrainingDiverged", "__version__", "backend", "backends", "clean_feet", "dataset",
    "evaluate", "format_bvh", "info", "load", "load_data", "measure", "model_types", "parse_bvh", "read_bvh", "save",
    "smooth", "synthetic_gaits", "train", "write_bvh", "write_viewer",
]


def save(model, path):
    """Writes `model` to a model file (the same as model.save(path))."""
    model.save(path)


class EpochReport(dict):
    """What one epoch did: a dict (epoch, epochs, layer, stage, reconstruction_error, parameter_norm,
    seconds, elapsed_seconds, batches, frames, averaged_steps, repeats (times the epoch diverged and
    training went back, to repeated_from's start, at half the rate), repeated_from, rate_halvings
    (so far in the run), rate_fraction (of the rate set, this epoch), halved_until (the last epoch
    of the halving, with halved_rate_epochs; else 0), warning (after repeats: the text of the
    RuntimeWarning it raises; else empty), checkpointed, validation, best_validation, best_epoch, stopped_by_patience)
    whose keys are also attributes."""

    __slots__ = ()

    def __getattr__(self, name):
        try:
            return self[name]
        except KeyError:
            raise AttributeError(name) from None

    def __repr__(self):
        return "EpochReport(%s)" % ", ".join("%s=%r" % kv for kv in self.items())


class Training:
    """A training run, epoch by epoch: iterate over it for an EpochReport after every epoch, then call
    finish() for the model. crbm.train() runs one to the end with a progress bar.

    Arguments as crbm.train(); the model's hyperparameters are keywords (hidden=, order=, factors=,
    style_features=, sharing=, init_scale=, linear_autoregression=, ...) or hyperparameters= (a dict,
    e.g. {"layer1.hidden": 100} for a cdbn). The device works with the GIL released, so other Python
    threads run meanwhile.
    """

    def __init__(self, data, model="fcrbm", *, preset=None, backend=None, epochs=None, batch_size=None,
                 cd_steps=None, weight_decay=None, momentum=None, momentum_delay=None, past_noise=None,
                 root_past_noise=None, root_level_noise=None, rollout_levels=0, rollout_fraction=None,
                 rollout_every=0, learning_rate_scale=None, rate_decay_epochs=None, final_rate_fraction=None,
                 average_epochs=None, divergence_retries=None, halved_rate_epochs=None, chain_start=None,
                 seed=1, balance=True, blend_takes=False,
                 ar_init="random", resume=None, checkpoint=None, checkpoint_every=0,
                 validation=None, validate_every=5, early_stop=False, patience=0, hyperparameters=None,
                 **model_keywords):
        config = {"epochs": epochs, "batch_size": batch_size, "cd_steps": cd_steps, "weight_decay": weight_decay,
                  "momentum": momentum, "momentum_delay": momentum_delay, "past_noise": past_noise,
                  "learning_rate_scale": learning_rate_scale, "rate_decay_epochs": rate_decay_epochs,
                  "final_rate_fraction": final_rate_fraction, "average_epochs": average_epochs,
                  "divergence_retries": divergence_retries, "halved_rate_epochs": halved_rate_epochs,
                  "chain_start": chain_start, "seed": seed}
        run = {"balance": bool(balance), "blend_takes": bool(blend_takes), "ar_init": ar_init, "resume": _os.fspath(resume) if resume else "",
               "checkpoint": _os.fspath(checkpoint) if checkpoint else "", "checkpoint_every": int(checkpoint_every),
               "validation": validation, "validate_every": int(validate_every), "early_stop": bool(early_stop),
               "patience": int(patience),
               "root_past_noise": None if root_past_noise is None else float(root_past_noise),
               "root_level_noise": None if root_level_noise is None else float(root_level_noise),
               "rollout_levels": int(rollout_levels),
               "rollout_fraction": None if rollout_fraction is None else float(rollout_fraction),
               "rollout_every": int(rollout_every)}
        hyper = dict(hyperparameters or {})
        hyper.update(model_keywords)
        self._run = _crbm._Training(data, model, preset or "", backend, config, run, hyper)

    def __iter__(self):
        return self

    def __next__(self):
        if self._run.finished:
            raise StopIteration
        report = EpochReport(self._run.train_epoch())
        if report.warning:
            _warnings.warn(report.warning, RuntimeWarning, stacklevel=2)
        return report

    @property
    def epoch(self):
        """Epochs finished so far (of the current layer, for a cdbn)."""
        return self._run.epoch

    @property
    def epochs(self):
        """Epochs planned (per layer, for a cdbn)."""
        return self._run.epochs

    @property
    def finished(self):
        """Every epoch has run, or patience ran out."""
        return self._run.finished

    @property
    def checkpoint(self):
        """The checkpoint file ("" when none was given)."""
        return self._run.checkpoint

    def save_checkpoint(self, path=None):
        """Writes the model and its training state now, to `path` or the run's checkpoint file
        (resume= continues from it, as `crbm train --resume` does)."""
        target = _os.fspath(path) if path is not None else self._run.checkpoint
        if not target:
            raise InvalidArgument("no checkpoint file: give save_checkpoint a path, or checkpoint= to the run")
        self._run.save_checkpoint(target)

    def finish(self):
        """Ends the run (the epochs so far count) and returns the crbm.Model: with early_stop the best
        validated parameters, the seed histories and the AR(n) fit of the data, as `crbm train` writes."""
        return self._run.finish()


class _ProgressBar:
    """One line redrawn per epoch on a terminal (stderr)."""

    def __init__(self, enabled, stream=None):
        self.stream = stream or _sys.stderr
        if enabled is None:
            enabled = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.enabled = bool(enabled)
        self.open = False
        self.last = 0.0

    def update(self, r):
        if not self.enabled:
            return
        done = r.epoch / r.epochs if r.epochs else 1.0
        eta = r.elapsed_seconds / max(r.epoch, 1) * (r.epochs - r.epoch)
        filled = int(30 * done)
        line = "%s [%s%s] epoch %d/%d  reconstruction %.4f  ETA %d:%02d" % (
            r.stage, "#" * filled, "." * (30 - filled), r.epoch, r.epochs, r.reconstruction_error,
            int(eta) // 60, int(eta) % 60)
        if r.validation is not None:
            line += "  validation %.4f" % r.validation
        self.stream.write("\r" + line + " ")
        self.stream.flush()
        self.open = True

    def close(self):
        if self.open:
            self.stream.write("\n")
            self.stream.flush()
            self.open = False


def train(data, model="fcrbm", *, callback=None, progress=None, **options):
    """Trains a model on `data` (a crbm.Dataset) and returns the crbm.Model, as `crbm train` does.

    model: the type ("crbm", "style-crbm", "gated-crbm", "factored-crbm", "fcrbm", "cdbn").
    preset="quick": `crbm demo`'s small FCRBM. Training settings (the type's reference defaults when
    left out): epochs, batch_size, cd_steps, weight_decay, momentum, momentum_delay, past_noise,
    root_past_noise (the noise on the past of the body root's features instead of past_noise; BVH
    data), root_level_noise (a noise on the level of the root's height and tilt, one draw per
    training row for all its past frames; BVH data), rollout_levels (a rollout length in frames: the
    root's level errors of the model's own rollouts shift the true pasts of extra training rows, so
    that generation does not carry a drifted pelvis on; BVH data; 0: off; rollout_fraction, the
    rollouts per refresh as a fraction of the rows, None: 0.2; rollout_every, the epochs between
    refreshes, 0: a twentieth of the epochs), learning_rate_scale,
    rate_decay_epochs,
    final_rate_fraction, average_epochs (the model is the mean of the parameters over the last N
    epochs), divergence_retries (when an epoch diverges, training goes back to the start of the
    epoch before and on at half the learning rate, kept from then on, at most this many times: 3;
    0 raises TrainingDiverged at once), halved_rate_epochs (the halved rate holds for this many
    epochs and then the rate returns; None or 0: the rest of the run), chain_start ("data" or "previous-frame"), seed. Run
    settings: balance, blend_takes (train on a 50/50 blend of phase-aligned takes per pair of styles
    too, labelled halfway: docs/motion.md), ar_init ("random" or "least-squares"), resume (a checkpoint), checkpoint and
    checkpoint_every, validation (a Dataset loaded with like=), validate_every, early_stop, patience,
    backend. Anything else is a hyperparameter of the model.

    callback(report) runs after every epoch with an EpochReport; returning False stops. progress: a
    bar on stderr (None: only on a terminal). Ctrl-C stops after the current epoch, writes the
    checkpoint when one was given, and raises KeyboardInterrupt with .model, the model with the
    parameters of the last complete epoch.
    """
    run = Training(data, model, **options)
    bar = _ProgressBar(progress)
    try:
        for report in run:
            bar.update(report)
            if callback is not None and callback(report) is False:
                break
    except KeyboardInterrupt as interrupt:
        bar.close()
        if run.checkpoint and model != "cdbn":
            run.save_checkpoint()
        interrupt.model = run.finish()
        raise
    finally:
        bar.close()
    return run.finish()
