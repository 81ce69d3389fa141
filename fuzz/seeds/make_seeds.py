#!/usr/bin/env python3
"""Writes the hand-made seed inputs of the fuzz harnesses (fuzz/seeds/<harness>/).

Small valid files of each format, so each fuzzer starts inside its reader's
good path; scripts/fuzz.sh adds ../shared/data and the tests' data at run
time (never copied here: licences). Run it again after changing a seed:
    python3 fuzz/seeds/make_seeds.py
"""
import os
import struct
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
SEP = "\n%%%\n"  # fuzz_support.hpp: the line between the files of one input


def put(harness, name, data):
    d = os.path.join(HERE, harness)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data.encode() if isinstance(data, str) else data)


def fnv1a(b):
    h = 0xCBF29CE484222325
    for x in b:
        h = ((h ^ x) * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return h


# --- trajectory (TUM) ------------------------------------------------------
put("trajectory", "three_poses.txt",
    "# timestamp tx ty tz qx qy qz qw\n"
    "1305031102.175304 1.3405 0.6266 1.6575 0.6574 0.6126 -0.2949 -0.3248\n"
    "1305031102.211214 1.3303 0.6256 1.6464 0.6579 0.6161 -0.2932 -0.3189\n"
    "1305031102.275326 1.3160 0.6254 1.6302 0.6609 0.6199 -0.2893 -0.3086  # comment\n")

# --- calibration (OpenCV FileStorage) -------------------------------------
put("calibration", "stereo.yaml",
    "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\n"
    "K_left: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 500., 0., 320., 0., 500., 240., 0., 0., 1. ]\n"
    "D_left: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ -0.1, 0.01, 0., 0., 0. ]\n"
    "K_right: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 501., 0., 321., 0., 501., 241., 0., 0., 1. ]\n"
    "D_right: !!opencv-matrix\n   rows: 1\n   cols: 4\n   dt: d\n   data: [ -0.1, 0.01, 0., 0. ]\n"
    "R: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]\n"
    "T: !!opencv-matrix\n   rows: 3\n   cols: 1\n   dt: d\n   data: [ -0.005, 0., 0. ]\n"
    "handeye_left: !!opencv-matrix\n   rows: 4\n   cols: 4\n   dt: d\n"
    "   data: [ 1., 0., 0., 0.1, 0., 1., 0., 0., 0., 0., 1., 0., 0., 0., 0., 1. ]\n"
    "rms_left_px: 0.25\n")
put("calibration", "mono.xml",
    '<?xml version="1.0"?>\n<opencv_storage>\n<image_width>320</image_width><image_height>240</image_height>\n'
    '<camera_matrix type_id="opencv-matrix"><rows>3</rows><cols>3</cols><dt>d</dt>\n'
    '  <data>300. 0. 160. 0. 300. 120. 0. 0. 1.</data></camera_matrix>\n'
    '<distortion_coefficients type_id="opencv-matrix"><rows>1</rows><cols>4</cols><dt>d</dt>\n'
    '  <data>0.1 -0.2 0. 0.</data></distortion_coefficients>\n'
    '<distortion_model>equidistant</distortion_model>\n</opencv_storage>\n')

# --- pipeline -------------------------------------------------------------
put("pipeline", "args_nodes_edges.yaml",
    "mspipe: 1\ndescription: seed\n"
    "args:\n  n: {default: 5, help: frames}\n  scale: {default: \"${n}\"}\n"
    "nodes:\n"
    "  src: {type: sensors.synthetic, params: {frames: \"${n}\", seed: 3}}\n"
    "  rec: {type: sensors.record, params: {folder: rec}}\n"
    "  csv: {type: util.write_csv, params: {file: a.csv}}\n"
    "edges:\n  - [src.frames, rec.frames]\n  - {from: src.poses, to: csv.values}\n")
put("pipeline", "anchors_and_flow.yaml",
    "mspipe: 1\nnodes:\n  a: &n {type: util.passthrough, params: {x: [1, 2.5, \"t\"], y: {k: v}}}\n"
    "  b: *n\n  c: {type: no.such_type}\nedges: [[a.out, b.in], [b.out, a.in]]\n")

# --- models -----------------------------------------------------------------
tet_v = [(0, 0, 0), (10, 0, 0), (0, 10, 0), (0, 0, 10)]
tet_f = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]
put("model_ply", "ascii.ply",
    "ply\nformat ascii 1.0\ncomment seed\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
    "property uchar red\nproperty uchar green\nproperty uchar blue\n"
    "element face 4\nproperty list uchar int vertex_indices\nend_header\n"
    + "".join("%g %g %g 200 100 50\n" % v for v in tet_v) + "".join("3 %d %d %d\n" % f for f in tet_f))
put("model_ply", "binary.ply",
    ("ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
     "property float nx\nproperty float ny\nproperty float nz\nproperty ushort label\n"
     "element face 4\nproperty list uchar int vertex_indices\nend_header\n").encode()
    + b"".join(struct.pack("<6fH", *v, 0, 0, 1, 2) for v in tet_v)
    + b"".join(struct.pack("<B3i", 3, *f) for f in tet_f))
put("model_pcd", "ascii.pcd",
    "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z normal_x normal_y normal_z\n"
    "SIZE 4 4 4 4 4 4\nTYPE F F F F F F\nCOUNT 1 1 1 1 1 1\nWIDTH 4\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\n"
    "POINTS 4\nDATA ascii\n" + "".join("%g %g %g 0 0 1\n" % v for v in tet_v))
put("model_pcd", "binary.pcd",
    ("VERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH 2\nHEIGHT 2\n"
     "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 4\nDATA binary\n").encode()
    + b"".join(struct.pack("<3fI", *v, 0x00FF8040) for v in tet_v))
put("model_obj", "tet.obj",
    "# seed\no tet\n" + "".join("v %g %g %g\n" % v for v in tet_v) + "vn 0 0 1\nvt 0 0\n"
    + "".join("f %d/1/1 %d/1/1 %d/1/1\n" % tuple(i + 1 for i in f) for f in tet_f))
put("model_stl", "ascii.stl",
    "solid tet\n" + "".join(
        "facet normal 0 0 1\n outer loop\n" + "".join("  vertex %g %g %g\n" % tet_v[i] for i in f)
        + " endloop\nendfacet\n" for f in tet_f) + "endsolid tet\n")
put("model_stl", "binary.stl",
    b"seed binary stl".ljust(80, b" ") + struct.pack("<I", len(tet_f))
    + b"".join(struct.pack("<12fH", 0, 0, 1, *tet_v[f[0]], *tet_v[f[1]], *tet_v[f[2]], 0) for f in tet_f))
put("model_vtk", "ascii.vtk",
    "# vtk DataFile Version 3.0\nseed\nASCII\nDATASET POLYDATA\nPOINTS 4 float\n"
    + "".join("%g %g %g\n" % v for v in tet_v)
    + "POLYGONS 4 16\n" + "".join("3 %d %d %d\n" % f for f in tet_f)
    + "POINT_DATA 4\nNORMALS Normals float\n" + "0 0 1\n" * 4)
put("model_vtk", "binary.vtk",
    ("# vtk DataFile Version 3.0\nseed\nBINARY\nDATASET POLYDATA\nPOINTS 4 float\n").encode()
    + b"".join(struct.pack(">3f", *v) for v in tet_v)
    + b"\nPOLYGONS 4 16\n" + b"".join(struct.pack(">4i", 3, *f) for f in tet_f) + b"\n")

# --- TUM RGB-D folder: rgb.txt, depth.txt, groundtruth.txt, metadata.yaml ---
rgb = "# color images\n1305031102.175304 rgb/1305031102.175304.png\n1305031102.211214 rgb/1305031102.211214.png\n"
depth = "# depth maps\n1305031102.160407 depth/1305031102.160407.png\n1305031102.226738 depth/1305031102.226738.png\n"
gt = "1305031102.1758 1.3405 0.6266 1.6575 0.6574 0.6126 -0.2949 -0.3248\n"
put("tum_rgbd", "rgb_depth.txt", rgb + SEP + depth)
put("tum_rgbd", "rgb_depth_groundtruth.txt", rgb + SEP + depth + SEP + gt)
put("tum_rgbd", "recording.txt",
    rgb + SEP + depth + SEP + gt + SEP
    + "%YAML:1.0\n---\nframes: 2\ndepth_scale: 1.\n"
      "camera:\n   width: 64\n   height: 48\n   fx: 50.\n   fy: 50.\n   cx: 32.\n   cy: 24.\n"
      "   distortion_model: none\n   distortion: []\n"
      "camera_right:\n   width: 64\n   height: 48\n   fx: 50.\n   fy: 50.\n   cx: 32.\n   cy: 24.\n"
      "   distortion_model: radial-tangential\n   distortion: [ 0.1, 0. ]\n"
      "T_left_right: !!opencv-matrix\n   rows: 4\n   cols: 4\n   dt: d\n"
      "   data: [ 1., 0., 0., 0.005, 0., 1., 0., 0., 0., 0., 1., 0., 0., 0., 0., 1. ]\n"
      "source:\n   type: sensors.synthetic\n")

# --- EuRoC: cam0/sensor.yaml, cam0/data.csv, state_groundtruth_estimate0/data.csv ---
sensor = ("%YAML:1.0\nsensor_type: camera\nT_BS:\n  cols: 4\n  rows: 4\n"
          "  data: [0.0, -1.0, 0.0, -0.02, 1.0, 0.0, 0.0, -0.06, 0.0, 0.0, 1.0, 0.01, 0.0, 0.0, 0.0, 1.0]\n"
          "rate_hz: 20\nresolution: [752, 480]\ncamera_model: pinhole\nintrinsics: [458.6, 457.3, 367.2, 248.4]\n"
          "distortion_model: radial-tangential\ndistortion_coefficients: [-0.28, 0.07, 0.0002, 0.00002]\n")
csv = "#timestamp [ns],filename\n1403715273262142976,1403715273262142976.png\n1403715273312143104,1403715273312143104.png\n"
gtcsv = ("#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z []\n"
         "1403715273262142976,0.878,2.142,0.947,0.060,-0.828,-0.058,-0.553\n")
put("euroc", "camera.txt", sensor + SEP + csv)
put("euroc", "camera_groundtruth.txt", sensor + SEP + csv + SEP + gtcsv)

# --- BoW vocabulary: branching 2, depth 2, 7 nodes, 4 words -------------------
children = [2, 2, 2, 0, 0, 0, 0]
body = b"MSPVOCAB" + struct.pack("<7IQ", 1, 2, 2, 32, len(children), 4, 10, 1000)
body += b"".join(struct.pack("<H", c) for c in children)
body += b"".join(bytes([0x11 * (i + 1)] * 32) for i in range(len(children) - 1))
body += struct.pack("<4f", 0.5, 1.0, 1.5, 2.0)
put("bow_vocabulary", "tiny.msvoc", body + struct.pack("<Q", fnv1a(body)))

# --- map file (map_file.cpp's layout): 2 keyframes, 1 point ------------------
# The harness writes the size, the vocabulary's fingerprint and the checksum.
def keyframe(kid, flags, parent, nfeat):
    b = struct.pack("<QQd", kid, kid * 10, 1.0 + kid) + struct.pack("<7d", 0, 0, 0, 1, 0.01 * kid, 0, 0)
    b += struct.pack("<B", flags)
    if flags & 4:
        b += struct.pack("<7d", 0, 0, 0, 1, 0.01 * kid, 0, 0)
    b += struct.pack("<QI", parent, 0) + struct.pack("<iI", 0, nfeat)
    for i in range(nfeat):
        b += struct.pack("<5fi", 100 + 10 * i, 80 + 5 * i, 31, 45, 0.01, 0)
        if flags & 8:
            b += struct.pack("<2f", 100 + 10 * i, 80 + 5 * i)
        b += struct.pack("<2fB", -1, 0.8, 0) + bytes([(17 * i + kid) & 0xFF] * 32)
    if flags & 16:
        b += b"".join(struct.pack("<H", i % 3) for i in range(nfeat))
    return b


m = b"MSPMAP\r\n" + struct.pack("<IQ", 2, 0)
m += struct.pack("<Bii4dBI", 2, 640, 480, 500, 500, 320, 240, 0, 0)
m += struct.pack("<ddId", 0.08, 3.2, 8, 1.2)
m += struct.pack("<QQ", 0, 0)  # vocabulary fingerprint, words: written by the harness
m += struct.pack("<QQ", 2, 1) + struct.pack("<III", 2, 1, 1) + struct.pack("<Q", 0)
m += keyframe(0, 1 | 2 | 16, 0xFFFFFFFFFFFFFFFF, 3) + keyframe(1, 4 | 8, 0, 3)
m += struct.pack("<QQQQ", 0, 0, 0, 0) + struct.pack("<3d", 0.1, 0.05, 0.8) + struct.pack("<3d", 0, 0, -1)
m += struct.pack("<2f", 0.5, 2.0) + bytes([3] * 32) + bytes([10, 20, 30]) + struct.pack("<iiI", 2, 2, 2)
m += struct.pack("<QI", 0, 1) + struct.pack("<QI", 1, 1)
m += struct.pack("<Q", 0)  # checksum: written by the harness
put("map_file", "two_keyframes.msmap", m)
