"""volsample.distributed's Zarr store: where voxelize_to_zarr writes, how each chunk is written,
and the state that lets an interrupted run be found again and resumed (docs/DISTRIBUTED.md,
"Resuming an interrupted run").

On disk, for a path store NAME (a local or shared file system):

    .NAME.in-progress/                 the array while the run goes (a deterministic name beside
                                       NAME, so a later call finds it), renamed to NAME at the end
        .zarray, i/j/k                 the Zarr array and its chunks
        .volsample-run/run             the run record (JSON): the fingerprint of the scene and of
                                       every option that changes a byte, and the task group
        .volsample-run/done/t-I-J-K    one marker per finished task (JSON: its block, and each
                                       chunk it stored with its size and CRC-32), written after
                                       the task's chunks
        .volsample-run/tmp/            chunk files being written, renamed into place when whole

A URL or store object holds the same keys in place (object stores have no rename). At the end
the attributes are written, .volsample-run is removed, and (path stores) the folder is renamed.

Guarantees: a chunk file of a path store is complete or absent (written to tmp/, then
os.replace); a task counts as finished only through its marker, and a resumed run keeps a
finished task's chunks only when each one is there with the size and CRC-32 its marker records
(a truncated or damaged chunk makes the task run again), so stores whose writes are not atomic
(an object store's PUT is; fsspec's local files are not) resume correctly too.
"""

import hashlib
import json
import os
import shutil
import uuid
import zlib

import numpy as np

from . import _core
from ._core import Error, __version__
from . import zarr_io

RUN_DIR = ".volsample-run"
RECORD_KEY = RUN_DIR + "/run"
DONE_DIR = RUN_DIR + "/done"
RECORD_FORMAT = 1


def in_progress_path(final):
    """The deterministic in-progress name beside a path store's final name."""
    parent, name = os.path.split(final.rstrip("/"))
    return os.path.join(parent, f".{name}.in-progress")


# --------------------------------------------------------------------------------------------
# Stores: plain files (a path) or a zarr store mapping (a URL, a store object)


class LocalDir:
    """A Zarr array folder written with plain file operations; each file goes through a
    temporary name in .volsample-run/tmp and os.replace, so it is complete or absent."""

    def __init__(self, root):
        self.root = root

    def describe(self):
        return self.root

    def _path(self, key):
        return os.path.join(self.root, *key.split("/"))

    def _mkdirs(self, folder):
        # Only below the root: a run whose folder was removed (the call failed) writes nothing.
        missing = []
        while folder != self.root and not os.path.isdir(folder):
            missing.append(folder)
            folder = os.path.dirname(folder)
        for f in reversed(missing):
            try:
                os.mkdir(f)
            except FileExistsError:  # another task made it meanwhile
                pass

    def write(self, key, data):
        path = self._path(key)
        self._mkdirs(os.path.dirname(path))
        tmp = os.path.join(self.root, RUN_DIR, "tmp", uuid.uuid4().hex)
        try:
            with open(tmp, "wb") as f:
                f.write(data)
            os.replace(tmp, path)
        except BaseException:
            try:
                os.unlink(tmp)
            except OSError:
                pass
            raise

    def read(self, key):
        try:
            with open(self._path(key), "rb") as f:
                return f.read()
        except (FileNotFoundError, NotADirectoryError, IsADirectoryError):
            return None

    def delete(self, key):
        try:
            os.unlink(self._path(key))
        except (FileNotFoundError, NotADirectoryError):
            pass

    def listdir(self, key):
        try:
            return os.listdir(self._path(key))
        except (FileNotFoundError, NotADirectoryError):
            return []

    def start(self):
        os.makedirs(os.path.join(self.root, RUN_DIR, "tmp"), exist_ok=True)
        os.makedirs(os.path.join(self.root, DONE_DIR), exist_ok=True)

    def remove_run_state(self):
        shutil.rmtree(os.path.join(self.root, RUN_DIR), ignore_errors=True)

    def clear(self):
        """Removes everything (a fresh run's start; start() makes the folder again)."""
        shutil.rmtree(self.root, ignore_errors=True)


class MappingStore:
    """A zarr store (an FSStore for a URL, or the store object given), keys written with
    store[key] = bytes (an object store's PUT is atomic; the markers' CRC-32 cover the rest)."""

    def __init__(self, store, storage_options=None):
        self.store = store
        self.storage_options = storage_options
        self._mapping = None

    def __getstate__(self):
        return {"store": self.store, "storage_options": self.storage_options}

    def __setstate__(self, state):
        self.__init__(state["store"], state["storage_options"])

    def describe(self):
        return self.store if isinstance(self.store, str) else type(self.store).__name__

    @property
    def mapping(self):
        if self._mapping is None:
            if isinstance(self.store, str):
                import zarr.storage

                self._mapping = zarr.storage.FSStore(self.store, **(self.storage_options or {}))
            else:
                self._mapping = self.store
        return self._mapping

    def write(self, key, data):
        self.mapping[key] = data

    def read(self, key):
        try:
            return bytes(self.mapping[key])
        except KeyError:
            return None

    def delete(self, key):
        try:
            del self.mapping[key]
        except KeyError:
            pass

    def listdir(self, key):
        try:
            return list(self.mapping.listdir(key))
        except (KeyError, OSError):
            return []

    def start(self):
        pass

    def remove_run_state(self):
        import zarr.storage

        zarr.storage.rmdir(self.mapping, RUN_DIR)

    def clear(self):
        """Removes every key (a fresh run's start)."""
        import zarr.storage

        zarr.storage.rmdir(self.mapping)


class Target:
    """Where the tasks write: the zarr array (opened by zarr) and its store (written by us)."""

    def __init__(self, store, storage_options=None):
        self.store = store
        self.storage_options = storage_options

    def open(self, mode="r+", **kwargs):
        import zarr

        if isinstance(self.store, str) and self.storage_options:
            kwargs["storage_options"] = self.storage_options
        return zarr.open_array(self.store, mode=mode, **kwargs)

    def open_group(self, mode="r"):
        import zarr

        kwargs = {}
        if isinstance(self.store, str) and self.storage_options:
            kwargs["storage_options"] = self.storage_options
        return zarr.open_group(self.store, mode=mode, **kwargs)

    def files(self):
        import zarr.storage as zs

        if isinstance(self.store, str) and "://" not in self.store:
            return LocalDir(self.store)
        if type(self.store) is zs.DirectoryStore and not self.store.normalize_keys:
            return LocalDir(self.store.path)
        return MappingStore(self.store, self.storage_options)


def check_store(store, storage_options=None):
    """(final path or None, target): a path store is written beside itself and renamed; other
    stores are written in place."""
    import zarr.storage as zs

    if isinstance(store, (str, bytes, os.PathLike)):
        path = os.fsdecode(store)
        if path.startswith("memory://"):
            raise Error(f"store {path}: an in-memory store is private to each worker process; "
                        "give a path or URL that every worker reaches")
        if "://" in path and not path.startswith("file://"):
            return None, Target(path, storage_options)  # an object store: written in place
        path = path[len("file://"):] if path.startswith("file://") else path
        path = os.path.abspath(path)
        parent = os.path.dirname(path)
        if not os.path.isdir(parent):
            raise Error(f"store {path}: the folder {parent} does not exist")
        zarr_io.check_replaceable(path)
        return path, None
    if isinstance(store, (zs.DirectoryStore, zs.FSStore)):
        return None, Target(store)
    raise Error(
        f"store must be a path, a URL (fsspec: s3://, gs://, ...) or a zarr DirectoryStore / "
        f"FSStore that every worker reaches (got {type(store).__name__}: an in-memory store "
        "cannot be shared by worker processes)"
    )


# --------------------------------------------------------------------------------------------
# Chunks: encoded as zarr encodes them (local folders: by the C++ encoder, the same bytes),
# written one by one, checked by size and CRC-32


class Layout:
    """What a task needs to encode its chunks (the array's .zarray, known on the client).

    A pyramid level (`level` k of an OME-Zarr group) is the array under "k/", declared (z, y, x)
    in C order (`zyx`): the same chunk bytes (x fastest), chunk (i, j, k) stored as "k/j/i"."""

    def __init__(self, shape, chunks, dtype, compressor, separator, level=None):
        self.shape, self.chunks = tuple(shape), tuple(chunks)
        self.dtype, self.compressor, self.separator = np.dtype(dtype), compressor, separator
        self.cpp_codec = cpp_codec(compressor)  # (codec, clevel) of the C++ encoder, or None
        self.level = level
        self.zyx = level is not None
        self.prefix = "" if level is None else f"{level}/"

    def key(self, index):
        index = tuple(reversed(index)) if self.zyx else index
        return self.prefix + self.separator.join(str(int(i)) for i in index)

    def marker_key(self, lo):
        return marker_key(lo, self.chunks, self.level)

    def chunk_indices(self, lo, hi):
        ranges = [range(l // c, -(-h // c)) for l, h, c in zip(lo, hi, self.chunks)]
        return [(i, j, k) for k in ranges[2] for j in ranges[1] for i in ranges[0]]

    def encode(self, data):
        """A chunk's stored bytes: F order (x fastest; for zyx the C order of (z, y, x)),
        padded with 0 past the grid, then compressed."""
        if data.shape == self.chunks:
            buf = np.asfortranarray(data, dtype=self.dtype)
        else:
            buf = np.zeros(self.chunks, dtype=self.dtype, order="F")
            buf[tuple(slice(0, n) for n in data.shape)] = data
        if self.zyx:
            buf = buf.T  # C-contiguous (z, y, x): the same bytes
        if self.compressor is None:
            return buf.tobytes(order="A")
        return bytes(self.compressor.encode(buf))


def cpp_codec(compressor):
    """(codec, clevel) when the C++ Zarr encoder (io/zarr.h, what vs.save and the CLI use) makes
    the bytes numcodecs makes for `compressor`: Blosc lz4 with byte shuffle and automatic blocks,
    Zlib, or none; else None (the compressor's own encode() is used)."""
    if compressor is None:
        return ("none", 0)
    config = compressor.get_config() if hasattr(compressor, "get_config") else None
    if not isinstance(config, dict):
        return None
    if (config.get("id") == "blosc" and config.get("cname") == "lz4" and config.get("shuffle") == 1
            and config.get("blocksize") == 0 and config.get("clevel") in range(1, 10)):
        return ("blosc", int(config["clevel"]))
    if config.get("id") == "zlib" and config.get("level") in range(1, 10):
        return ("zlib", int(config["level"]))
    return None


def write_chunks(files, layout, data, lo, hi, resumed, cpp=True):
    """Stores each chunk of block [lo, hi) (voxels `data`) that holds a non-zero voxel, as zarr
    with write_empty_chunks=False would; returns [[i, j, k, nbytes, crc32]] of those stored. On a
    resumed run an all-zero chunk left by an earlier try is deleted.

    Local folders with a codec the C++ encoder has (`cpp`, the default) go through
    _core._write_zarr_chunks: the codec vs.save and the CLI use, the same bytes as numcodecs',
    each file written atomically the same way; other stores and codecs through numcodecs here."""
    if (cpp and isinstance(files, LocalDir) and layout.cpp_codec is not None
            and data.dtype == layout.dtype and data.dtype.name in ("uint8", "uint16", "float32")):
        from ._core import _write_zarr_chunks

        codec, clevel = layout.cpp_codec
        stored = _write_zarr_chunks(files.root, os.path.join(files.root, RUN_DIR, "tmp"),
                                    np.asfortranarray(data), list(lo), list(layout.shape),
                                    list(layout.chunks), codec, clevel, layout.zyx, layout.prefix,
                                    layout.separator, bool(resumed))
        return [list(s) for s in stored]
    stored = []
    for index in layout.chunk_indices(lo, hi):
        c0 = [i * c for i, c in zip(index, layout.chunks)]
        c1 = [min(a + c, n) for a, c, n in zip(c0, layout.chunks, layout.shape)]
        part = data[tuple(slice(a - l, b - l) for a, b, l in zip(c0, c1, lo))]
        key = layout.key(index)
        if not part.any():  # as zarr's all_equal(0, chunk): -0.0 counts as 0
            if resumed:
                files.delete(key)
            continue
        encoded = layout.encode(part)
        files.write(key, encoded)
        stored.append([*map(int, index), len(encoded), zlib.crc32(encoded)])
    return stored


def marker_key(lo, chunks, level=None):
    """The marker of the task whose block starts at `lo` (of pyramid level `level`: "Lk-t-...")."""
    name = "t-" + "-".join(str(l // c) for l, c in zip(lo, chunks))
    return DONE_DIR + "/" + (name if level is None else f"L{level}-{name}")


def write_marker(files, layout, lo, hi, stored):
    body = {"lo": list(lo), "hi": list(hi), "chunks": stored}
    files.write(layout.marker_key(lo), json.dumps(body, separators=(",", ":")).encode())


def kept_chunks(files, layout, lo, hi):
    """The chunk count of a finished task whose marker and chunks are all intact, else None (the
    task runs again: no marker, a marker cut short, a chunk missing, truncated or changed)."""
    raw = files.read(layout.marker_key(lo))
    if raw is None:
        return None
    try:
        body = json.loads(raw)
        if body["lo"] != list(lo) or body["hi"] != list(hi):
            return None
        entries = [(tuple(e[:3]), int(e[3]), int(e[4])) for e in body["chunks"]]
    except (ValueError, KeyError, TypeError, IndexError):
        return None
    for index, nbytes, crc in entries:
        data = files.read(layout.key(index))
        if data is None or len(data) != nbytes or zlib.crc32(data) != crc:
            return None
    return len(entries)


# --------------------------------------------------------------------------------------------
# The run record: what a resumed run must share with the run it continues


def _scene_files(state):
    """{path: [size, mtime_ns]} of the files a scene recipe names (meshes, volumes, atom and
    array files, a "like" reference), so that a changed input file refuses the resume."""
    names, base = [], None
    if state and state[0] == "scene" and len(state) >= 4:
        base = state[3]

        def walk(v, key=""):
            if isinstance(v, dict):
                for k, x in v.items():
                    walk(x, k)
            elif isinstance(v, list):
                for x in v:
                    walk(x, key)
            elif isinstance(v, str) and (key == "like" or key.endswith("file")):
                names.append(v)

        try:
            walk(json.loads(state[1]))
        except ValueError:
            pass
    elif state and state[0] == "mesh":
        names.append(state[1])
    files = {}
    for n in names:
        p = n if os.path.isabs(n) or base is None else os.path.join(base, n)
        try:
            st = os.stat(p)
            files[os.path.abspath(p)] = [st.st_size, st.st_mtime_ns]
        except OSError:
            files[os.path.abspath(p)] = None
    return files


def compressor_config(compressor):
    import zarr.storage

    if isinstance(compressor, str) and compressor == "default":
        compressor = zarr.storage.default_compressor
    return None if compressor is None else compressor.get_config()


def ome_codec(compressor):
    """(codec, clevel, numcodecs compressor) of an OME-Zarr pyramid: the codecs the C++ writer
    has (io/zarr.h), so its metadata and chunks are the ones `voxelize --levels` writes."""
    import numcodecs

    if isinstance(compressor, str) and compressor == "default":
        return "blosc", 5, numcodecs.Blosc(cname="lz4", clevel=5, shuffle=numcodecs.Blosc.SHUFFLE,
                                           blocksize=0)
    if compressor is None:
        return "none", 5, None
    config = compressor.get_config() if hasattr(compressor, "get_config") else None
    if (config and config.get("id") == "blosc" and config.get("cname") == "lz4"
            and config.get("shuffle") == numcodecs.Blosc.SHUFFLE and config.get("blocksize") == 0
            and 1 <= int(config.get("clevel", 0)) <= 9):
        return "blosc", int(config["clevel"]), compressor
    if config and config.get("id") == "zlib" and 1 <= int(config.get("level", 0)) <= 9:
        return "zlib", int(config["level"]), compressor
    raise Error(f"an OME-Zarr pyramid takes compressor \"default\", None, "
                f"numcodecs.Blosc(cname=\"lz4\", clevel=1..9, shuffle=Blosc.SHUFFLE, blocksize=0) "
                f"or numcodecs.Zlib(level=1..9), the codecs of the C++ writer (got {compressor!r})")


def fingerprint(sc, out_dtype, metadata, chunks, compressor, separator, levels=None):
    """Every input that changes a stored byte, by name (JSON values); `levels`: the OME-Zarr
    pyramid's level count (None: one Zarr array)."""
    state = sc.__getstate__()
    recipe = state[1] if state and state[0] == "scene" else repr(state)
    meta = dict(metadata)
    keys = _core._registry()["provenance_keys"]
    fp = {
        "volsample": __version__,
        "scene": hashlib.sha256(str(recipe).encode()).hexdigest(),
        "files": _scene_files(state),
        "grid": {"shape": list(sc.shape), "affine": np.asarray(sc.affine).tolist()},
        "model": meta.pop(keys["model"], None),
        "dtype": np.dtype(out_dtype).name,
        "filter": meta.pop(keys["filter"], None),
        "radius": meta.pop(keys["radius"], None),
        "sigma": meta.pop(keys["sigma"], None),
        "metadata": meta,
        "chunks": list(chunks),
        "compressor": compressor_config(compressor),
        "dimension_separator": separator,
    }
    if levels is not None:
        fp["levels"] = int(levels)
    return json.loads(json.dumps(fp))


def _short(v, width=60):
    s = json.dumps(v)
    return s if len(s) <= width else s[: width - 3] + "..."


def differences(old, new):
    """What differs between two fingerprints, as a readable list."""
    out = []
    for key in list(new) + [k for k in old if k not in new]:
        a, b = old.get(key), new.get(key)
        if a == b:
            continue
        if key == "scene":
            out.append("the scene")
        elif key == "files":
            changed = sorted(set(a or {}) ^ set(b)) + sorted(
                p for p in set(a or {}) & set(b) if a[p] != b[p])
            out.append("the files the scene names (" + ", ".join(changed) + ")")
        elif key == "metadata":
            keys = sorted(k for k in set(a or {}) | set(b) if (a or {}).get(k) != b.get(k))
            out.append("the scene's metadata (" + ", ".join(keys) + ")")
        else:
            out.append(f"{key} ({_short(a)} there, {_short(b)} now)")
    return out


def write_record(files, fp, group, groups=None):
    """`group`: chunks per task (level 0's); `groups`: each pyramid level's."""
    body = {"format": RECORD_FORMAT, "fingerprint": fp, "group": list(group)}
    if groups is not None:
        body["groups"] = [list(g) for g in groups]
    files.write(RECORD_KEY, json.dumps(body, indent=1).encode())


def matching_record(files, fp, where):
    """The run record of an interrupted run of the same job (fingerprint `fp`), or None when the
    store holds none; volsample.Error when it is another format's or another job's."""
    record = read_record(files)
    if record is None:
        return None
    if record.get("format") != RECORD_FORMAT:
        raise Error(f"{where}: resume=True found an interrupted run recorded in another format "
                    f"({record.get('format')!r}; this volsample writes "
                    f"{RECORD_FORMAT}); resume=False replaces it")
    diff = differences(record.get("fingerprint") or {}, fp)
    if diff:
        raise Error(f"{where}: resume=True found an interrupted run of another job: it differs in "
                    + "; ".join(diff) + "; resume=False replaces it")
    return record


def read_record(files):
    """The run record (a dict; its "format" is checked by the caller), or None when there is
    none or it is unreadable (a run killed while starting, before its first task)."""
    raw = files.read(RECORD_KEY)
    if raw is None:
        return None
    try:
        body = json.loads(raw)
    except ValueError:
        return None
    return body if isinstance(body, dict) else None


def finished_markers(files):
    """The names of the finished tasks' markers (t-I-J-K)."""
    return set(files.listdir(DONE_DIR))
