#!/usr/bin/env python3
"""Writes the small hand-made seed corpus in fuzz/corpus/<format>/ (one file per feature each reader has).
Re-run after changing it; the fuzzers add their own finds beside these (scripts/fuzz keeps them small)."""
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))


def out(fmt, name, data):
    d = os.path.join(HERE, "corpus", fmt)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


def lzf(data):
    """Greedy LZF encoder with back-references (liblzf format)."""
    o, lit, i, n = bytearray(), bytearray(), 0, len(data)

    def flush():
        for k in range(0, len(lit), 32):
            chunk = lit[k:k + 32]
            o.append(len(chunk) - 1)
            o.extend(chunk)
        lit.clear()

    while i < n:
        best, off = 0, 0
        for j in range(max(0, i - 8191), i):
            l = 0
            while i + l < n and l < 264 and data[j + l] == data[i + l]:
                l += 1
            if l > best:
                best, off = l, i - j - 1
        if best >= 3:
            flush()
            ln = best - 2
            if ln < 7:
                o.append((ln << 5) | (off >> 8))
            else:
                o.append((7 << 5) | (off >> 8))
                o.append(ln - 7)
            o.append(off & 0xFF)
            i += best
        else:
            lit.append(data[i])
            i += 1
    flush()
    return bytes(o)


pts = [(1.0, 2.0, 3.0), (0.0, 0.0, 0.0), (-1.5, 4.25, 0.001), (7.0, 8.0, 9.0)]
nrm = [(0, 0, 1), (0, 1, 0), (1, 0, 0), (0.6, 0.8, 0)]

# ---- PLY ----
out("ply", "ascii_all_types.ply",
    "ply\nformat ascii 1.0\ncomment hand made\nobj_info x\nelement vertex 3\nproperty double x\n"
    "property float32 y\nproperty int z\nproperty float nx\nproperty float ny\nproperty float nz\n"
    "property uchar intensity\nproperty char c\nproperty ushort us\nproperty uint32 u\n"
    "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
    "1.5 2.25 -3 0 0 1 200 -5 600 4000000000\n0 0 0 1 0 0 1 1 1 1\nnan 4 7 0 1 0 255 0 0 0\n3 0 1 2\n")
h = ("ply\nformat binary_little_endian 1.0\ncomment wiln stamp 1690309709.25\ncomment wiln frame lidar\n"
     "element vertex 4\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\n"
     "property float nz\nproperty float scalar_intensity\nproperty float time\nend_header\n").encode()
b = b"".join(struct.pack("<8f", *p, *q, 10.0 * i, 0.01 * i) for i, (p, q) in enumerate(zip(pts, nrm)))
out("ply", "binary_le_normals.ply", h + b)
h = ("ply\nformat binary_big_endian 1.0\nelement vertex 4\nproperty float64 x\nproperty float64 y\n"
     "property float64 z\nproperty uint8 intensity\nproperty list uchar int idx\nproperty int16 ring\n"
     "element face 2\nproperty list uint8 uint32 vertex_indices\nend_header\n").encode()
b = b"".join(struct.pack(">3dB", *p, i) + struct.pack(">B", i) + struct.pack(">%di" % i, *range(i)) +
             struct.pack(">h", -i) for i, p in enumerate(pts))
b += struct.pack(">B3I", 3, 0, 1, 2) + struct.pack(">B3I", 3, 1, 2, 3)
out("ply", "binary_be_double_list.ply", h + b)

# ---- PCD ----
pcd_head = ("# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\n"
            "FIELDS x y z normal_x normal_y normal_z intensity ring t hist _ rgb\n"
            "SIZE 4 4 4 4 4 4 1 2 4 8 1 4\nTYPE F F F F F F U U U F U F\nCOUNT 1 1 1 1 1 1 1 1 1 2 1 1\n"
            "WIDTH 4\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 4\nDATA %s\n")
fields = []
for i, (p, q) in enumerate(zip(pts, nrm)):
    fields.append([struct.pack("<f", p[0]), struct.pack("<f", p[1]), struct.pack("<f", p[2]),
                   struct.pack("<f", q[0]), struct.pack("<f", q[1]), struct.pack("<f", q[2]),
                   struct.pack("<B", 10 * i), struct.pack("<H", i), struct.pack("<I", 25000 * i),
                   struct.pack("<2d", i, -i), b"\0", struct.pack("<I", 0x102030 * i)])
out("pcd", "binary.pcd", (pcd_head % "binary").encode() + b"".join(b"".join(f) for f in fields))
soa = b"".join(fields[i][k] for k in range(12) for i in range(4))
z = lzf(soa)
out("pcd", "binary_compressed.pcd", (pcd_head % "binary_compressed").encode() + struct.pack("<II", len(z), len(soa)) + z)
out("pcd", "ascii_organized.pcd",
    "VERSION 0.7\nFIELDS x y z intensity timestamp\nSIZE 4 4 4 4 8\nTYPE F F F F F\nCOUNT 1 1 1 1 1\n"
    "WIDTH 2\nHEIGHT 2\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 4\nDATA ascii\n"
    "nan nan nan 0 1690309709.1\n1 2 3 4 1690309709.2\n4 5 6 7 1690309709.3\n0 0 0 1 1690309709.4\n")

# ---- VTK ----
out("vtk", "libpointmatcher_like.vtk",
    "# vtk DataFile Version 3.0\nFile created by libpointmatcher\nASCII\nDATASET POLYDATA\nPOINTS 3 float\n"
    "     4.39017    -0.830303    -0.814437\n1 2 3\n0 0 0\nVERTICES 3 6\n1 0\n1 1\n1 2\nPOINT_DATA 3\n"
    "SCALARS intensity float\nLOOKUP_TABLE default\n 36\n 31\n 4\nSCALARS t float\nLOOKUP_TABLE default\n0\n3000\n9.97456e+07\n")
out("vtk", "attributes.vtk",
    "# vtk DataFile Version 3.0\nsynthetic\nASCII\nDATASET POLYDATA\nPOINTS 2 double\n1 2 3 4 5 6\n"
    "POINT_DATA 2\nSCALARS multi float 2\nLOOKUP_TABLE default\n1 2 3 4\nNORMALS normals float\n0 0 1 0 1 0\n"
    "VECTORS observationDirections float\n-1 -2 -3 -4 -5 -6\nTENSORS tt float\n1 2 3 4 5 6 7 8 9 9 8 7 6 5 4 3 2 1\n"
    "COLOR_SCALARS color 3\n0.1 0.2 0.3 0.4 0.5 0.6\nTEXTURE_COORDINATES uv 2 float\n0 1 1 0\n"
    "FIELD FieldData 1\nweight 1 2 float\n0.5 0.25\nCELL_DATA 2\nSCALARS id int 1\nLOOKUP_TABLE default\n0 1\n"
    "LOOKUP_TABLE lut 1\n0 0 0 1\n")
out("vtk", "unstructured.vtk",
    "# vtk DataFile Version 5.1\nug\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 2 float\n1 1 1 2 2 2\n"
    "METADATA\nINFORMATION 0\n\nCELLS 2 4\n1 0\n1 1\nCELL_TYPES 2\n1\n1\n")

# ---- CSV ----
out("csv", "header_spaced_commas.csv", "x,y,z,nx,ny,nz\n-3.5376 , 0.639553 , -1.37678 , -0.060181,0.173729,0.982953\n"
    "1 , 2 , 3 , 0,0,1\n")
out("csv", "noheader_ws.csv", "   2.6247663e+00   5.2711742e-02  -1.0169336e+00\n   0 0 0\n 1 2 3\n")
out("csv", "two_d.csv", "0.533677 , 1.01599\n0.542156 , 1.01961\n")
out("csv", "header_semicolon_extra.csv", "# comment\n\"x\";\"y\";\"z\";intensity;time;feat_0;feat_1\n1;2;3;4;0.1;5;6\n"
    "\n7;8;9;10;0.2;11;12\n")
out("csv", "five_cols.csv", "1\t2\t3\t4\t5\n6\t7\t8\t9\tnan\n")

# ---- KITTI ----
out("kitti", "records.bin", b"".join(struct.pack("<4f", *p, 0.25 * i) for i, p in enumerate(pts)))
out("kitti", "one_nan.bin", struct.pack("<4f", float("nan"), 1, 1, 1) + struct.pack("<4f", 1, 2, 3, 0.5))

# ---- map cell blobs (store/cell_codec.hpp; fuzz_cell.cpp) ----
# fuzz_cell reads each input twice: as a whole blob, and as 4 control bytes (u16 point count, u8 descriptor
# count, u8 flags) followed by an uncompressed payload that it wraps in a valid header, zlib stream and CRC.
import zlib  # noqa: E402


def cell_payload(points, descriptors):
    """positions (3×N float32), then per descriptor: u16 name length, name, u16 dim, u8 flags, u8 0, dim×N."""
    n = len(points)
    p = b"".join(struct.pack("<3f", *q) for q in points)
    for name, dim, direction, values in descriptors:
        assert len(values) == dim * n
        p += struct.pack("<H", len(name)) + name.encode() + struct.pack("<HBB", dim, 1 if direction else 0, 0)
        p += b"".join(struct.pack("<f", v) for v in values)
    return p


def cell_blob(n, d, payload, flags=0):
    z = zlib.compress(payload, 1)
    head = b"WLNC" + struct.pack("<HHIIQQI", 1, flags, n, d, len(payload), len(z), 0)
    crc = zlib.crc32(payload, zlib.crc32(head)) & 0xFFFFFFFF
    return head + struct.pack("<I", crc) + z


cell_pts = [(1.0, 2.0, 3.0), (-4.5, 0.25, 9.0), (float("nan"), 0.0, -0.0)]
cell_desc = [("normals", 3, True, [0, 0, 1, 0, 1, 0, 1, 0, 0]), ("probability_dynamic", 1, False, [0.6, 0.1, 0.9])]
pl = cell_payload(cell_pts, cell_desc)
out("cell", "blob_two_descriptors.bin", cell_blob(3, 2, pl))
out("cell", "blob_no_descriptor.bin", cell_blob(3, 0, cell_payload(cell_pts, [])))
out("cell", "blob_empty.bin", cell_blob(0, 0, b""))
out("cell", "payload_two_descriptors.bin", struct.pack("<HBB", 3, 2, 0) + pl)
out("cell", "payload_one_descriptor.bin",
    struct.pack("<HBB", 2, 1, 0) + cell_payload(cell_pts[:2], [("knn_radius", 1, False, [0.5, 0.75])]))

# ---- sensor_msgs/PointCloud2 layouts (ros/bag/cloud.hpp; fuzz_cloud_message.cpp) ----
# u8 flags, u16 height, u16 width, u16 point_step, u32 row_step, u8 field count, f64 stamp, then per field
# (u8 name index into the harness's kNames, u16 offset, u8 datatype, u8 count), then the data.
CM_NAMES = {"x": 0, "y": 1, "z": 2, "intensity": 3, "reflectivity": 4, "ring": 5, "t": 8, "time": 9,
            "timestamp": 10}


def cloud_message(flags, width, step, fields, rows, stamp=1700000000.25, height=1):
    head = struct.pack("<BHHHIBd", flags, height, width, step, width * step, len(fields), stamp)
    for name, off, dt, count in fields:
        head += struct.pack("<BHBB", CM_NAMES[name], off, dt, count)
    return head + b"".join(rows)


xyz = [("x", 0, 7, 1), ("y", 4, 7, 1), ("z", 8, 7, 1)]
ouster = xyz + [("intensity", 12, 7, 1), ("t", 16, 6, 1), ("ring", 20, 4, 1)]
out("cloud_message", "ouster.bin", cloud_message(0, 3, 24, ouster, [
    struct.pack("<4fIH2x", 1, 2, 3, 10, 0, 0), struct.pack("<4fIH2x", 0, 0, 0, 0, 50000, 1),
    struct.pack("<4fIH2x", float("nan"), 1, 1, 5, 99000000, 2)]))
velodyne = xyz + [("intensity", 12, 7, 1), ("ring", 16, 4, 1), ("time", 18, 7, 1)]
out("cloud_message", "velodyne.bin", cloud_message(2, 2, 22, velodyne, [
    struct.pack("<4fHf", 1, 2, 3, 10, 0, -0.05), struct.pack("<4fHf", 4, 5, 6, 0, 31, 0.0)]))
hesai = xyz + [("reflectivity", 12, 2, 1), ("timestamp", 16, 8, 1)]
out("cloud_message", "hesai_absolute.bin", cloud_message(4, 2, 24, hesai, [
    struct.pack("<3fB3xd", 1, 2, 3, 7, 1700000000.25), struct.pack("<3fB3xd", 2, 2, 2, 9, 1700000000.30)]))
out("cloud_message", "bigendian_double.bin",
    struct.pack("<BHHHIBd", 1, 1, 2, 24, 48, 3, 5.0) + struct.pack("<BHBB", 0, 0, 8, 1) +
    struct.pack("<BHBB", 1, 8, 8, 1) + struct.pack("<BHBB", 2, 16, 8, 1) + struct.pack(">6d", 1, 2, 3, 4, 5, 6))
