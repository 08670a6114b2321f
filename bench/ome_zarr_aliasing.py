"""OME-Zarr levels voxelized directly (voxelize(levels=N), as --levels) against the usual pyramid
made from level 0 (block mean; Gaussian, sigma 2^k / 2, then decimate at the coarse centres),
each level compared with the exact model's Eq. 1 on that level's grid: the geometry filtered to
that level's band. docs/FORMATS.md "OME-Zarr" has its output.

    PYTHONPATH=build/python python3 bench/ome_zarr_aliasing.py   (needs scipy)
"""
import time, numpy as np, volsample as vs
from scipy import ndimage
N, L = 192, 4
scene = {"grid": {"dims": [N, N, N], "origin": [0, 0, 0], "spacing": 1.0}, "dtype": "float32",
         "objects": [{"type": "sphere", "center": [96.3, 95.1, 97.7], "radius": 52.4},
                     {"type": "torus", "center": [96, 96, 96], "axis": [0.3, 0.2, 1], "major": 76, "minor": 4.2},
                     {"type": "segment", "a": [20, 30, 40], "b": [170, 160, 150], "radius": 2.1}]}
t = time.perf_counter(); direct = vs.voxelize(scene, levels=L); t_direct = time.perf_counter() - t
paper = vs.voxelize(scene, levels=L, model="paper")
t = time.perf_counter(); fine = vs.voxelize(scene).data; t_fine = time.perf_counter() - t
fine = vs.voxelize(scene, model="exact").data  # downsampling gets the best level 0 there is
print(f"time: {L} levels voxelized {t_direct:.2f} s; level 0 alone {t_fine:.2f} s")
for k in range(1, L):
    f = 2 ** k
    g = direct[k]
    sk = dict(scene); sk["grid"] = {"dims": list(g.shape), "origin": list(g.affine[:3, 3]), "spacing": float(g.affine[0, 0])}
    exact = vs.voxelize(sk, model="exact").data.astype(np.float64)
    n = [s * f for s in g.shape]
    pad = np.zeros(n); pad[:N, :N, :N] = fine
    t = time.perf_counter()
    block = pad.reshape(g.shape[0], f, g.shape[1], f, g.shape[2], f).mean(axis=(1, 3, 5))
    t_block = time.perf_counter() - t
    t = time.perf_counter()
    gs = ndimage.gaussian_filter(fine.astype(np.float64), sigma=f / 2, mode="constant")
    c = [np.arange(s) * f + (f - 1) / 2 for s in g.shape]
    gauss = ndimage.map_coordinates(gs, np.meshgrid(*c, indexing="ij"), order=1, mode="constant")
    t_gauss = time.perf_counter() - t
    band = (exact > 0.001) & (exact < 0.999)
    for name, v in (("direct", g.data.astype(np.float64)), ("direct paper", paper[k].data.astype(np.float64)), ("block mean", block), ("gauss+decimate", gauss)):
        e = v - exact
        print(f"level {k}: {name:15s} rms {np.sqrt(np.mean(e[band] ** 2)):.4f}  max {np.abs(e).max():.4f}"
              + (f"  ({t_block:.2f} s)" if name == "block mean" else f"  ({t_gauss:.2f} s)" if name.startswith("gauss") else ""))

# The picture: the middle z slice of each level, direct with the paper model (top) and block mean (bottom), each
# magnified to level 0's size (nearest neighbour), written when a path is given.
import sys

if len(sys.argv) > 1:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(2, L, figsize=(2.2 * L, 4.6))
    for k in range(L):
        f = 2 ** k
        d = paper[k].data
        n = [s * f for s in d.shape]
        pad = np.zeros(n); pad[:N, :N, :N] = fine
        b = pad.reshape(d.shape[0], f, d.shape[1], f, d.shape[2], f).mean(axis=(1, 3, 5))
        for row, v in enumerate((d, b)):
            img = np.kron(v[:, :, v.shape[2] // 2].T, np.ones((f, f)))[:N, :N]
            ax[row, k].imshow(img, origin="lower", cmap="gray", vmin=0, vmax=1,
                              interpolation="nearest")
            ax[row, k].set_xticks([]); ax[row, k].set_yticks([])
        ax[0, k].set_title(f"level {k} ({d.shape[0]}³)", fontsize=9)
    ax[0, 0].set_ylabel("voxelized on the level (paper)", fontsize=9)
    ax[1, 0].set_ylabel("block mean of level 0", fontsize=9)
    fig.tight_layout()
    fig.savefig(sys.argv[1], dpi=110)
