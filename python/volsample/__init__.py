"""volsample: alias-free ("volume sampled") voxelization, Wang & Kaufman 1993.

Geometry in, band-limited volumes out, as numpy arrays::

    import volsample as vs
    vol = vs.voxelize({"grid": {"dims": [64, 64, 64]},
                       "objects": [{"type": "sphere", "center": [32, 32, 32], "radius": 20}]})
    vol.data          # uint8 (64, 64, 64), vol.data[i, j, k] = voxel (i, j, k), no copy
    vol.density()     # float32 D in [0, 1]
    vol.affine        # world = vol.affine @ [i, j, k, 1]
    vs.save(vol, "sphere.nii.gz")

Functions: voxelize, voxelize_mesh, load, save, render; class Volume;
exception Error (a ValueError). docs/PYTHON.md has the whole reference, and
help(volsample.voxelize) etc. explain every argument.
"""

from ._core import Error, Volume, __version__, load, render, save, voxelize, voxelize_mesh

__all__ = ["Error", "Volume", "load", "render", "save", "voxelize", "voxelize_mesh", "__version__"]
