#!/usr/bin/env python3
"""Writes the small seed inputs of fuzz/corpus/<harness>/ (ours, generated: a cube or tetrahedron
in every mesh format, tiny NRRD and NIfTI volumes in each encoding, the JSON inputs, a script).
The real and bad-input files of ../shared/data are added at run time, never copied here.

    python3 fuzz/make_seeds.py [OUT_DIR]      (default: fuzz/corpus next to this script)
"""
import gzip
import json
import os
import struct
import sys

OUT = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "corpus")

CUBE_V = [(x, y, z) for z in (0, 1) for y in (0, 1) for x in (0, 1)]
CUBE_F = [(0, 2, 1), (1, 2, 3), (4, 5, 6), (5, 7, 6), (0, 1, 4), (1, 5, 4),
          (2, 6, 3), (3, 6, 7), (0, 4, 2), (2, 4, 6), (1, 3, 5), (3, 7, 5)]
TET_V = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)]
TET_F = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]


def put(harness, name, data):
    d = os.path.join(OUT, harness)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


def stl_binary(v, f, header=b"crownprep fuzz seed"):
    out = header.ljust(80, b"\0") + struct.pack("<I", len(f))
    for t in f:
        out += struct.pack("<3f", 0, 0, 0)
        for i in t:
            out += struct.pack("<3f", *v[i])
        out += b"\0\0"
    return out


def stl_ascii(v, f):
    s = "solid seed\n"
    for t in f:
        s += " facet normal 0 0 0\n  outer loop\n"
        for i in t:
            s += "   vertex %g %g %g\n" % v[i]
        s += "  endloop\n endfacet\n"
    return s + "endsolid seed\n"


def ply(v, f, fmt):
    head = "ply\nformat %s 1.0\ncomment seed\nelement vertex %d\n" % (fmt, len(v))
    ptype = "double" if fmt.endswith("_double") else "float"
    fmt = fmt.replace("_double", "")
    head = head.replace("_double", "")
    head += "".join("property %s %s\n" % (ptype, c) for c in "xyz")
    head += "element face %d\nproperty list uchar int vertex_indices\nend_header\n" % len(f)
    if fmt == "ascii":
        body = "".join("%g %g %g\n" % p for p in v) + "".join("3 %d %d %d\n" % t for t in f)
        return head.encode() + body.encode()
    e = "<" if fmt == "binary_little_endian" else ">"
    pc = "d" if ptype == "double" else "f"
    body = b"".join(struct.pack(e + "3" + pc, *p) for p in v)
    body += b"".join(struct.pack(e + "B3i", 3, *t) for t in f)
    return head.encode() + body


def obj(v, f):
    s = "# seed\no cube\n" + "".join("v %g %g %g\n" % p for p in v)
    s += "vn 0 0 1\nvt 0 0\n"
    return s + "".join("f %d/1/1 %d/1/1 %d/1/1\n" % tuple(i + 1 for i in t) for t in f)


def off(v, f):
    s = "OFF\n# seed\n%d %d 0\n" % (len(v), len(f)) + "".join("%g %g %g\n" % p for p in v)
    return s + "".join("3 %d %d %d\n" % t for t in f)


def gltf_parts(v, f):
    pos = b"".join(struct.pack("<3f", *p) for p in v)
    idx = b"".join(struct.pack("<3H", *t) for t in f)
    idx += b"\0" * ((4 - len(idx) % 4) % 4)
    doc = {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0, 1]}],
        "nodes": [{"name": "a", "mesh": 0},
                  {"name": "b", "mesh": 0, "translation": [2, 0, 0],
                   "rotation": [0, 0, 0.7071068, 0.7071068], "scale": [1, 2, 1]}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 1}, "indices": 0,
                                    "mode": 4, "material": 0}]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [1, 0.5, 0.25, 1]}}],
        "buffers": [{"byteLength": len(idx) + len(pos)}],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": len(idx), "target": 34963},
                        {"buffer": 0, "byteOffset": len(idx), "byteLength": len(pos),
                         "byteStride": 12, "target": 34962}],
        "accessors": [{"bufferView": 0, "componentType": 5123, "count": 3 * len(f), "type": "SCALAR"},
                      {"bufferView": 1, "componentType": 5126, "count": len(v), "type": "VEC3",
                       "min": [0, 0, 0], "max": [1, 1, 1]}],
    }
    return doc, idx + pos


def gltf_embedded(v, f):
    import base64
    doc, blob = gltf_parts(v, f)
    doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(blob).decode()
    return json.dumps(doc)


def glb(v, f):
    doc, blob = gltf_parts(v, f)
    js = json.dumps(doc).encode()
    js += b" " * ((4 - len(js) % 4) % 4)
    body = struct.pack("<I4s", len(js), b"JSON") + js + struct.pack("<I4s", len(blob), b"BIN\0") + blob
    return struct.pack("<4sII", b"glTF", 2, 12 + len(body)) + body


def ramp(nx=4, ny=3, nz=2):
    return [100 * k + 10 * j + i for k in range(nz) for j in range(ny) for i in range(nx)]


NRRD_HEAD = ("NRRD0004\n# seed\ntype: %s\ndimension: 3\nsizes: 4 3 2\nendian: %s\n"
             "space: left-posterior-superior\nspace directions: (0.5,0,0) (0,0.25,0) (0,0,2)\n"
             "space origin: (10,20,30)\nencoding: %s\n")


def nrrd_seeds():
    v = ramp()
    put("nrrd", "raw_short.nrrd", (NRRD_HEAD % ("short", "little", "raw") + "\n").encode()
        + struct.pack("<%dh" % len(v), *v))
    put("nrrd", "raw_float_big.nrrd", (NRRD_HEAD % ("float", "big", "raw") + "\n").encode()
        + struct.pack(">%df" % len(v), *[x * 1e-4 for x in v]))
    put("nrrd", "gzip_uchar.nrrd", (NRRD_HEAD % ("uchar", "little", "gzip") + "byte skip: 0\n\n").encode()
        + gzip.compress(bytes(x % 256 for x in v), mtime=0))
    put("nrrd", "ascii_double.nrrd", NRRD_HEAD % ("double", "little", "ascii") + "\n"
        + " ".join(str(x) for x in v) + "\n")
    put("nrrd", "spacings_2d.nrrd", "NRRD0001\ntype: int\ndimension: 2\nsizes: 3 2\n"
        "spacings: 0.3 0.3\nencoding: raw\n\n".encode() + struct.pack("<6i", *range(6)))
    put("nrrd", "detached_missing.nrrd", "NRRD0004\ntype: short\ndimension: 3\nsizes: 4 3 2\n"
        "encoding: raw\ndata file: absent.raw\n\n")


def nifti(datatype=4, fmt="h", bitpix=16, sform=True, big=False, slope=1.0):
    e = ">" if big else "<"
    h = bytearray(352)

    def p(off, f, *vals):
        struct.pack_into(e + f, h, off, *vals)
    p(0, "i", 348)
    p(40, "8h", 3, 4, 3, 2, 1, 1, 1, 1)
    p(70, "hh", datatype, bitpix)
    p(76, "8f", 1, 0.5, 0.25, 2, 1, 1, 1, 1)
    p(108, "fff", 352, slope, 0)
    if sform:
        p(254, "h", 1)
        p(280, "4f", 0.5, 0, 0, 10)
        p(296, "4f", 0, 0.25, 0, 20)
        p(312, "4f", 0, 0, 2, 30)
    else:
        p(252, "h", 1)
        p(256, "6f", 0, 0, 0.3826834, 1, 2, 3)
    h[344:348] = b"n+1\0"
    v = ramp()
    return bytes(h) + struct.pack(e + "%d%s" % (len(v), fmt), *v)


def nifti_seeds():
    put("nifti", "int16_sform.nii", nifti())
    put("nifti", "float_qform_big.nii", nifti(16, "f", 32, sform=False, big=True))
    put("nifti", "uint8_slope.nii", nifti(2, "B", 8, slope=2.0))
    put("nifti", "int16_sform.nii.gz", gzip.compress(nifti(), mtime=0))


def json_seeds():
    put("cli_json", "transform.json", json.dumps(
        {"matrix": [[0, -1, 0, 1], [1, 0, 0, 2], [0, 0, 1, 3], [0, 0, 0, 1]], "rms_mm": 0.05}))
    put("cli_json", "margin.json", json.dumps(
        {"points": [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0.5]]}))
    put("cli_json", "axis.json", json.dumps({"origin": [0, 0, 5], "direction": [0, 0.1, 1]}))
    put("cli_json", "design.json", json.dumps(
        {"occlusal_reduction_mm": 1.5, "shoulder_width_mm": 1.0, "convergence_deg": 6}))
    put("cli_json", "design_nested.json", json.dumps(
        {"occlusal_reduction_mm": {"mean": 1.4}, "shoulder_width_mm": {"mean": 0.9}}))
    put("cli_json", "path.json", json.dumps({
        "format": "crownprep-laser-path", "version": 1, "units": "mm", "frame": "scan",
        "parameters": {"spot_diameter_mm": 0.1},
        "layers": [{"index": 0, "focus": [0, 0, 1], "direction": [0, 0, 1], "passes": 2,
                    "hatch_angle_rad": 0.5, "mark_speed_mm_s": 100, "jump_speed_mm_s": 500,
                    "polylines": [{"laser": True, "contour": True, "passes": [0, 1],
                                   "points": [[0, 0, 1], [1, 0, 1], [1, 1, 1]]},
                                  {"laser": False, "passes": [0, 1, 1],
                                   "points": [[1, 1, 1], [0, 0, 1]]}]}]}))


def case_seeds():
    case = {
        "format": "crownprep-case", "version": 2, "name": "seed",
        "inputs": {"scan": "scan.stl", "cbct": "cbct", "ct_mesh": "", "tooth": "", "truth": ""},
        "picks": {"registration": {"scan": [[0, 0, 0], [1, 0, 0], [0, 1, 0]],
                                   "ct": [[0, 0, 0], [1, 0, 0], [0, 1, 0]]},
                  "margin": [[0, 0, 0], [1, 0, 0], [1, 1, 0]],
                  "axis_origin": [0, 0, 5], "segmentation_seed": [1, 2, 3]},
        "orientation": {"occlusal": [0, 0, 1]},
        "parameters": {"shoulder_width_mm": 1.0, "occlusal_reduction_mm": 1.5},
        "view": {"camera": {"target": [0, 0, 0], "distance_mm": 40, "orientation": [1, 0, 0, 0]},
                 "tool": "margin", "visible": {"scan": True, "tooth": False}},
        "outputs": {"dir": "out"},
    }
    put("case", "case_v2.json", json.dumps(case, indent=1))
    put("case", "case_v1.json", json.dumps({"format": "crownprep-case", "version": 1, "name": "old",
                                            "inputs": {"scan": "scan.stl"}}))


def script_seeds():
    put("script", "all_verbs.txt", "\n".join([
        "# seed", "size 800 600", "open case.json", "sample", "view occlusal", "fit",
        "orbit 30 -10", "zoom 1.5", "pick 100 200", "focus 10 10", "drag 0 0 10 10",
        "right-click 5 5", "clip off", "clip x 1.5 flip", "visible scan 0",
        "opacity scan 0.5", "color scan 1 0 0", "screenshot a.png", "state s.json", "wait 2",
        "tool margin", "action propose", "set shoulder_width_mm 1.0", "save", "undo", "redo",
        "quit"]) + "\n")


def main():
    put("stl", "cube_binary.stl", stl_binary(CUBE_V, CUBE_F))
    put("stl", "tet_binary_solid_header.stl", stl_binary(TET_V, TET_F, b"solid but binary"))
    put("stl", "cube_ascii.stl", stl_ascii(CUBE_V, CUBE_F))
    put("stl", "tet_ascii_two_solids.stl", stl_ascii(TET_V, TET_F) + stl_ascii(CUBE_V, CUBE_F[:4]))
    for fmt in ("ascii", "binary_little_endian", "binary_big_endian", "binary_little_endian_double"):
        put("ply", "cube_%s.ply" % fmt, ply(CUBE_V, CUBE_F, fmt))
    put("obj", "cube.obj", obj(CUBE_V, CUBE_F))
    put("obj", "quad_negative_index.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf -4 -3 -2 -1\n")
    put("off", "cube.off", off(CUBE_V, CUBE_F))
    put("off", "quad_colour.off", "COFF\n4 1 0\n0 0 0 1 0 0 1\n1 0 0 1 0 0 1\n1 1 0 1 0 0 1\n"
        "0 1 0 1 0 0 1\n4 0 1 2 3\n")
    put("gltf", "two_cubes.gltf", gltf_embedded(CUBE_V, CUBE_F))
    put("gltf", "two_cubes.glb", glb(CUBE_V, CUBE_F))
    for h in ("stl", "ply", "obj", "off", "gltf"):
        d = os.path.join(OUT, h)
        for name in sorted(os.listdir(d)):
            with open(os.path.join(d, name), "rb") as f:
                put("mesh_file", name.replace(".", "_"), f.read())
    nrrd_seeds()
    nifti_seeds()
    json_seeds()
    case_seeds()
    script_seeds()


if __name__ == "__main__":
    main()
