"""The volume formats vs.load and vs.save know, in one list: the C++ registry's.

Every format comes from the C++ registry (io/volume_formats.h, through
``volsample._core._formats()``): the same extensions as ``volsample voxelize -o``, ``info`` and
``slice``, Zarr (``.zarr``) and OME-Zarr (``.ome.zarr``) included. What only Python does with
Zarr (URLs, fsspec and zarr store objects) is zarr_io.py's.
"""

import os

from . import _core

#: The Zarr extensions (".ome.zarr" ends in ".zarr" too).
ZARR_SUFFIX = ".zarr"


def volume_formats():
    """[(name, extensions, writable)]: the C++ registry's formats, in its order."""
    return [(name, tuple(exts), bool(writable)) for name, exts, writable in _core._formats()]


def output_suffixes():
    """The extensions vs.save writes, in registry order (".nrrd", ".nii", ..., ".zarr", ...)."""
    return tuple(e for _, exts, writable in volume_formats() if writable for e in exts)


def input_suffixes():
    """The extensions vs.load reads."""
    return tuple(e for _, exts, _ in volume_formats() for e in exts)


def is_zarr_name(path):
    """Whether `path` ends in a Zarr extension (.zarr or .ome.zarr; a trailing "/" allowed)."""
    if not isinstance(path, (str, bytes, os.PathLike)):
        return False
    return os.fsdecode(path).rstrip("/").lower().endswith(ZARR_SUFFIX)


def listed(suffixes):
    """".a, .b or .c" for docstrings and messages."""
    return ", ".join(suffixes[:-1]) + " or " + suffixes[-1] if len(suffixes) > 1 else suffixes[0]
