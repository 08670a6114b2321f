#!/usr/bin/env python3
"""Turns Google Benchmark JSON (bench/run.sh) into the tables of docs/BENCHMARKS.md.

    bench/summarize.py BENCH.json [CLI_TIMES.tsv]

Uses the median of the repetitions when the JSON has aggregates, else the
single run. CLI_TIMES.tsv (from run.sh) has lines "model<TAB>seconds...".
"""
import json
import re
import statistics
import sys


def load(path):
    with open(path) as f:
        data = json.load(f)
    runs = {}
    for b in data["benchmarks"]:
        agg = b.get("aggregate_name")
        if agg not in (None, "median"):
            continue
        name = re.sub(r"/real_time(_median)?$", "", b["run_name"] if "run_name" in b else b["name"])
        if agg is None and name in runs:
            continue  # keep the median when both are present
        runs[name] = b
    return data.get("context", {}), runs


def seconds(b):
    scale = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}[b.get("time_unit", "ns")]
    return b["real_time"] * scale


def mps(x):
    return f"{x / 1e6:.0f}"


def table(header, rows):
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


def main():
    ctx, runs = load(sys.argv[1])
    print(f"host: {ctx.get('host_name', '?')}, {ctx.get('num_cpus', '?')} CPUs at "
          f"{ctx.get('mhz_per_cpu', '?')} MHz, load average {ctx.get('load_avg', '?')}\n")

    # 1. Per primitive and model.
    prims, models = [], []
    for name in runs:
        m = re.match(r"voxelize/([^/]+)/([^/]+)/uint8/threads:(\d)", name)
        if m:
            if m.group(1) not in prims:
                prims.append(m.group(1))
            if m.group(2) not in models:
                models.append(m.group(2))
    rows = []
    for p in prims:
        point2 = runs.get(f"voxelize/{p}/point/uint8/threads:2")
        for mo in models:
            r1 = runs.get(f"voxelize/{p}/{mo}/uint8/threads:1")
            r2 = runs.get(f"voxelize/{p}/{mo}/uint8/threads:2")
            if not r2:
                continue
            band = r2["band"]
            rate2 = band / seconds(r2)
            rate1 = band / seconds(r1) if r1 else None
            vs_point = (rate2 / (point2["band"] / seconds(point2))) if point2 and mo != "point" else None
            rows.append([p, mo, f"{band:.0f}", f"{seconds(r2) * 1e3:.3f}",
                         mps(rate1) if rate1 else "-", mps(rate2),
                         f"{rate2 / rate1:.2f}" if rate1 else "-",
                         f"{vs_point:.2f}" if vs_point else "-"])
    print("## Band voxels per second (M/s), uint8\n")
    print(table(["primitive", "model", "band voxels", "ms (2 thr)", "M/s 1 thr", "M/s 2 thr",
                 "2 thr / 1 thr", "rate / point model"], rows))

    rows = []
    for name, b in runs.items():
        m = re.match(r"voxelize/([^/]+)/distance/(uint16|float32)/threads:2", name)
        if m:
            u8 = runs.get(f"voxelize/{m.group(1)}/distance/uint8/threads:2")
            rate = b["band"] / seconds(b)
            rows.append([m.group(1), m.group(2), mps(rate),
                         f"{rate / (u8['band'] / seconds(u8)):.2f}" if u8 else "-"])
    if rows:
        print("\n## Output types (distance model, 2 threads)\n")
        print(table(["primitive", "dtype", "M/s", "rate / uint8"], rows))

    # 2. Scaling.
    rows = []
    for name, b in runs.items():
        m = re.match(r"scaling/sphere/([^/]+)/r:(\d+)/threads:2", name)
        if m:
            t = seconds(b)
            one = runs.get(f"scaling/sphere/{m.group(1)}/r:{m.group(2)}/threads:1")
            rows.append([m.group(1), m.group(2), f"{b['band']:.0f}", f"{b['interior']:.0f}",
                         f"{t * 1e3:.2f}", f"{t * 1e9 / b['band']:.2f}", mps(b["band"] / t),
                         f"{seconds(one) * 1e3:.2f}" if one else "-",
                         f"{seconds(one) / t:.2f}" if one else "-"])
    print("\n## Scaling: sphere of radius r on a (2r+16)^3 uint8 grid, 2 threads\n")
    print(table(["model", "r", "band voxels", "interior voxels", "ms", "ns / band voxel",
                 "M band/s", "ms 1 thr", "speed-up 2 thr"], rows))

    # 3. Interior fill vs memset.
    rows = []
    for name, b in runs.items():
        m = re.match(r"interior/grid:(\d+)/uint8/threads:(\d)", name)
        if m:
            n, thr = m.group(1), m.group(2)
            fill = b["interior"] / seconds(b)
            peers = [runs.get(f"memset/grid:{n}/uint8/threads:{thr}"),
                     runs.get(f"memset_lines/grid:{n}/uint8/threads:{thr}")]
            rates = [float(p["bytes_per_second"]) if p else None for p in peers]
            rows.append([n, f"{int(n) ** 3 / 1e6:.1f}", thr, f"{fill / 1e9:.2f}"]
                        + [f"{r / 1e9:.2f}" if r else "-" for r in rates]
                        + [f"{fill / r:.2f}" if r else "-" for r in rates])
    print("\n## Interior fill (every brick deep inside) vs memset of the same buffer\n")
    print(table(["grid", "MB", "threads", "fill GB/s", "memset GB/s", "memset per row GB/s",
                 "fill / memset", "fill / memset per row"], rows))

    if len(sys.argv) > 2:
        rows = []
        with open(sys.argv[2]) as f:
            for line in f:
                parts = line.split()
                if len(parts) >= 2:
                    ts = [float(x) for x in parts[1:]]
                    rows.append([parts[0], len(ts), f"{min(ts):.3f}", f"{statistics.median(ts):.3f}"])
        print("\n## CLI end to end: volsample voxelize examples/primitives.json (wall seconds)\n")
        print(table(["model", "runs", "min s", "median s"], rows))


if __name__ == "__main__":
    main()
