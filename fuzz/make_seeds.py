#!/usr/bin/env python3
"""Write the seed corpora fuzz/corpus/TARGET/ from the repository's own files (maps/, the malformed
and hostile fixtures, docs' examples) plus a few made here: a Quake .map box room, a tiny PWAD of
our own square room, an OBJ cube, and levels compiled by target/release/mapc. The shared Quake maps
are passed to `cargo fuzz run` as a second, read-only corpus and never copied here (docs/fuzzing.md).

Usage: python3 fuzz/make_seeds.py   (from the repository root, after `cargo build --release`)
"""
import os, re, struct, subprocess, sys, hashlib

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CORPUS = os.path.join(ROOT, "fuzz", "corpus")
LIMIT = 64 * 1024  # seeds above this slow every execution down; the fuzzer grows what it needs


def put(target, data, name=None):
    if len(data) > LIMIT:
        return
    d = os.path.join(CORPUS, target)
    os.makedirs(d, exist_ok=True)
    name = name or hashlib.sha1(data).hexdigest()
    with open(os.path.join(d, name), "wb") as f:
        f.write(data)


def files(*dirs, ext):
    for d in dirs:
        for base, _, names in os.walk(os.path.join(ROOT, d)):
            for n in sorted(names):
                if n.endswith(ext):
                    yield os.path.join(base, n)


def ron_kind(text):
    body = re.sub(r"//[^\n]*|#!\[[^\]]*\]", "", text).lstrip("\ufeff \t\r\n")
    return "ron3d" if body.startswith("Map3D") else "ron2d"


for p in files("maps", "tests/malformed", "tests/hostile", ext=".ron"):
    data = open(p, "rb").read()
    text = data.decode("utf-8", "replace")
    if ".path." in p or "/paths/" in p:
        put("camera_path", data)
    elif "/scripts/" in p:
        put("walk_script", data)
    else:
        put(ron_kind(text), data)
put("walk_script", b"WalkScript(duration: 1.0, events: [(at: 0.5, do: Press(Forward)), (at: 0.6, do: Turn(yaw: 10, pitch: 0))])")
put("camera_path", b"CameraPath(fov: 90, frames: [PathFrame(position: (0, 0, 64), yaw: 0, pitch: 0)])")


def cuboid(lo, hi, tex):
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    side = lambda a, b, c: "( %d %d %d ) ( %d %d %d ) ( %d %d %d ) %s 0 0 0 1 1\n" % (*a, *b, *c, tex)
    return ("{\n" + side((x0, y0, z0), (x0, y0 + 1, z0), (x0, y0, z0 + 1)) + side((x0, y0, z0), (x0, y0, z0 + 1), (x0 + 1, y0, z0))
            + side((x0, y0, z0), (x0 + 1, y0, z0), (x0, y0 + 1, z0)) + side((x1, y1, z1), (x1, y1 + 1, z1), (x1 + 1, y1, z1))
            + side((x1, y1, z1), (x1 + 1, y1, z1), (x1, y1, z1 + 1)) + side((x1, y1, z1), (x1, y1, z1 + 1), (x1, y1 + 1, z1)) + "}\n")


room = '{\n"classname" "worldspawn"\n"message" "seed room"\n'
for lo, hi, tex in [((-80, -80, -16), (80, 80, 0), "FLOOR"), ((-80, -80, 128), (80, 80, 144), "sky4"),
                    ((-80, -80, 0), (-64, 80, 128), "WALL"), ((64, -80, 0), (80, 80, 128), "WALL"),
                    ((-64, -80, 0), (64, -64, 128), "WALL"), ((-64, 64, 0), (64, 80, 128), "*water1")]:
    room += cuboid(lo, hi, tex)
room += '}\n{\n"classname" "func_detail"\n' + cuboid((-16, -16, 0), (16, 16, 32), "clip") + '}\n'
room += '{\n"classname" "info_player_start"\n"origin" "0 0 24"\n"angle" "90"\n}\n'
put("quake_map", room.encode(), "room.map")
put("quake_map", room.replace(" 0 0 0 1 1", " [ 1 0 0 0 ] [ 0 -1 0 0 ] 0 1 1")
    .replace('"classname" "worldspawn"', '"classname" "worldspawn"\n"mapversion" "220"', 1).encode(), "valve220.map")

# A PWAD with one map: a 256-unit square room holding a square pillar sector (our own geometry).
verts = [(0, 0), (256, 0), (256, 256), (0, 256), (96, 96), (160, 96), (160, 160), (96, 160)]
sectors = [(0, 128, "FLOOR4_8", "CEIL3_5", 160), (32, 128, "FLOOR4_8", "CEIL3_5", 200)]
sides = [(0, 0, "-", "-", "STARTAN3", 0)] * 4 + [(0, 0, "STEP1", "-", "-", 0)] * 4 + [(0, 0, "-", "-", "-", 1)] * 4
lines = [(0, 1, 1, 0, 0, 0, 0xFFFF), (1, 2, 1, 0, 0, 1, 0xFFFF), (2, 3, 1, 0, 0, 2, 0xFFFF), (3, 0, 1, 0, 0, 3, 0xFFFF),
         (4, 7, 4, 0, 0, 4, 8), (7, 6, 4, 0, 0, 5, 9), (6, 5, 4, 0, 0, 6, 10), (5, 4, 4, 0, 0, 7, 11)]
name8 = lambda s: s.encode().ljust(8, b"\0")
lumps = [
    ("MAP01", b""),
    ("THINGS", struct.pack("<hhhhh", 48, 48, 45, 1, 7) + struct.pack("<hhhhh", 200, 200, 0, 2014, 7)),
    ("LINEDEFS", b"".join(struct.pack("<HHhhhHH", *l) for l in lines)),
    ("SIDEDEFS", b"".join(struct.pack("<hh", x, y) + name8(u) + name8(lo) + name8(m) + struct.pack("<h", s) for x, y, u, lo, m, s in sides)),
    ("VERTEXES", b"".join(struct.pack("<hh", *v) for v in verts)),
    ("SECTORS", b"".join(struct.pack("<hh", f, c) + name8(ft) + name8(ct) + struct.pack("<hhh", light, 0, 0) for f, c, ft, ct, light in sectors)),
]
body = b"".join(d for _, d in lumps)
directory, offset = b"", 12
for n, d in lumps:
    directory += struct.pack("<ii", offset, len(d)) + name8(n)
    offset += len(d)
put("wad", b"PWAD" + struct.pack("<ii", len(lumps), 12 + len(body)) + body + directory, "room.wad")

put("obj", b"# a cube\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\nvn 0 0 1\n"
    b"f 1 2 3 4\nf 5 8 7 6\nf 1 5 6 2\nf 2 6 7 3\nf 3 7 8 4\nf 5 1 4 8\n", "cube.obj")
put("obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\nf 1/1/1 2/2/1 3/3/1\nf -3 -2 -1\n", "triangle.obj")

for p in files("tests/malformed", ext=".lvl"):
    put("level", open(p, "rb").read())
mapc = os.path.join(ROOT, "target", "release", "mapc")
for m in ["room.ron", "box.ron", "sectors.ron"]:
    out = os.path.join("/tmp", "fuzz-seed-" + m + ".lvl")
    r = subprocess.run([mapc, "build", os.path.join(ROOT, "maps", m), "-o", out, "--force"], capture_output=True)
    if r.returncode != 0:
        sys.exit("mapc build %s failed: %s" % (m, r.stderr.decode()))
    put("level", open(out, "rb").read(), m.replace(".ron", ".lvl"))
    os.remove(out)

for t in sorted(os.listdir(CORPUS)):
    print(t, len(os.listdir(os.path.join(CORPUS, t))), "seeds")
