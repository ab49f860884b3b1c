# BVH and features with NumPy: round trips, Python <-> CLI, and the errors for bad files and arrays.
import numpy as np
import pytest

import crbm


def test_bvh_round_trip(gaits, tmp_path, cli):
    m = gaits.motions[0]
    path = tmp_path / "walk.bvh"
    crbm.write_bvh(path, m)
    back = crbm.read_bvh(path)
    assert back.frames == m.frames and back.skeleton.channel_count == m.skeleton.channel_count
    np.testing.assert_allclose(back.values, m.values, rtol=1e-7, atol=1e-7)
    assert crbm.parse_bvh(crbm.format_bvh(m)).frames == m.frames
    inspected = cli.json("data", "inspect", path)  # the CLI reads what Python wrote
    assert inspected[0]["frames"] == m.frames


def test_motion_arrays(gaits):
    m = gaits.motions[0]
    v = m.values
    assert v.dtype == np.float64 and v.shape == (m.frames, m.skeleton.channel_count)
    v[:, 0] += 1.0  # a copy: the clip is unchanged until assigned
    assert not np.allclose(m.values[:, 0], v[:, 0])
    m2 = crbm.Motion(m.skeleton, v, m.frame_time)
    np.testing.assert_allclose(m2.values[:, 0], v[:, 0])
    m2.values = v[:10]
    assert m2.frames == 10 and len(m2) == 10
    names = m.skeleton.channel_names()
    assert len(names) == m.skeleton.channel_count and names[0].startswith(m.skeleton.joints[0].name + ".")


def test_world_positions(gaits):
    m = gaits.motions[0]
    p = m.world_positions()
    joints = m.skeleton.joints
    assert p.dtype == np.float64 and p.shape == (m.frames, len(joints), 3)
    # The root stands where its position channels put it.
    names = m.skeleton.channel_names()
    for axis, c in enumerate("XYZ"):
        np.testing.assert_allclose(p[:, 0, axis], m.values[:, names.index(joints[0].name + "." + c + "position")])
    # Every bone keeps its length (a rotation moves a child round its parent).
    for k, j in enumerate(joints):
        if j.parent >= 0:
            np.testing.assert_allclose(np.linalg.norm(p[:, k] - p[:, j.parent], axis=1), np.linalg.norm(j.offset),
                                       rtol=1e-9, atol=1e-9)


def test_measure(gaits):
    m = gaits.motions[0]
    r = crbm.measure(m)
    assert r["finite"] and r["body_root"] == "Hips" and r["frames"] == m.frames
    assert r["feet"] and all(any(k in f.lower() for k in ("foot", "toe", "ankle")) for f in r["feet"])
    h, w = r["foot_height"], r["contact_weight"]
    assert h.shape == w.shape == (len(r["feet"]), m.frames)
    np.testing.assert_allclose(h.min(axis=1), 0, atol=1e-9)  # above each foot's own lowest level
    h0 = 0.015 * r["standing_height"]
    np.testing.assert_allclose(w, np.clip(2 - 2 ** (h / h0), 0, 1), atol=1e-12)
    assert r["root_speed"] > 0 and 0 <= r["planted_fraction"] <= 1
    # The ground level's drift (docs/evaluation.md): a built-in walk keeps its level, and the
    # same walk lowered by 2 h0 over its length sinks by about the share of it that lies
    # between its first and last quarters of seconds.
    assert abs(r["level_drift"]) < 0.25
    values = m.values.copy()
    hips_y = m.skeleton.joints[m.skeleton.find("Hips")].first_channel + 1
    values[:, hips_y] -= 2 * h0 * np.arange(m.frames) / (m.frames - 1)
    sunk = crbm.measure(crbm.Motion(m.skeleton, values, m.frame_time))
    seconds = m.frames // 30
    apart = (seconds - max(1, seconds // 4)) * 30 / (m.frames - 1)
    assert abs(sunk["level_drift"] - (r["level_drift"] - 2 * apart)) < 0.2


def test_features_round_trip(gaits):
    p = gaits.pipeline
    m = gaits.motions[0]
    f = p.to_features(m)
    assert f.dtype == np.float32 and f.shape == (m.frames, p.dim) and len(p.names) == p.dim
    np.testing.assert_allclose(f, gaits.sequences[0], atol=1e-6)
    back = p.from_features(f, p.origin(m), m.frame_time)
    # joint rotations come back (the root's last frame repeats its velocity: compare the rest)
    wrapped = (back.values[:-1, 3:] - m.values[:-1, 3:] + 180.0) % 360.0 - 180.0  # Euler angles: modulo 360
    np.testing.assert_allclose(wrapped, 0, atol=1e-3)


def test_dataset_from_clips(gaits):
    d = crbm.dataset(gaits.motions, gaits.sequence_styles, names=gaits.takes)
    assert sorted(d.styles) == sorted(gaits.styles) and len(d) == len(gaits)
    with pytest.raises(ValueError, match="one name per motion"):
        crbm.dataset(gaits.motions, ["normal"])


def test_bad_files(tmp_path):
    with pytest.raises(FileNotFoundError):
        crbm.read_bvh(tmp_path / "missing.bvh")
    bad = tmp_path / "bad.bvh"
    bad.write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n")
    with pytest.raises(crbm.FormatError) as e:
        crbm.read_bvh(bad)
    assert e.value.file.endswith("bad.bvh") and e.value.line > 0 and "bad.bvh" in str(e.value)
    with pytest.raises(crbm.FormatError):
        crbm.load(bad)
    with pytest.raises(FileNotFoundError):
        crbm.load_data([tmp_path / "nothing"])


def test_bad_arrays(gaits):
    m = gaits.motions[0]
    with pytest.raises(ValueError, match=r"shape \(frames, %d\)" % m.skeleton.channel_count):
        crbm.Motion(m.skeleton, np.zeros((5, 3)))
    with pytest.raises(ValueError, match=r"got \(10,\)"):
        crbm.Motion(m.skeleton, np.zeros(10))
    with pytest.raises(TypeError):
        crbm.Motion(m.skeleton, "not an array")
    with pytest.raises(TypeError):
        crbm.Motion(m.skeleton, [["a", "b"]])
    with pytest.raises(ValueError, match="frame_time"):
        crbm.Motion(m.skeleton, m.values, -1.0)
    with pytest.raises(ValueError, match=r"\(frames, %d\)" % gaits.pipeline.dim):
        gaits.pipeline.from_features(np.zeros((4, 2), np.float32))


def test_clean_feet(gaits):
    m = gaits.motions[0]
    cleaned, report = crbm.clean_feet(m)
    assert cleaned.frames == m.frames and "frames_changed" in report and len(report["legs"]) == 2
    with pytest.raises(crbm.InvalidArgument, match="not a joint"):
        crbm.clean_feet(m, ankles=["Tail"])
