"""The volume formats vs.load and vs.save know, in one list.

Every format but one comes from the C++ registry (io/volume_formats.h, through
``volsample._core._formats()``): the same extensions as ``volsample voxelize -o``, ``info`` and
``slice``. Zarr (zarr_io.py) is the one format implemented in Python and is added here, once.
"""

import os

from . import _core

#: Zarr arrays (zarr_io.py): (name, extensions, writable), as the C++ registry's entries.
ZARR = ("Zarr", (".zarr",), True)


def volume_formats():
    """[(name, extensions, writable)]: the C++ registry's formats, then Zarr."""
    return [(name, tuple(exts), bool(writable)) for name, exts, writable in _core._formats()] + [
        ZARR
    ]


def output_suffixes():
    """The extensions vs.save writes, in registry order (".nrrd", ".nii", ..., ".zarr")."""
    return tuple(e for _, exts, writable in volume_formats() if writable for e in exts)


def input_suffixes():
    """The extensions vs.load reads."""
    return tuple(e for _, exts, _ in volume_formats() for e in exts)


def is_zarr_name(path):
    """Whether `path` ends in a Zarr extension (a trailing "/" allowed)."""
    if not isinstance(path, (str, bytes, os.PathLike)):
        return False
    return os.fsdecode(path).rstrip("/").endswith(ZARR[1])


def listed(suffixes):
    """".a, .b or .c" for docstrings and messages."""
    return ", ".join(suffixes[:-1]) + " or " + suffixes[-1] if len(suffixes) > 1 else suffixes[0]
