"""render(): the CLI's image as an (H, W, 3) uint8 array, row 0 at the top; AOVs."""

import json

import numpy as np
import pytest

import volsample as vs


def render_scene():
    # A sphere in the upper half of an orthographic view: the image's top rows see it.
    return {
        "grid": {"dims": [40, 40, 40]},
        "objects": [{"type": "sphere", "center": [20, 20, 27], "radius": 8,
                     "material": {"color": [0.9, 0.3, 0.2]}},
                    {"type": "box", "min": [4, 4, 4], "max": [36, 36, 8]}],
        "camera": {"type": "orthographic", "eye": [20, -60, 20], "look_at": [20, 20, 20],
                   "up": [0, 0, 1], "width": 44},
        "lights": [{"type": "point", "position": [-20, -60, 80]}],
        "render": {"width": 48, "height": 36, "background": [0, 0, 0]},
    }


def test_render_equals_cli_png(cli, tmp_path):
    Image = pytest.importorskip("PIL.Image")
    scene = render_scene()
    path = tmp_path / "r.json"
    path.write_text(json.dumps(scene))
    proc = cli("render", path, "-o", tmp_path / "r.png", "--width", 40, "--height", 30)
    assert proc.returncode == 0, proc.stderr
    ref = np.asarray(Image.open(tmp_path / "r.png").convert("RGB"))
    img = vs.render(scene, width=40, height=30)
    assert img.dtype == np.uint8 and img.shape == (30, 40, 3) == ref.shape
    np.testing.assert_array_equal(img, ref)
    assert np.array_equal(vs.render(path, 40, 30), ref)


def test_row_zero_is_the_top_and_aovs():
    scene = render_scene()
    img, aovs = vs.render(scene, aovs=True)
    assert img.shape == (36, 48, 3)
    assert set(aovs) == {"position", "normal", "color"}
    for a in aovs.values():
        assert a.dtype == np.float32 and a.shape == (36, 48, 3)
    pos, nrm = aovs["position"], aovs["normal"]
    hit = ~np.isnan(pos[..., 0])
    assert hit.any() and (~hit).any()
    assert np.isnan(nrm[~hit]).all()
    np.testing.assert_allclose(np.linalg.norm(nrm[hit], axis=-1), 1.0, atol=1e-4)
    # World z of the hits decreases down the image (row 0 is the top, up = +z).
    col = pos[:, 24, 2]
    zs = col[~np.isnan(col)]
    assert zs[0] > zs[-1]
    # The sphere (z around 27) is in the upper half of the image, the red one.
    top = img[: 18, 24]
    assert top[:, 0].max() > 100 and (top[:, 0].astype(int) - top[:, 2]).max() > 40
    # The image is the sRGB encoding of the colour AOV.
    linear = aovs["color"].astype(np.float64)
    srgb = np.where(linear <= 0.0031308, 12.92 * linear, 1.055 * linear ** (1 / 2.4) - 0.055)
    assert np.abs(np.round(255 * np.clip(srgb, 0, 1)) - img).max() <= 1


def test_render_a_given_volume():
    scene = render_scene()
    vol = vs.voxelize(scene)
    a = vs.render(scene, volume=vol)
    b = vs.render(scene)
    np.testing.assert_array_equal(a, b)
    vol.data[:] = 0  # the volume given is the one traced
    empty = vs.render(scene, volume=vol)
    assert empty.max() == 0
