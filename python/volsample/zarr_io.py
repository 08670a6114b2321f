"""Volumes in Zarr arrays through zarr-python: what only Python does with Zarr (URLs, fsspec and
zarr store objects, non-cubic chunks in vs.save, and volsample.distributed's array). Local
``.zarr`` paths are read and written by the C++ implementation (io/zarr.h) through vs.load and
vs.save; both write the same layout.

The layout (docs/DISTRIBUTED.md, "The Zarr array"): one Zarr v2 array of shape (nx, ny, nz),
arr[i, j, k] = voxel (i, j, k), the stored dtype (uint8, uint16 or float32), fill value 0 (chunks
that are all 0 are not stored), and two attributes:

* ``affine``: the 4x4 world-from-index matrix as nested lists (world = affine @ [i, j, k, 1]);
* ``volsample``: the metadata dict of str -> str (model, filter, per-object thresholds).

Chunks are stored nested (``dimension_separator`` "/": chunk (i, j, k) is the file i/j/k), which
Zarr readers since zarr-python 2.8 follow from ``.zarray``.

A directory is written under a temporary name beside its final one and renamed into place when
complete, so a failed write leaves no half-written array under the final name.
"""

import collections.abc
import os
import shutil
import uuid

import numpy as np

from . import _core
from ._core import Error, Volume
from .formats import is_zarr_name

DEFAULT_CHUNKS = (128, 128, 128)


def _zarr():
    try:
        import zarr
    except ImportError as e:  # pragma: no cover - Debian's python3-zarr is a dependency
        raise Error("Zarr volumes need the zarr package (Debian: python3-zarr)") from e
    return zarr


def is_zarr_path(path):
    """Whether `path` names a Zarr array: a ``.zarr`` name, a URL with a scheme, or a directory
    holding ``.zarray``."""
    if not isinstance(path, (str, bytes, os.PathLike)):
        return False
    p = os.fsdecode(path)
    if "://" in p:
        return True
    return is_zarr_name(p) or os.path.isfile(os.path.join(p, ".zarray"))


def is_remote(path):
    """Whether `path` is something only zarr-python opens: a URL with a scheme, or a zarr store
    (or other object that is not a path). Local paths go through the C++ reader."""
    if not isinstance(path, (str, bytes, os.PathLike)):
        return isinstance(path, collections.abc.Mapping)  # zarr stores are mappings
    return "://" in os.fsdecode(path)


def check_region(shape, region, what="region"):
    """((i0, j0, k0), (i1, j1, k1)) as integers within `shape`, else volsample.Error."""
    try:
        r = np.asarray(region)
        ok = r.dtype.kind in "iu" and r.size == 6
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise Error(f"{what} must be ((i0, j0, k0), (i1, j1, k1)) of integers (got {region!r})")
    lo, hi = [int(v) for v in r.reshape(2, 3)[0]], [int(v) for v in r.reshape(2, 3)[1]]
    if not all(0 <= lo[a] < hi[a] <= shape[a] for a in range(3)):
        raise Error(
            f"{what} {lo} to {hi} must be a non-empty block within the volume's [0, 0, 0] to "
            f"{list(shape)} (I0 < I1 <= nx, ...)"
        )
    return lo, hi


def shifted_affine(affine, lo):
    """The affine of a block whose voxel (0, 0, 0) is voxel `lo` of `affine`'s grid."""
    a = np.array(affine, dtype=np.float64)
    a[:3, 3] = a[:3, :3] @ np.asarray(lo, dtype=np.float64) + a[:3, 3]
    return a


def open_array(path, mode="r"):
    """The zarr.Array at `path` (a path or URL), with a volsample.Error naming it when absent."""
    zarr = _zarr()
    p = os.fsdecode(path) if isinstance(path, (bytes, os.PathLike)) else path
    try:
        arr = zarr.open_array(p, mode=mode)
    except (ValueError, KeyError, OSError) as e:
        raise Error(f"{p}: not a readable Zarr array ({e})") from e
    return arr


def load(path, region=None):
    """A Volume from a volsample Zarr array; with `region`, only that block is read."""
    p = os.fsdecode(path) if isinstance(path, (bytes, os.PathLike)) else path
    arr = open_array(p)
    if arr.ndim != 3:
        raise Error(f"{p}: a volume is a 3D array (this one has shape {arr.shape})")
    if "affine" not in arr.attrs:
        raise Error(
            f"{p}: no 'affine' attribute: not a volsample volume, or an incomplete write "
            "(volsample writes the attributes last)"
        )
    affine = np.asarray(arr.attrs["affine"], dtype=np.float64)
    if affine.shape != (4, 4) or not np.all(np.isfinite(affine)):
        raise Error(f"{p}: attribute 'affine' must be a 4x4 matrix of numbers")
    metadata = {str(k): str(v) for k, v in dict(arr.attrs.get("volsample", {})).items()}
    if region is None:
        lo, hi = (0, 0, 0), arr.shape
    else:
        lo, hi = check_region(arr.shape, region)
        affine = shifted_affine(affine, lo)
        region_key = _core._registry()["provenance_keys"]["region"]
        metadata[region_key] = " ".join(str(v) for v in (*lo, *hi))
    # Only the chunks that meet the block are read and decoded.
    data = arr[lo[0] : hi[0], lo[1] : hi[1], lo[2] : hi[2]]
    return Volume.from_array(data, affine, metadata=metadata)


def _temporary_beside(path):
    parent, name = os.path.split(os.path.abspath(path).rstrip("/"))
    return os.path.join(parent, f".{name}.partial-{uuid.uuid4().hex[:12]}")


def check_replaceable(path):
    """Refuses to replace anything but a Zarr array or group (a file, a folder of other things)."""
    if not os.path.lexists(path):
        return
    is_zarr = os.path.isdir(path) and any(
        os.path.exists(os.path.join(path, f)) for f in (".zarray", ".zgroup")
    )
    if not is_zarr:
        raise Error(f"{path}: exists and is not a Zarr array; refusing to replace it")


def replace_directory(temporary, final):
    """Moves `temporary` to `final`, replacing an older array there (each rename is atomic)."""
    old = None
    if os.path.lexists(final):
        old = _temporary_beside(final).replace(".partial-", ".old-")
        os.rename(final, old)
    os.rename(temporary, final)
    if old:
        shutil.rmtree(old, ignore_errors=True)


def save(volume, path, chunks=None, compressor="default"):
    """Writes `volume` as a volsample Zarr array at `path` (a directory), atomically."""
    zarr = _zarr()
    final = os.fsdecode(path)
    if "://" in final:
        raise Error(f"{final}: vs.save writes Zarr to a local path; use zarr for URLs")
    check_replaceable(final)
    shape = volume.shape
    chunks = tuple(min(int(c), int(n)) for c, n in zip(chunks or DEFAULT_CHUNKS, shape))
    tmp = _temporary_beside(final)
    try:
        arr = zarr.open_array(
            tmp, mode="w", shape=shape, chunks=chunks, dtype=volume.dtype, fill_value=0,
            order="F", compressor=compressor, write_empty_chunks=False, dimension_separator="/",
        )
        arr[...] = volume.data
        arr.attrs.put({"affine": volume.affine.tolist(), "volsample": volume.metadata})
        replace_directory(tmp, final)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
