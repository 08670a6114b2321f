#!/usr/bin/env python3
"""Writes the seed corpora fuzz/corpus/<target>/ from the tests' kinds of input.

Small files only (libFuzzer mutates them): the examples' scenes (their file
references renamed to the files the scene target provides), hand-made NRRD,
NIfTI-1/2, mesh and XYZ files like the ones tests/*.cpp build. Run from
anywhere; existing seeds of the same name are overwritten, other files (the
regression inputs of fixed findings) are kept.
"""
import base64, gzip, json, pathlib, re, struct

root = pathlib.Path(__file__).resolve().parent.parent
out = root / "fuzz" / "corpus"


def put(target, name, data):
    d = out / target
    d.mkdir(parents=True, exist_ok=True)
    (d / name).write_bytes(data if isinstance(data, bytes) else data.encode())


# --- scene: every example, with its files pointed at the harness's own
for p in sorted((root / "examples").glob("*.json")):
    text = p.read_text()
    text = re.sub(r'"file": *"[^"]*\.off"', '"file": "mesh.off"', text)
    text = re.sub(r'"file": *"[^"]*\.nii(\.gz)?"', '"file": "vol.nrrd"', text)
    text = re.sub(r'"file": *"[^"]*\.xyz"', '"file": "mol.xyz"', text)
    put("scene", p.name, text)
put("scene", "every-type.json", json.dumps({
    "grid": {"dims": [16, 16, 16], "origin": [0, 0, 0], "spacing": [1, 1, 1]},
    "filter": {"kernel": "gaussian", "radius": 2, "sigma": 0.8}, "model": "paper", "dtype": "uint16",
    "objects": [
        {"type": "sphere", "center": [8, 8, 8], "radius": 3, "scale": 1.5, "rotate": [10, 20, 30]},
        {"type": "box", "center": [4, 4, 4], "size": [2, 3, 4], "rotate": {"axis": [1, 1, 0], "angle_deg": 30}},
        {"type": "cylinder", "base": [2, 2, 2], "top": [2, 2, 9], "radius": 1},
        {"type": "cone", "base": [10, 10, 2], "apex": [10, 10, 8], "radius": 2},
        {"type": "torus", "center": [8, 8, 8], "axis": [0, 0, 1], "major": 4, "minor": 1},
        {"type": "disk", "center": [8, 8, 3], "normal": [0, 1, 1], "radius": 3, "thickness": 0},
        {"type": "polygon", "vertices": [[1, 1, 1], [5, 1, 1], [5, 5, 1], [3, 2, 1], [1, 5, 1]]},
        {"type": "segment", "a": [1, 1, 1], "b": [9, 9, 9], "radius": 0.5},
        {"type": "polyline", "points": [[1, 1, 1], [5, 9, 2], [9, 1, 3]], "radius": 0.7},
        {"type": "mesh", "file": "mesh.off", "scale": 4, "translate": [4, 4, 4], "solid": "auto"},
        {"type": "volume", "name": "scan", "file": "vol.nrrd", "window": {"percentiles": [1, 99], "ignore_zero": True},
         "interpolation": "tricubic", "spacing": 2},
        {"type": "volume", "file": "mol.xyz", "window": [0, 1]},
        {"type": "csg", "op": "difference", "algebra": "product", "children": [
            {"type": "csg", "op": "intersection", "children": [
                {"type": "box", "min": [0, 0, 0], "max": [8, 8, 8]},
                {"type": "sphere", "center": [4, 4, 4], "radius": 5}]},
            {"type": "sphere", "center": [8, 8, 8], "radius": 2, "pivot": [0, 0, 0], "scale": 2}]},
    ],
    "camera": {"type": "orthographic", "eye": [8, 8, 40], "look_at": [8, 8, 8], "up": [0, 1, 0], "width": 20},
    "lights": [{"type": "point", "position": [0, 0, 30], "color": [1, 1, 1], "intensity": 0.8},
               {"type": "directional", "direction": [0, 0, -1]}],
    "render": {"mode": "dvr", "width": 8, "height": 8, "antialias": "coverage", "hits": "tricubic",
               "transfer_function": [{"value": 0.2, "color": [1, 0, 0], "opacity": 0},
                                     {"value": 0.8, "color": [1, 1, 0], "opacity": 0.5}],
               "volume_shading": "none", "opacity_cutoff": 0.9},
}, indent=1))
put("scene", "grid-from.json", json.dumps({
    "grid": {"from": "scan"},
    "objects": [{"type": "volume", "name": "scan", "file": "vol.nrrd", "window": {"level": 100, "width": 50}},
                {"type": "sphere", "center": [1, 1, 1], "radius": 1, "material": {"color": [1, 0, 0], "shininess": 3}}],
    "render": {"tracer": "analytic", "spp": 4, "normals": "catmull-rom", "shading": "flat"}}))

# --- nrrd
def nrrd(header, data):
    return ("NRRD0004\n" + header + "\n").encode() + data
put("nrrd", "raw-uchar.nrrd", nrrd("type: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n", bytes(range(8))))
put("nrrd", "gzip-float.nrrd", nrrd(
    "type: float\ndimension: 3\nspace: left-posterior-superior\nsizes: 3 2 2\n"
    "space directions: (0.5,0,0) (0,-1,0) (0,0,2)\nspace origin: (1,2,3)\nendian: little\n"
    "encoding: gzip\nvolsample_model:=distance\n", gzip.compress(struct.pack("<12f", *[i / 11 for i in range(12)]))))
put("nrrd", "ascii-short.nrrd", nrrd(
    "type: short\ndimension: 3\nsizes: 2 2 1\nspacings: 1 2 3\naxis mins: 0 0 0\ncenters: cell cell cell\n"
    "encoding: ascii\n", b"1 -2 3,4\n"))
put("nrrd", "big-ushort-skip.nrrd", nrrd(
    "type: unsigned short\ndimension: 3\nsizes: 2 1 2\nendian: big\nencoding: raw\nline skip: 1\nbyte skip: 2\n",
    b"junk\n\0\0" + struct.pack(">4H", 1, 2, 65535, 4)))
put("nrrd", "double-tail.nrrd", nrrd(
    "type: double\ndimension: 3\nsizes: 1 1 2\nendian: little\nencoding: raw\nbyte skip: -1\n",
    b"xx" + struct.pack("<2d", 0.25, -1)))

# --- nifti
def nifti1(dims, datatype, bitpix, data, sform=None, magic=b"n+1\0", slope=0.0, endian="<"):
    h = bytearray(348)
    struct.pack_into(endian + "i", h, 0, 348)
    struct.pack_into(endian + "8h", h, 40, len(dims), *dims, *([1] * (7 - len(dims))))
    struct.pack_into(endian + "hh", h, 70, datatype, bitpix)
    struct.pack_into(endian + "8f", h, 76, 1, 2, 3, 4, 1, 1, 1, 1)
    struct.pack_into(endian + "f", h, 108, 352)
    struct.pack_into(endian + "ff", h, 112, slope, 0.5)
    if sform:
        struct.pack_into(endian + "h", h, 254, 2)
        struct.pack_into(endian + "12f", h, 280, *sform)
    h[344:348] = magic
    return bytes(h) + b"\0\0\0\0" + data
i16 = struct.pack("<8h", *range(-4, 4))
put("nifti", "int16.nii", nifti1([2, 2, 2], 4, 16, i16))
put("nifti", "int16.nii.gz", gzip.compress(nifti1([2, 2, 2], 4, 16, i16)))
put("nifti", "float-sform-slope.nii", nifti1([2, 2, 1], 16, 32, struct.pack("<4f", 1, 2, 3, 4),
                                              sform=[0, -1, 0, 5, 1, 0, 0, 6, 0, 0, 2, 7], slope=2.0))
put("nifti", "uint8-4d.nii", nifti1([2, 1, 2, 1], 2, 8, bytes([1, 2, 3, 4])))
put("nifti", "bigendian.nii", nifti1([2, 1, 1], 512, 16, struct.pack(">2H", 7, 9), endian=">"))
h2 = bytearray(540)
struct.pack_into("<i", h2, 0, 540)
h2[4:12] = b"n+2\0\r\n\x1a\n"
struct.pack_into("<hh", h2, 12, 16, 32)
struct.pack_into("<8q", h2, 16, 3, 2, 1, 1, 1, 1, 1, 1)
struct.pack_into("<8d", h2, 104, 1, 1.5, 1, 1, 1, 1, 1, 1)
struct.pack_into("<q", h2, 168, 544)
put("nifti", "nifti2.nii", bytes(h2) + b"\0\0\0\0" + struct.pack("<2f", 0.5, 1.5))

# --- mesh (OFF by hand; the rest through assimp)
put("mesh", "tet.off", "OFF\n# a tetrahedron\n4 4 6\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n4 1 2 3 1\n")
put("mesh", "quad.obj", "# two triangles and a quad\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\n"
    "f 1 2 3\nf 1 3 4\nf 1 2 5 4\nf -1 -2 -3\n")
put("mesh", "tri.stl", "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
    "endloop\nendfacet\nendsolid t\n")
put("mesh", "tri-binary.stl", b"binary stl seed".ljust(80, b"\0") + struct.pack("<I", 2) +
    struct.pack("<12fH", 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0) +
    struct.pack("<12fH", 0, 0, 1, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0))
put("mesh", "tri.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
    "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
put("mesh", "tri-binary.ply", b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
    b"property float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n" +
    struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0) + struct.pack("<B3i", 3, 0, 1, 2))
buf = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0) + struct.pack("<3H", 0, 1, 2) + b"\0\0"
put("mesh", "tri.gltf", json.dumps({
    "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
    "nodes": [{"mesh": 0, "translation": [1, 2, 3]}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
    "buffers": [{"byteLength": len(buf), "uri": "data:application/octet-stream;base64," + base64.b64encode(buf).decode()}],
    "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
    "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
                  {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}]}))

# --- mrc: MRC2014 maps like tests/io_mrc_test.cpp's (both byte orders, modes 0, 1, 2, 6, 12,
# a permuted axis mapping, volsample's JSON extended header)
def mrc(n, mode, data, mapping=(1, 2, 3), start=(0, 0, 0), origin=(0, 0, 0), ext=b"", big=False):
    e = ">" if big else "<"
    h = bytearray(1024)
    struct.pack_into(e + "3i", h, 0, *n)
    struct.pack_into(e + "i", h, 12, mode)
    struct.pack_into(e + "3i", h, 16, *start)
    world = [0, 0, 0]
    for c in range(3):
        world[mapping[c] - 1] = n[c]
    struct.pack_into(e + "3i", h, 28, *world)
    struct.pack_into(e + "3f", h, 40, *(0.5 * w for w in world))
    struct.pack_into(e + "3f", h, 52, 90, 90, 90)
    struct.pack_into(e + "3i", h, 64, *mapping)
    struct.pack_into(e + "ii", h, 88, 1, len(ext))
    h[104:108] = b"MRCO" if ext else b"\0" * 4
    struct.pack_into(e + "i", h, 108, 20140)
    struct.pack_into(e + "3f", h, 196, *origin)
    h[208:212] = b"MAP "
    h[212:216] = b"\x11\x11\0\0" if big else b"\x44\x44\0\0"
    return bytes(h) + ext + data


put("mrc", "float32.mrc", mrc((2, 2, 2), 2, struct.pack("<8f", *range(8)), origin=(1.5, -2, 0.25)))
note = json.dumps({"volsample": 1, "dtype": "uint8", "dims": [2, 2, 1], "origin": [0, 0, 0],
                   "spacing": [0.5, 0.5, 0.5], "metadata": {"volsample_model": "paper"}})
note += " " * (-len(note) % 4)
put("mrc", "ours-uint8.mrc", mrc((2, 2, 1), 6, struct.pack("<4H", 0, 128, 255, 7), ext=note.encode()))
put("mrc", "int8-permuted.map", mrc((3, 2, 2), 0, bytes(range(12)), mapping=(3, 1, 2), start=(1, 2, 3)))
put("mrc", "int16-big.mrc", mrc((2, 1, 2), 1, struct.pack(">4h", -3, 4, 5, -6), big=True))
put("mrc", "float16.mrc", mrc((2, 2, 1), 12, struct.pack("<4e", 0.5, -1, 2, 0)))


# --- xyz
for p in sorted((root / "examples" / "molecules").glob("*.xyz")):
    put("xyz", p.name, p.read_bytes())
put("xyz", "water.xyz", "3\nwater, lower-case elements\no 0 0 0\nh 0.96 0 0\nH -0.24 0.93 0.0\n")
