#!/usr/bin/env python3
"""Seconds against bytes for the gzip formats' levels (docs/FORMATS.md, "Compression").

Voxelizes a mesh once into a raw NRRD, then deflates its samples in 1 MiB blocks (what the
parallel gzip writer does, src/io/gzip_writer.cpp) with zlib at every level and, for comparison,
with libdeflate (Debian's libdeflate0, through ctypes) when it is installed, and with ISA-L's
igzip command (Debian's `isal`; one thread, one stream) at its levels 0-3. Prints one-core
throughput (CPU time, so a busy machine moves it less than wall time) and the compression ratio;
then times the whole `volsample voxelize` command (wall and CPU seconds, bytes) with the raw
encoding and at fast, default, best and zlib's levels 1, 3 and 6, alternating RUNS times.

    python3 bench/compression_levels.py [--mesh M] [--res N] [--filter cell --dtype float32]
                                        [--runs 3] [--volsample build/volsample]
"""

import argparse
import ctypes
import ctypes.util
import os
import resource
import shutil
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


def igzip(path, level):
    """One-core MB/s and ratio of ISA-L's igzip command on the samples file."""
    if not shutil.which("igzip"):
        return None
    size = os.path.getsize(path)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    out = subprocess.run(["igzip", "-T", "1", f"-{level}", "-c", path], check=True,
                         stdout=subprocess.PIPE).stdout
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return size / max(cpu, 1e-6) / 1e6, size / len(out)


def command(argv):
    """Wall and CPU seconds of one child process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    subprocess.run(argv, check=True)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser()
    ap.add_argument("--mesh", default=os.path.join(here, "..", "..", "shared", "data", "meshes",
                                                   "bunny00.off"))
    ap.add_argument("--res", type=int, default=512)
    ap.add_argument("--filter", default=None, help="e.g. cell")
    ap.add_argument("--dtype", default=None, help="e.g. float32")
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--volsample", default=os.path.join(here, "..", "build", "volsample"))
    a = ap.parse_args()
    base = [a.volsample, "voxelize", a.mesh, "--res", str(a.res), "-q"]
    if a.filter:
        base += ["--filter", a.filter]
    if a.dtype:
        base += ["--dtype", a.dtype]
    with tempfile.TemporaryDirectory() as d:
        raw = os.path.join(d, "raw.nrrd")
        subprocess.run(base + ["-o", raw, "--encoding", "raw"], check=True)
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
        samples_file = os.path.join(d, "samples.raw")
        with open(samples_file, "wb") as f:
            f.write(data)
        for level in range(4):
            got = igzip(samples_file, level)
            if got:
                print(f"ISA-L igzip {level:5d}  {got[0]:13.0f}  {got[1]:5.1f}")
        os.remove(samples_file)
        settings = [("raw", ["--encoding", "raw"])] + [
            (s, ["--compression", s]) for s in ("fast", "default", "best", "1", "3", "6")]
        times = {name: [] for name, _ in settings}
        sizes = {}
        for _ in range(a.runs):
            for name, extra in settings:
                out = os.path.join(d, f"{name}.nrrd")
                times[name].append(command(base + ["-o", out] + extra))
                sizes[name] = os.path.getsize(out)
                os.remove(out)
        print(f"whole command, best of {a.runs} (wall s, CPU s, bytes):")
        for name, _ in settings:
            wall = min(t[0] for t in times[name])
            cpu = min(t[1] for t in times[name])
            print(f"  {name:8s} {wall:6.2f} s {cpu:6.2f} s {sizes[name]:12d} bytes")


if __name__ == "__main__":
    main()
