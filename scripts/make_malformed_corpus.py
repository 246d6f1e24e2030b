#!/usr/bin/env python3
"""Writes tests/data/malformed/: one broken mesh file per case, and expected.tsv
(file, expected error kind, what is wrong). The files are committed; rerun this script
only to change the corpus. Every reader must reject each file with that kind, without
crashing, hanging or allocating what a header claims."""
import base64, json, os, struct

out = os.path.join(os.path.dirname(__file__), "..", "tests", "data", "malformed")
os.makedirs(out, exist_ok=True)
cases = []

def put(name, data, kind, why):
    if isinstance(data, str):
        data = data.encode()
    with open(os.path.join(out, name), "wb") as f:
        f.write(data)
    cases.append((name, kind, why))

V = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)]
T = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]
pos = b"".join(struct.pack("<3f", *v) for v in V)
idx = b"".join(struct.pack("<3I", *t) for t in T)

def gltf(accessors=None, buffer=pos + idx, mode=4, extra=None, nodes=None, buffer_len=None):
    g = {
        "asset": {"version": "2.0"},
        "buffers": [{"byteLength": buffer_len if buffer_len is not None else len(buffer),
                     "uri": "data:application/octet-stream;base64," + base64.b64encode(buffer).decode()}],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": len(pos)},
                        {"buffer": 0, "byteOffset": len(pos), "byteLength": len(idx)}],
        "accessors": accessors or [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 1]},
            {"bufferView": 1, "componentType": 5125, "count": 12, "type": "SCALAR"}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "mode": mode}]}],
        "nodes": nodes or [{"mesh": 0}],
        "scenes": [{"nodes": [0]}], "scene": 0}
    if extra:
        g.update(extra)
    return g

def glb(g, bin_chunk=None):
    js = g if isinstance(g, bytes) else json.dumps(g).encode()
    js += b" " * (-len(js) % 4)
    body = struct.pack("<II", len(js), 0x4E4F534A) + js
    if bin_chunk is not None:
        bin_chunk += b"\0" * (-len(bin_chunk) % 4)
        body += struct.pack("<II", len(bin_chunk), 0x004E4942) + bin_chunk
    return struct.pack("<4sII", b"glTF", 2, 12 + len(body)) + body

good_glb_json = gltf()
del good_glb_json["buffers"][0]["uri"]
good_glb = glb(good_glb_json, pos + idx)

# --- glTF / GLB ---
put("truncated.glb", good_glb[: len(good_glb) // 2], "parse", "GLB cut in half: header length exceeds the file")
put("bad_magic.glb", b"gLTF" + good_glb[4:], "parse", "wrong GLB magic")
put("glb_json_chunk_too_long.glb", good_glb[:12] + struct.pack("<I", 0x7FFFFFF0) + good_glb[16:], "parse",
    "JSON chunk length claims 2 GiB")
put("bad_accessor.gltf", json.dumps(gltf(accessors=[
    {"bufferView": 0, "componentType": 5126, "count": 400000, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 1]},
    {"bufferView": 1, "componentType": 5125, "count": 12, "type": "SCALAR"}])), "parse",
    "POSITION accessor count runs past its bufferView")
put("missing_accessor.gltf", json.dumps(gltf(accessors=[
    {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 1]}])),
    "parse", "indices refer to an accessor that does not exist")
bad_idx = b"".join(struct.pack("<3I", *t) for t in [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 99)])
put("index_out_of_range.gltf", json.dumps(gltf(buffer=pos + bad_idx)), "invalid_mesh", "index 99 with 4 vertices")
put("points_only.gltf", json.dumps(gltf(mode=0)), "invalid_mesh", "only POINTS primitives")
put("lines_only.glb", glb(dict(good_glb_json, meshes=[{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "mode": 1}]}]),
    pos + idx), "invalid_mesh", "only LINES primitives")
put("not_json.gltf", "{ this is not json", "parse", "not JSON")
put("node_cycle.gltf", json.dumps(gltf(nodes=[{"mesh": 0, "children": [1]}, {"children": [0]}])), "parse",
    "node hierarchy with a cycle")
put("draco_required.gltf", json.dumps(gltf(extra={"extensionsUsed": ["KHR_draco_mesh_compression"],
                                                    "extensionsRequired": ["KHR_draco_mesh_compression"]})),
    "unsupported", "requires Draco compression")
ext = gltf()
ext["buffers"][0]["uri"] = "does_not_exist.bin"
put("external_buffer_missing.gltf", json.dumps(ext), "parse", "external buffer file that is not there")

# hostile claims (issue 34): counts, buffers and nesting far beyond the file; each is refused
# in well under a second without allocating what it claims (tests/cli run them under a 1 GiB
# address-space limit)
put("huge_buffer.gltf", json.dumps(gltf(buffer_len=2 ** 31)), "parse",
    "buffer claims 2 GiB, its data URI holds 96 bytes")
huge_glb_json = gltf()
del huge_glb_json["buffers"][0]["uri"]
huge_glb_json["buffers"][0]["byteLength"] = 2 ** 31
put("huge_buffer.glb", glb(huge_glb_json, pos + idx), "parse", "buffer claims 2 GiB, the BIN chunk holds 96 bytes")
put("billion_faces.gltf", json.dumps(gltf(accessors=[
    {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 1]},
    {"bufferView": 1, "componentType": 5125, "count": 3 * 10 ** 9, "type": "SCALAR"}])), "parse",
    "indices accessor claims 1e9 triangles in a 48-byte view")
put("count_beyond_64bit.gltf", json.dumps(gltf(accessors=[
    {"bufferView": 0, "componentType": 5126, "count": 1e30, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 1]},
    {"bufferView": 1, "componentType": 5125, "count": 12, "type": "SCALAR"}])), "parse",
    "POSITION accessor count 1e30 (beyond any integer type)")
put("huge_stride.gltf", json.dumps(dict(gltf(), bufferViews=[
    {"buffer": 0, "byteOffset": 0, "byteLength": len(pos), "byteStride": 252},
    {"buffer": 0, "byteOffset": len(pos), "byteLength": len(idx)}])), "parse",
    "POSITION view stride 252 for 4 elements in 48 bytes")
deep = "[" * 100000 + "]" * 100000
put("deep_nesting.gltf", json.dumps(gltf()).replace('"scene": 0}', '"scene": 0, "extras": ' + deep + '}'), "parse",
    "extras nested 100000 levels deep")
put("deep_nesting.glb", glb(json.dumps(good_glb_json).replace('"scene": 0}', '"scene": 0, "extras": ' + deep + '}').encode(), pos + idx),
    "parse", "extras nested 100000 levels deep")
put("deep_nodes.gltf", json.dumps(gltf(nodes=[{"mesh": 0, "children": [1]}] + [{"children": [i + 2]} for i in range(1, 1000)] + [{}])),
    "parse", "a node chain 1000 deep")

# --- OFF ---
put("empty.off", b"", "parse", "zero bytes")
put("empty_mesh.off", "OFF\n0 0 0\n", "invalid_mesh", "no vertices, no faces")
put("bad_header.off", "OFX\n4 4 0\n", "parse", "not an OFF header")
put("index_out_of_range.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n", "invalid_mesh", "face refers to vertex 7 of 3")
put("nan.off", "OFF\n3 1 0\n0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n", "invalid_mesh", "NaN coordinate")
put("billions.off", "OFF\n3000000000 1 0\n0 0 0\n", "too_large", "header claims 3e9 vertices")
put("billion_faces.off", "OFF\n3 1000000000 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "too_large", "header claims 1e9 faces")
put("claims_more_than_file.off", "OFF\n1000000 2000000 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "parse",
    "header claims 1e6 vertices in a 50-byte file")
put("truncated.off", "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1", "parse", "ends inside the faces")
put("only_lines.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n", "invalid_mesh", "polygons with 2 vertices only")
put("word_in_vertices.off", "OFF\n3 1 0\n0 0 0\n1 zero 0\n0 1 0\n3 0 1 2\n", "parse", "a word where a number must be")

# --- PLY ---
ply_head = "ply\nformat %s 1.0\nelement vertex %d\nproperty float x\nproperty float y\nproperty float z\nelement face %d\nproperty list uchar int vertex_indices\nend_header\n"
body = b"".join(struct.pack("<3f", *v) for v in V) + b"".join(struct.pack("<B3i", 3, *t) for t in T)
good_ply = (ply_head % ("binary_little_endian", 4, 4)).encode() + body
put("truncated_binary.ply", good_ply[:-7], "parse", "binary body cut short")
put("billions.ply", (ply_head % ("binary_little_endian", 4000000000, 1)).encode() + body, "too_large",
    "claims 4e9 vertices")
put("billion_faces.ply", (ply_head % ("binary_little_endian", 4, 1000000000)).encode() + body, "too_large",
    "claims 1e9 faces")
put("count_beyond_64bit.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
    "element face 36666666666666666666666666\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
    "parse", "a face count beyond 2^64 (strtoull saturated it; found by scripts/fuzz.sh as a 10 s timeout)")
put("claims_more_than_file.ply", (ply_head % ("binary_little_endian", 5000000, 4)).encode() + body, "parse",
    "claims 5e6 vertices in a few bytes")
put("missing_xyz.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nend_header\n0 0\n1 0\n0 1\n",
    "parse", "vertex element has no z")
put("nan.ply", (ply_head % ("ascii", 3, 1)) + "0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n", "invalid_mesh", "NaN in ASCII PLY")
put("nan_face_index.ply", (ply_head % ("ascii", 3, 1)) + "0 0 0\n1 0 0\n0 1 0\n3 0 nan 2\n", "parse",
    "a face index written as nan (the UB the issue reported: a NaN cast to an integer)")
put("bad_format.ply", "ply\nformat binary_middle_endian 1.0\nend_header\n", "parse", "unknown PLY format")
put("no_end_header.ply", "ply\nformat ascii 1.0\nelement vertex 3\n", "parse", "header never ends")
put("point_cloud.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 0 0\n0 1 0\n",
    "invalid_mesh", "vertices but no faces (a point cloud is not a surface)")

# --- OBJ ---
put("index_out_of_range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", "invalid_mesh", "face refers to vertex 9 of 3")
put("faces_without_vertices.obj", "f 1 2 3\n", "invalid_mesh", "faces but no vertices")
put("no_faces.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2\n", "invalid_mesh", "only a line element")

# --- other ---
put("unknown_format.stl", "solid x\nendsolid x\n", "unsupported", "not one of the five formats")

with open(os.path.join(out, "expected.tsv"), "w") as f:
    f.write("file\tkind\twhat is wrong\n")
    for c in cases:
        f.write("\t".join(c) + "\n")
print(len(cases), "malformed files")
