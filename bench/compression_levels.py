#!/usr/bin/env python3
"""Seconds against bytes for the gzip formats' levels (docs/FORMATS.md, "Compression").

Voxelizes a mesh once into a raw NRRD, then deflates its samples in 1 MiB blocks (what the
parallel gzip writer does, src/io/gzip_writer.cpp) with zlib at every level and, for comparison,
with libdeflate (Debian's libdeflate0, through ctypes) when it is installed. Prints one-core
throughput (CPU time, so a busy machine moves it less than wall time) and the compression ratio;
then times the whole `volsample voxelize` command at fast, default and best.

    python3 bench/compression_levels.py [--mesh M] [--res N] [--volsample build/volsample]
"""

import argparse
import ctypes
import ctypes.util
import os
import subprocess
import tempfile
import time
import zlib

BLOCK = 1 << 20


def samples(path):
    with open(path, "rb") as f:
        data = f.read()
    return data[data.index(b"\n\n") + 2:]


def zlib_block(level):
    def run(block):
        c = zlib.compressobj(level, zlib.DEFLATED, -15)
        return len(c.compress(block)) + len(c.flush(zlib.Z_SYNC_FLUSH))
    return run


def libdeflate_block(level):
    name = ctypes.util.find_library("deflate")
    if not name:
        return None
    lib = ctypes.CDLL(name)
    lib.libdeflate_alloc_compressor.restype = ctypes.c_void_p
    lib.libdeflate_deflate_compress.restype = ctypes.c_size_t
    lib.libdeflate_deflate_compress.argtypes = [ctypes.c_void_p, ctypes.c_char_p, ctypes.c_size_t,
                                                ctypes.c_void_p, ctypes.c_size_t]
    comp = lib.libdeflate_alloc_compressor(level)
    out = ctypes.create_string_buffer(2 * BLOCK)

    def run(block):
        return lib.libdeflate_deflate_compress(comp, block, len(block), out, 2 * BLOCK)
    return run


def measure(data, run):
    blocks = [data[i:i + BLOCK] for i in range(0, len(data), BLOCK)]
    t = time.process_time()
    n = sum(run(b) for b in blocks)
    return len(data) / (time.process_time() - t) / 1e6, len(data) / n


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser()
    ap.add_argument("--mesh", default=os.path.join(here, "..", "..", "shared", "data", "meshes",
                                                   "bunny00.off"))
    ap.add_argument("--res", type=int, default=512)
    ap.add_argument("--volsample", default=os.path.join(here, "..", "build", "volsample"))
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        raw = os.path.join(d, "raw.nrrd")
        subprocess.run([a.volsample, "voxelize", a.mesh, "--res", str(a.res), "-o", raw,
                        "--encoding", "raw", "-q"], check=True)
        data = samples(raw)
        print(f"{a.mesh} at --res {a.res}: {len(data) / 1e6:.0f} MB of samples")
        print("codec       level  MB/s (1 core)  ratio")
        for level in range(1, 10):
            mbs, ratio = measure(data, zlib_block(level))
            print(f"zlib        {level:5d}  {mbs:13.0f}  {ratio:5.1f}")
        for level in (1, 2, 4, 6, 9):
            run = libdeflate_block(level)
            if run:
                mbs, ratio = measure(data, run)
                print(f"libdeflate  {level:5d}  {mbs:13.0f}  {ratio:5.1f}")
        print("whole command (wall s, bytes):")
        for setting in ("fast", "default", "best"):
            out = os.path.join(d, f"{setting}.nrrd")
            t = time.perf_counter()
            subprocess.run([a.volsample, "voxelize", a.mesh, "--res", str(a.res), "-o", out,
                            "--compression", setting, "-q"], check=True)
            print(f"  --compression {setting:7s} {time.perf_counter() - t:6.2f} s "
                  f"{os.path.getsize(out):12d} bytes")


if __name__ == "__main__":
    main()
