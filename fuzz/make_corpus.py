#!/usr/bin/env python3
"""Writes the seed corpora of the fuzz targets into fuzz/corpus/<target>/ (not committed).

Every seed comes from this repository: its world files, URDFs, pipeline and condition files,
meshes written here, and files the twin writes itself (`celltwin vision export`,
`export-dfd`, `export-tof`, `train`, `train-tof`, `run --rrd`). The `celltwin` binary is
taken from $CELLTWIN, else from $CARGO_TARGET_DIR/release, else target/release.

    python3 fuzz/make_corpus.py            # every target
    python3 fuzz/make_corpus.py stl urdf   # some

A multi-file seed is its files joined by SEPARATOR, in the order the target's doc says
(`fuzz/src/lib.rs`: `celltwin_fuzz::files`).
"""

import json
import os
import shutil
import struct
import subprocess
import sys
import tempfile
from pathlib import Path

FUZZ = Path(__file__).resolve().parent
REPO = FUZZ.parent
CORPUS = FUZZ / "corpus"
SEPARATOR = b"\n--celltwin-fuzz-next-file--\n"


def celltwin_binary():
    if os.environ.get("CELLTWIN"):
        return os.environ["CELLTWIN"]
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    exe = target / "release" / "celltwin"
    if not exe.is_file():
        sys.exit(f"no celltwin binary at {exe}: build it (cargo build --release) or set CELLTWIN")
    return str(exe)


def run(*args):
    print("  celltwin", " ".join(str(a) for a in args), flush=True)
    subprocess.run([celltwin_binary(), *map(str, args)], check=True, stdout=subprocess.DEVNULL)


def pack(*files):
    return SEPARATOR.join(files)


def seeds(target, named):
    d = CORPUS / target
    shutil.rmtree(d, ignore_errors=True)
    d.mkdir(parents=True)
    for name, data in named.items():
        (d / name).write_bytes(data)
    print(f"{target}: {len(named)} seeds, {sum(len(v) for v in named.values())} bytes")


# --- meshes of our own ---------------------------------------------------------------------

def box_triangles(sx, sy, sz):
    """The 12 triangles of an axis-aligned box centred at the origin, outward normals."""
    x, y, z = sx / 2, sy / 2, sz / 2
    v = [(-x, -y, -z), (x, -y, -z), (x, y, -z), (-x, y, -z), (-x, -y, z), (x, -y, z), (x, y, z), (-x, y, z)]
    faces = [(0, 2, 1), (0, 3, 2), (4, 5, 6), (4, 6, 7), (0, 1, 5), (0, 5, 4), (1, 2, 6), (1, 6, 5), (2, 3, 7), (2, 7, 6), (3, 0, 4), (3, 4, 7)]
    return [tuple(v[i] for i in f) for f in faces]


def stl_binary(triangles):
    out = bytearray(b"celltwin fuzz seed".ljust(80, b" "))
    out += struct.pack("<I", len(triangles))
    for t in triangles:
        out += struct.pack("<3f", 0.0, 0.0, 0.0)
        for p in t:
            out += struct.pack("<3f", *p)
        out += b"\0\0"
    return bytes(out)


def stl_ascii(triangles):
    lines = ["solid seed"]
    for t in triangles:
        lines += ["facet normal 0 0 0", "outer loop"] + [f"vertex {p[0]} {p[1]} {p[2]}" for p in t] + ["endloop", "endfacet"]
    lines.append("endsolid seed")
    return ("\n".join(lines) + "\n").encode()


MESH_URDF = b"""<?xml version="1.0"?>
<robot name="meshy">
  <link name="base">
    <inertial><mass value="5.0"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
    <visual><geometry><mesh filename="package://fuzz/meshes/mesh.stl"/></geometry></visual>
    <collision><geometry><mesh filename="meshes/mesh.stl" scale="1 1 2"/></geometry></collision>
  </link>
  <link name="arm">
    <inertial><origin xyz="0 0 0.2"/><mass value="1.0"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <visual><origin xyz="0 0 0.2"/><geometry><box size="0.05 0.05 0.4"/></geometry></visual>
    <collision><origin xyz="0 0 0.2"/><geometry><mesh filename="package://fuzz/meshes/mesh.stl" scale="0.5 0.5 4"/></geometry></collision>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="arm"/><origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" velocity="2" effort="100"/>
  </joint>
</robot>
"""


def scene_seeds():
    worlds = {p.name: p.read_bytes() for p in sorted((REPO / "worlds").glob("*.toml"))}
    seeds("world_toml", worlds)
    seeds("world_build", worlds)
    cube = box_triangles(0.1, 0.1, 0.1)
    seeds("stl", {"cube_binary.stl": stl_binary(cube), "cube_ascii.stl": stl_ascii(cube), "slab_binary.stl": stl_binary(box_triangles(0.3, 0.02, 0.01))})
    urdfs = {f"{p.parent.name}_{p.stem}": pack(p.read_bytes(), stl_binary(cube)) for p in sorted((REPO / "robots").glob("*/*.urdf"))}
    urdfs["meshy_binary"] = pack(MESH_URDF, stl_binary(cube))
    urdfs["meshy_ascii"] = pack(MESH_URDF, stl_ascii(cube))
    seeds("urdf", urdfs)


# --- files the twin writes ------------------------------------------------------------------

def first(dir, pattern):
    found = sorted(Path(dir).rglob(pattern))
    if not found:
        sys.exit(f"{dir}: no {pattern}")
    return found[0]


def vision_seeds(work):
    model = {}

    # KR16: a rectified pair, its rig and light calibration, a trained network; from the KR16
    # world with the cameras at half the resolution (320x240, the same field of view), so
    # that an execution takes a quarter of the time.
    kr16 = work / "kr16"
    world = (REPO / "worlds" / "kr16_stereo.toml").read_text()
    for a, b in [("width = 640", "width = 320"), ("height = 480", "height = 240"), ("pixel_pitch_m = 7.4e-6", "pixel_pitch_m = 14.8e-6"), ('"../robots/', f'"{REPO}/robots/')]:
        assert a in world, a
        world = world.replace(a, b)
    (work / "kr16_half.toml").write_text(world)
    run("vision", "export", work / "kr16_half.toml", "--out", kr16, "--test-views", "1")
    rig, light = (kr16 / "rig.json").read_bytes(), (kr16 / "light.json").read_bytes()
    left = first(kr16 / "train", "*_left.png")
    right = left.with_name(left.name.replace("_left.png", "_right.png"))
    net_dir = work / "kr16_net"
    (net_dir / "a").mkdir(parents=True)
    (net_dir / "b").mkdir(parents=True)
    classes = sorted(d for d in (kr16 / "train").iterdir() if d.is_dir())[:2]
    for k, c in enumerate(classes):
        for p in sorted(c.glob("*.png"))[:4]:
            shutil.copy(p, net_dir / "ab"[k] / p.name)
    shutil.copy(kr16 / "rig.json", net_dir / "rig.json")
    run("vision", "train", net_dir, "--out", work / "net.json", "--voters", "1")
    net = (work / "net.json").read_bytes()
    pair = (rig, light, left.read_bytes(), right.read_bytes())
    seeds("vision_kr16", {"describe": b"\0" + pack(*pair), "classify": b"\1" + pack(*pair, net), "train": b"\2" + pack(*pair), "describe_no_light": b"\0" + pack(rig, b"", *pair[2:])})
    seeds("vision_light", {"sphere.png": (kr16 / "calibration_sphere_left.png").read_bytes()})
    model.update({"kr16_net": b"\0" + net, "rig": b"\1" + rig, "light": b"\2" + light})

    # Bin picking: a near/far pair, the DFD calibration, the models, the face table.
    dfd = work / "dfd"
    run("vision", "export-dfd", "--out", dfd, "--heaps", "1", "--heap-parts", "4")
    near, far = first(dfd, "*near*.png"), first(dfd, "*far*.png")
    calib, faces = (dfd / "dfd.json").read_bytes(), (dfd / "faces.json").read_bytes()
    models = small_models((dfd / "models.json").read_bytes())
    seeds("vision_dfd", {"heap": pack(near.read_bytes(), far.read_bytes(), calib, models, faces, b""), "heap_no_faces": pack(near.read_bytes(), far.read_bytes(), calib, models, b"", b"")})
    model.update({"dfd_calib": b"\5" + calib, "bin_models": b"\6" + models, "bin_pipeline": b"\7" + b"{}"})

    # Meka: an SR4000 frame, its calibration, a trained classifier, a labelled frame.
    tof = work / "tof"
    run("vision", "export-tof", "--out", tof, "--frames", "2")
    run("vision", "train-tof", tof, "--out", work / "mlp.json")
    stem = first(tof, "*_labels.json").name.removesuffix("_labels.json")
    f = lambda suffix: (tof / f"{stem}_{suffix}").read_bytes()
    tcal, mlp = (tof / "calib.json").read_bytes(), (work / "mlp.json").read_bytes()
    conf = f("confidence.png") if (tof / f"{stem}_confidence.png").is_file() else b""
    frame = (f("distance.png"), f("amplitude.png"), conf, tcal, mlp, f("instance.png"), f("labels.json"))
    seeds("vision_tof", {"tof": b"\0" + pack(*frame), "tof_no_net": b"\0" + pack(*frame[:4], b"", *frame[5:]), "train_tof": b"\1" + pack(*frame)})
    model.update({"tof_calib": b"\3" + tcal, "tof_mlp": b"\4" + mlp})

    for p in sorted((REPO / "pipelines").rglob("*.toml")):
        model[f"pipeline_{p.stem}"] = b"\x08" + p.read_bytes()
    for p in sorted((REPO / "conditions").glob("*.toml")):
        model[f"conditions_{p.stem}"] = b"\x09" + p.read_bytes()
    model["faults"] = b"\x0a" + b'name = "seed"\n[[faults]]\nkind = "grip_loss"\nat_s = [0.2, 0.4]\nscale = 0.1\n\n[[faults]]\nkind = "camera_bumped"\nat_s = [0.1, 0.3]\noffset_m = 0.02\noffset_deg = 2.0\n'
    seeds("model_files", model)


def small_models(text):
    """The bin cell's recognition models with one eigenspace of two components (8 MB of
    eigenspaces is too much to mutate): the database whole, the first face's mean, its first
    two basis vectors (still orthonormal) and eigenvalues, its samples' first two coordinates,
    every float to 6 significant digits."""
    m = json.loads(text)
    e = m["eigenspaces"][0]
    e["basis"], e["eigenvalues"] = e["basis"][:2], e["eigenvalues"][:2]
    for s in e["samples"]:
        s["projection"] = s["projection"][:2]
    m["eigenspaces"] = [round_floats(e)]
    return json.dumps(m, separators=(",", ":")).encode()


def round_floats(v):
    if isinstance(v, float):
        return float(f"{v:.6g}")
    if isinstance(v, list):
        return [round_floats(x) for x in v]
    if isinstance(v, dict):
        return {k: round_floats(x) for k, x in v.items()}
    return v


def rrd_seeds(work):
    rrd = work / "kr16.rrd"
    run("run", "worlds/kr16_stereo.toml", "--episodes", "1", "--out", work / "run", "--rrd", rrd)
    data = rrd.read_bytes()
    seeds("rrd", {"kr16_episode_head.rrd": rrd_head(data, 48 * 1024)})


def rrd_head(data, budget):
    """The file header and the first whole messages of an rrd stream, up to about `budget`
    bytes: a recording cut at a message boundary (no footer), which `celltwin inspect` reads."""
    # Rerun 0.36 framing: a 12-byte file header ("RRF2", version, options), then messages of
    # a 16-byte header (kind u64, length u64, little-endian) and their payload.
    assert data[:4] == b"RRF2", "not an rrd file"
    at, end = 12, 12
    while at + 16 <= len(data):
        kind, length = struct.unpack_from("<QQ", data, at)
        nxt = at + 16 + length
        if nxt > len(data) or (nxt > budget and end > 12):
            break
        end = at = nxt
    return data[:end]


def main():
    chosen = set(sys.argv[1:])
    want = lambda *names: not chosen or chosen & set(names)
    if want("world_toml", "world_build", "stl", "urdf"):
        scene_seeds()
    with tempfile.TemporaryDirectory(prefix="celltwin-corpus-") as tmp:
        os.chdir(REPO)
        if want("vision_kr16", "vision_light", "vision_dfd", "vision_tof", "model_files"):
            vision_seeds(Path(tmp))
        if want("rrd"):
            rrd_seeds(Path(tmp))


if __name__ == "__main__":
    main()
