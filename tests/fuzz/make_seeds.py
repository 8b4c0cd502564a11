#!/usr/bin/env python3
"""Writes the seed corpus of the libFuzzer harnesses (tests/fuzz) into OUT/<fuzzer>/.

Seeds are the project's own fixtures (scene files, example actions, the PR2 URDF, the
intrinsics and depth fixtures) plus tiny files of each format made here, one per
encoding the parser supports, so the fuzzer starts inside every branch of the parser:
PCD ascii / binary / binary_compressed, PLY ascii / binary little and big endian, WAV
16-bit mono and stereo, intrinsics JSON and camera_info YAML.
Usage: make_seeds.py SOURCE_DIR OUT
"""
import shutil
import struct
import sys
import wave
from pathlib import Path

src, out = Path(sys.argv[1]), Path(sys.argv[2])


def put(fuzzer, name, data):
    d = out / fuzzer
    d.mkdir(parents=True, exist_ok=True)
    (d / name).write_bytes(data if isinstance(data, bytes) else data.encode())


def copy(fuzzer, path, prefix=b""):
    put(fuzzer, path.name, prefix + path.read_bytes())


def lzf_literal(data):
    """LZF stream of literal runs only (control byte n-1 < 32, then n bytes): valid LZF."""
    outb = bytearray()
    for i in range(0, len(data), 32):
        chunk = data[i:i + 32]
        outb.append(len(chunk) - 1)
        outb += chunk
    return bytes(outb)


points = [(0.1, 0.2, 0.3), (-1.0, 0.5, 2.0), (0.0, 0.0, 1.0)]
header = ("# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
          "WIDTH 3\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA {}\n")
put("pcd", "ascii.pcd", header.format("ascii") + "".join("%g %g %g\n" % p for p in points))
interleaved = b"".join(struct.pack("<fff", *p) for p in points)
put("pcd", "binary.pcd", header.format("binary").encode() + interleaved)
# binary_compressed stores the fields one after another (all x, all y, all z).
planar = b"".join(struct.pack("<fff", *(p[k] for p in points)) for k in range(3))
packed = lzf_literal(planar)
put("pcd", "binary_compressed.pcd",
    header.format("binary_compressed").encode() + struct.pack("<II", len(packed), len(planar)) + packed)

ply_header = "ply\nformat {}\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n"
put("ply", "ascii.ply", ply_header.format("ascii 1.0") + "".join("%g %g %g\n" % p for p in points))
put("ply", "binary_le.ply", ply_header.format("binary_little_endian 1.0").encode() + interleaved)
put("ply", "binary_be.ply", ply_header.format("binary_big_endian 1.0").encode() +
    b"".join(struct.pack(">fff", *p) for p in points))

for name, channels, rate in (("mono16k.wav", 1, 16000), ("stereo8k.wav", 2, 8000)):
    path = out / "wav" / name
    path.parent.mkdir(parents=True, exist_ok=True)
    with wave.open(str(path), "wb") as w:
        w.setnchannels(channels)
        w.setsampwidth(2)
        w.setframerate(rate)
        w.writeframes(b"".join(struct.pack("<h", (i * 997) % 20000 - 10000) for i in range(64 * channels)))

# fuzz_intrinsics: the first byte chooses the format (even: JSON, odd: YAML).
copy("intrinsics", src / "tests/perception/fixtures/intrinsics_320x240.json", b"\0")
put("intrinsics", "camera_info.yaml",
    "\x01image_width: 640\nimage_height: 480\ncamera_name: head\ncamera_matrix:\n  rows: 3\n  cols: 3\n"
    "  data: [525, 0, 319.5, 0, 525, 239.5, 0, 0, 1]\ndistortion_model: plumb_bob\n"
    "distortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [0, 0, 0, 0, 0]\n")

copy("depth_png", src / "tests/perception/fixtures/depth_4x3_1m.png")
copy("scene", src / "datasets/scenes/tabletop.json")
for p in sorted((src / "datasets/tasks").glob("*/scene.json"))[:4]:
    put("scene", p.parent.name + ".json", p.read_bytes())
for p in sorted((src / "examples/actions").glob("*.json")):
    copy("action_json", p)
copy("urdf", src / "robots/pr2/pr2.urdf")
put("urdf", "two_links.urdf",
    '<robot name="r"><link name="a"/><link name="b"><collision><geometry><box size="1 1 1"/></geometry>'
    '</collision></link><joint name="j" type="revolute"><parent link="a"/><child link="b"/>'
    '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>')
print("seeds:", ", ".join("%s %d" % (d.name, len(list(d.iterdir()))) for d in sorted(out.iterdir())))
