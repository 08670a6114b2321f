"""Oriented grids, labels and fractions from Python (issue 14)."""

import numpy as np
import pytest

import volsample as vs


def oblique_affine():
    c, s = np.cos(np.radians(25)), np.sin(np.radians(25))
    rot = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
    rot[:, 2] *= -1  # a flipped k axis, as NIfTI's qfac = -1
    a = np.eye(4)
    a[:3, :3] = rot * np.array([0.5, 0.6, 0.7])
    a[:3, 3] = [-4, 3, 5]
    return a


@pytest.mark.parametrize("ext", [".nrrd", ".nii.gz", ".vdb"])
def test_from_array_keeps_an_oblique_affine_through_every_writer(tmp_path, ext):
    data = np.zeros((6, 5, 4), dtype=np.uint8)
    data[2, 3, 1] = 255
    v = vs.Volume.from_array(data, oblique_affine())
    np.testing.assert_allclose(v.affine, oblique_affine(), rtol=0, atol=1e-12)
    path = tmp_path / ("v" + ext)
    vs.save(v, path)
    back = vs.load(path)
    np.testing.assert_allclose(back.affine, v.affine, rtol=0, atol=1e-6)
    np.testing.assert_array_equal(back.data, v.data)


def test_sheared_affine_is_an_error():
    a = np.eye(4)
    a[0, 1] = 0.5
    with pytest.raises(vs.Error, match="perpendicular"):
        vs.Volume.from_array(np.zeros((2, 2, 2), np.float32), a)


def test_labels_and_fractions_are_arrays_that_agree():
    scene = {"grid": {"dims": [24, 20, 16], "spacing": [0.5, 0.6, 0.7],
                      "directions": [[0.6, 0.8, 0], [-0.8, 0.6, 0], [0, 0, 1]]},
             "objects": [{"type": "sphere", "center": [3, 5, 5], "radius": 3},
                         {"type": "box", "min": [1, 4, 2], "max": [6, 9, 7]}]}
    plain = vs.voxelize(scene, dtype="float32")
    assert plain.labels is None and plain.fractions is None
    v = vs.voxelize(scene, dtype="float32", labels=True, fractions=True)
    f = v.fractions
    assert f.shape == (24, 20, 16, 2)
    np.testing.assert_array_equal(v.data, plain.data)
    np.testing.assert_array_equal(f.max(axis=3), v.data)
    want = np.where(f.max(axis=3) >= 0.5, f.argmax(axis=3) + 1, 0)
    assert v.labels.dtype == np.uint8
    np.testing.assert_array_equal(v.labels, want)
    assert set(np.unique(v.labels)) == {0, 1, 2}
