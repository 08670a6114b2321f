"""volsample: alias-free ("volume sampled") voxelization, Wang & Kaufman 1993.

Geometry in, band-limited volumes out, as numpy arrays::

    import volsample as vs
    vol = vs.voxelize({"grid": {"dims": [64, 64, 64]},
                       "objects": [{"type": "sphere", "center": [32, 32, 32], "radius": 20}]})
    vol.data          # uint8 (64, 64, 64), vol.data[i, j, k] = voxel (i, j, k), no copy
    vol.density()     # float32 D in [0, 1]
    vol.affine        # world = vol.affine @ [i, j, k, 1]
    vs.save(vol, "sphere.nii.gz")

Functions: voxelize, voxelize_mesh, load, save, render; classes Volume, Scene;
exception Error (a ValueError). volsample.distributed runs voxelizations on
Dask (tiled into Zarr, or batches of mesh files). docs/PYTHON.md has the whole
reference, and help(volsample.voxelize) etc. explain every argument.
"""

import os

from . import _core
from . import formats as _formats
from ._core import Error, Scene, Volume, __version__, render, voxelize, voxelize_mesh
from . import zarr_io as _zarr_io

__all__ = ["Error", "Scene", "Volume", "load", "render", "save", "voxelize", "voxelize_mesh",
           "__version__"]


def load(path, *, region=None, level=None):
    """Read a volume: READABLE (any format `volsample info` reads), or a Zarr array at a URL or
    in a zarr store object (through zarr-python).

    uint8 and uint16 files keep their stored dtype (NIfTI when scl_slope is 1/255 or 1/65535);
    other sample types become float32 with their (scaled) values. A Zarr array's affine and
    metadata come from its ``affine`` and ``volsample`` attributes; an OME-Zarr pyramid gives its
    level 0, or `level`.

    Args:
        path: the file, Zarr array (a ``.zarr`` directory) or OME-Zarr group (``.ome.zarr``).
        region: optional ((i0, j0, k0), (i1, j1, k1)): only that block, as a Volume whose voxel
            (0, 0, 0) is the file's (i0, j0, k0) (its affine shifted, as voxelize(region=)).
            From Zarr only the chunks that meet the block are read, so a slice of a volume larger
            than memory is cheap; other formats are read whole, then cut.
        level: the level of an OME-Zarr pyramid (0, the finest, by default).

    Raises:
        volsample.Error: unreadable or unknown files, naming the file; a region outside the volume.
    """
    if _zarr_io.is_remote(path) or (_zarr_io.is_zarr_path(path) and not _formats.is_zarr_name(path)):
        return _zarr_io.load(path, region)  # URLs, stores, arrays not named .zarr: zarr-python
    if level is not None:
        if region is not None:
            raise Error("load: give region or level, not both")
        return _core.load(path, level=level)
    if region is not None and _formats.is_zarr_name(path) and not _is_ome(path):
        lo, hi = _zarr_io.check_region(_core._zarr_shape(os.fsdecode(path)), region)
        return _core.load(path, region=(lo, hi))  # reads only the chunks the block meets
    vol = _core.load(path)
    if region is None:
        return vol
    lo, hi = _zarr_io.check_region(vol.shape, region)
    metadata = vol.metadata
    metadata[_core._registry()["provenance_keys"]["region"]] = " ".join(str(v) for v in (*lo, *hi))
    block = vol.data[lo[0] : hi[0], lo[1] : hi[1], lo[2] : hi[2]]
    return Volume.from_array(block, _zarr_io.shifted_affine(vol.affine, lo), metadata=metadata)


def _is_ome(path):
    return os.fsdecode(path).rstrip("/").lower().endswith(".ome.zarr")


def save(volume, path, *, encoding="gzip", compression=None, chunks=None):
    """Write a volume, in the format its extension names (WRITABLE).

    The file is written under a temporary name and renamed when complete. NIfTI gets the affine
    as sform and qform and scl_slope = 1/255 (uint8) or 1/65535 (uint16), so a reader's scaled
    data is D; .vdb gets a sparse FloatGrid "density" of D; .zarr a Zarr array (a directory) with
    the attributes ``affine`` and ``volsample`` (the metadata), chunks that are all 0 not stored;
    .ome.zarr a one-level OME-Zarr group, or with a list of volumes (``voxelize(scene, levels=N)``)
    the pyramid of those levels.

    Args:
        volume: the Volume (or, for .ome.zarr, the list of a pyramid's levels).
        path: output path; its extension picks the format.
        encoding: NRRD data encoding, "gzip" (default) or "raw".
        compression: how hard compressed formats (NRRD's gzip, .nii.gz, .vdb, .zarr) compress:
            "fast", "default", "best", or a level 1-9. None: "default".
        chunks: Zarr chunk shape: an edge length or (cx, cy, cz) (default 128, cut to the volume).

    Raises:
        volsample.Error: an unknown extension (listing those that work), or a write error.
    """
    edge = _cubic(chunks)
    if isinstance(volume, (list, tuple)):  # voxelize(levels=N): an OME-Zarr pyramid
        if chunks is not None and edge is None:
            raise Error(f"{path}: an OME-Zarr pyramid takes cubic chunks (one edge length)")
        return _core.save(list(volume), path, encoding=encoding, compression=compression,
                          chunks=edge)
    if _formats.is_zarr_name(path) and chunks is not None and edge is None:
        # Chunks that are not cubes: the C++ writer takes one edge length; zarr-python does these.
        return _zarr_io.save(volume, path, chunks=chunks)
    return _core.save(volume, path, encoding=encoding, compression=compression, chunks=edge)


def _cubic(chunks):
    """An int edge for `chunks` when it is one (or three equal ints), else None."""
    if chunks is None:
        return None
    if isinstance(chunks, int):
        return chunks
    c = tuple(chunks)
    return int(c[0]) if len(c) == 3 and len(set(c)) == 1 else None


# The format lists of the docstrings, from the registry (formats.py).
load.__doc__ = load.__doc__.replace(
    "READABLE", ", ".join(_formats.input_suffixes()))
save.__doc__ = save.__doc__.replace("WRITABLE", ", ".join(_formats.output_suffixes()))
