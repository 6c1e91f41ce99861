#!/usr/bin/env python3
"""Writes the corpus of bad inputs (tests/corpus/README.md) from a working `caustic`.

    tests/corpus/make_corpus.py build/bin/caustic
    tests/corpus/make_corpus.py --npy          # only the .npy targets (no caustic needed)

Every file it writes is committed; run it again only to add cases (it is deterministic but
for the checkpoints, whose trial counts depend on when the interrupted run was stopped).
"""
import json
import os
import random
import shutil
import signal
import struct
import subprocess
import sys
import time
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))


def path(*parts):
    p = os.path.join(HERE, *parts)
    os.makedirs(os.path.dirname(p), exist_ok=True)
    return p


def write(rel, data):
    with open(path(rel), "wb") as f:
        f.write(data.encode() if isinstance(data, str) else data)


def dump(obj):
    return json.dumps(obj, indent=1)


def base_scene():
    """A small refractor: 6 x 6 control points, 16 x 16 pixels, 64 samples per patch."""
    return {
        "version": 1, "units": "mm", "name": "corpus base",
        "light": {"type": "point", "position": [0, 0, 200], "intensity": 1000},
        "surface": {"type": "bspline", "aperture": {"x": [-50, 50], "y": [-50, 50]},
                    "control_points": [6, 6], "init": {"type": "plane", "z": 0}},
        "material": {"type": "refractive", "ior": 1.33, "ior_outside": 1.0},
        "receiver": {"z": -100, "x": [-75, 75], "y": [-75, 75], "resolution": [16, 16]},
        "render": {"samples_per_patch": 64, "splat": "bilinear"},
        "target": {"image": "../base/design/target.exr"},
    }


def with_(obj, pointer, value):
    """A copy of obj with the JSON pointer set to value (None: removed)."""
    obj = json.loads(json.dumps(obj))
    keys = pointer.strip("/").split("/")
    node = obj
    for k in keys[:-1]:
        node = node[int(k)] if isinstance(node, list) else node.setdefault(k, {})
    if value is None:
        del node[keys[-1]]
    else:
        node[keys[-1]] = value
    return obj


def png_chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))


def png(width, height, rows=None, crc_ok=True):
    """A grey 8-bit PNG whose header says width x height; rows: the pixel rows it holds."""
    raw = b"".join(b"\0" + bytes(r) for r in (rows or [[0] * min(width, 16)]))
    ihdr = png_chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0))
    if not crc_ok:
        ihdr = ihdr[:-4] + b"\0\0\0\0"
    return (b"\x89PNG\r\n\x1a\n" + ihdr + png_chunk(b"IDAT", zlib.compress(raw)) +
            png_chunk(b"IEND", b""))


def tiff_claiming(width, height):
    """A little-endian TIFF whose first directory claims width x height, 8-bit grey."""
    entries = [(256, 4, 1, width), (257, 4, 1, height), (258, 3, 1, 8), (259, 3, 1, 1),
               (262, 3, 1, 1), (273, 4, 1, 8), (277, 3, 1, 1), (278, 4, 1, height),
               (279, 4, 1, min(width * height, 2 ** 32 - 1))]
    ifd = struct.pack("<H", len(entries))
    for tag, typ, count, value in entries:
        ifd += struct.pack("<HHII", tag, typ, count, value)
    ifd += struct.pack("<I", 0)
    return b"II*\0" + struct.pack("<I", 8) + ifd


def bmp_claiming(width, height):
    header = b"BM" + struct.pack("<IHHI", 54, 0, 0, 54)
    info = struct.pack("<IiiHHIIiiII", 40, width, height, 1, 24, 0, 0, 2835, 2835, 0, 0)
    return header + info


def exr_claiming(exr, attribute, size):
    """The EXR with the size field of `attribute` (name and type, NUL-terminated) set."""
    at = exr.index(attribute) + len(attribute)
    return exr[:at] + struct.pack("<i", size) + exr[at + 4:]


def deep(n, open_="[", close="]"):
    return open_ * n + close * n


def scenes(s):
    """Scene files that every command refuses: one line, exit 2."""
    text = dump(s)
    rng = random.Random(20)
    cases = {
        "empty.json": "",
        "truncated.json": text[: len(text) // 2],
        "garbage.bin": bytes(rng.randrange(256) for _ in range(4096)),
        "nul_then_garbage.json": text.encode() + b"\0" + bytes(rng.randrange(256) for _ in range(64)),
        "deep_brackets.json": deep(100000),
        "deep_objects.json": '{"a":' * 100000 + "1" + "}" * 100000,
        "deep_under_a_key.json": text[:-1] + ', "description": ' + deep(70) + "}",
        "duplicate_light.json": text[:-1] + ', "light": ' + json.dumps(s["light"]) + "}",
        "duplicate_nested_key.json": text.replace('"z": -100', '"z": -100, "z": -90'),
        "array_root.json": "[]",
        "string_root.json": '"scene"',
        "null_root.json": "null",
        "wrong_type_light.json": dump(with_(s, "/light", "bright")),
        "wrong_type_resolution.json": dump(with_(s, "/receiver/resolution", "16x16")),
        "wrong_type_control_points.json": dump(with_(s, "/surface/control_points", [6.5, 6])),
        "unknown_key.json": dump(with_(s, "/receiver/colour", "red")),
        "missing_light.json": dump(with_(s, "/light", None)),
        "missing_version.json": dump(with_(s, "/version", None)),
        "huge_number.json": text.replace('"intensity": 1000', '"intensity": 1e999'),
        "huge_negative_number.json": text.replace('"z": -100', '"z": -1e400'),
        "huge_integer.json": dump(with_(s, "/receiver/resolution", [12345678, 16])).replace(
            "12345678", "99999999999999999999999"),
        "nan_literal.json": text.replace('"intensity": 1000', '"intensity": NaN'),
        "inf_literal.json": text.replace('"intensity": 1000', '"intensity": Infinity'),
        "nan_string.json": dump(with_(s, "/light/intensity", "NaN")),
        "absurd_control_points.json": dump(with_(s, "/surface/control_points", [100000, 100000])),
        "absurd_resolution.json": dump(with_(s, "/receiver/resolution", [100000, 100000])),
        "absurd_pixels.json": dump(with_(s, "/receiver/resolution", [16384, 16384])),
        "absurd_samples.json": dump(with_(s, "/render/samples_per_patch", 2 ** 31)),
        "absurd_samples_per_render.json": dump(with_(with_(s, "/surface/control_points", [1024, 1024]),
                                                     "/render/samples_per_patch", 65536)),
        "absurd_wavelengths.json": dump(with_(s, "/material", {
            "type": "refractive", "ior": 1.5,
            "dispersion": {"cauchy_b": 0.004, "wavelengths": list(range(400, 850, 50))}})),
        "absurd_light_radius.json": dump(with_(s, "/light/radius", 1e13)),
        "zero_resolution.json": dump(with_(s, "/receiver/resolution", [0, 16])),
        "negative_ior.json": dump(with_(s, "/material/ior", -1.33)),
        "inverted_aperture.json": dump(with_(s, "/surface/aperture/x", [50, -50])),
        "receiver_cuts_surface.json": dump(with_(s, "/receiver/z", 0)),
        "slab_above_surface.json": dump(with_(s, "/material/slab", {"bottom_z": 5})),
        "slab_below_receiver.json": dump(with_(s, "/material/slab", {"bottom_z": -150})),
        "slab_bottom_not_a_number.json": dump(with_(s, "/material/slab", {"bottom_z": "deep"})),
        "light_on_the_surface.json": dump(with_(s, "/light/position", [0, 0, 0.001])),
        "target_missing.json": dump(with_(s, "/target/image", "no_such_target.png")),
        "target_is_a_folder.json": dump(with_(s, "/target/image", ".")),
        "target_is_a_device.json": dump(with_(s, "/target/image", "/dev/zero")),
        "init_file_missing.json": dump(with_(s, "/surface/init", {"type": "file", "path": "nope.json"})),
        "init_file_is_a_folder.json": dump(with_(s, "/surface/init", {"type": "file", "path": "."})),
        "init_file_deep.json": dump(with_(s, "/surface/init", {"type": "file", "path": "../surface/deep_brackets.json"})),
        "init_file_wrong_grid.json": dump(with_(s, "/surface/init", {"type": "file", "path": "../surface/other_grid.json"})),
        "bad_utf8.json": text.encode().replace(b"corpus base", b"corpus \xc3\x28 base"),
        "utf16.json": text.encode("utf-16"),
        "latin1_name.json": text.encode().replace(b"corpus base", b"corpus \xe9 base"),
    }
    for name, data in cases.items():
        write("scene/" + name, data)


def surface(nx=6, ny=6, heights=None):
    return {"type": "bspline", "version": 1, "units": "mm",
            "aperture": {"x": [-50, 50], "y": [-50, 50]}, "control_points": [nx, ny],
            "heights": heights if heights is not None else [0.0] * (nx * ny)}


def surfaces():
    """Surface files that `render --surface`, `design --surface` and `export` refuse."""
    good = surface()
    text = dump(good)
    rng = random.Random(21)
    cases = {
        "empty.json": "",
        "truncated.json": text[: len(text) // 3],
        "garbage.bin": bytes(rng.randrange(256) for _ in range(2048)),
        "deep_brackets.json": deep(100000),
        "duplicate_heights.json": text[:-1] + ', "heights": []}',
        "wrong_type_heights.json": dump(with_(good, "/heights", "flat")),
        "string_heights.json": dump(with_(good, "/heights", ["0"] * 36)),
        "null_height.json": dump(with_(good, "/heights", [0.0] * 35 + [None])),
        "too_few_heights.json": dump(with_(good, "/heights", [0.0] * 35)),
        "too_many_heights.json": dump(with_(good, "/heights", [0.0] * 37)),
        "nan_literal.json": text.replace("0.0", "NaN", 1),
        "huge_height.json": text.replace("0.0", "1e400", 1),
        "absurd_control_points.json": dump(surface(5000, 5000, [])),
        "other_grid.json": dump(surface(7, 7)),
        "other_aperture.json": dump(with_(good, "/aperture/x", [-40, 40])),
        "not_a_bspline.json": dump(with_(good, "/type", "nurbs")),
        "unknown_key.json": dump(with_(good, "/weights", [1] * 36)),
        "heights_cut_the_receiver.json": dump(with_(good, "/heights", [-200.0] + [0.0] * 35)),
        "array_root.json": "[0, 0, 0]",
    }
    for name, data in cases.items():
        write("surface/" + name, data)


def images(caustic, work):
    """Target images that a scene's target.image refuses."""
    rng = random.Random(22)
    rows = [[(x * 16 + y) % 256 for x in range(16)] for y in range(16)]
    good_png = png(16, 16, rows)
    # A valid EXR written by caustic itself, to cut.
    exr = os.path.join(work, "t.exr")
    run([caustic, "render", os.path.join(HERE, "base", "design", "scene.json"), "-o", exr])
    with open(exr, "rb") as f:
        good_exr = f.read()
    cases = {
        "empty.png": b"",
        "garbage.png": bytes(rng.randrange(256) for _ in range(1024)),
        "text_named_png.png": b"this is not a picture\n",
        "truncated.png": good_png[: len(good_png) // 2],
        "signature_only.png": good_png[:8],
        "bad_header_crc.png": png(16, 16, rows, crc_ok=False),
        "huge_header.png": png(100000, 100000),
        "wide_header.png": png(70000, 1),
        "many_pixels_header.png": png(16384, 8192),
        "zero_width.png": png(0, 16),
        "all_black.png": png(16, 16, [[0] * 16 for _ in range(16)]),
        "truncated.exr": good_exr[: len(good_exr) // 2],
        "magic_then_garbage.exr": b"\x76\x2f\x31\x01" + bytes(rng.randrange(256) for _ in range(512)),
        # OpenEXR 3.1 allocates what a string attribute claims before reading it: 2 GiB for
        # this 1.3 KiB file (found by fuzzing).
        "huge_attribute.exr": exr_claiming(good_exr, b"capDate\0string\0", 0x7FFFFFF0),
        "huge_header.tif": tiff_claiming(100000, 100000),
        "truncated.tif": tiff_claiming(16, 16),
        "huge_header.bmp": bmp_claiming(100000, 100000),
        "huge_header.pgm": b"P5 100000 100000 255\n" + bytes(64),
        "truncated.jpg": b"\xff\xd8\xff\xe0\x00\x10JFIF\x00\x01",
        "gif.gif": b"GIF89a\x10\x00\x10\x00\x00\x00\x00;",
        "garbage.hdr": b"#?RADIANCE\n" + bytes(rng.randrange(256) for _ in range(256)),
    }
    for name, data in cases.items():
        write("image/" + name, data)


def npy(header, data, version=1):
    """An .npy file: the magic, `version`.0, the header text padded as NumPy pads it, data."""
    pre = 10 if version == 1 else 12
    header = header.encode()
    pad = (pre + len(header) + 1 + 63) // 64 * 64 - pre - len(header) - 1
    header += b" " * pad + b"\n"
    size = struct.pack("<H" if version == 1 else "<I", len(header))
    return b"\x93NUMPY" + bytes([version, 0]) + size + header + data


def npy_dict(descr="<f8", fortran="False", shape="(16, 16)"):
    return "{'descr': '%s', 'fortran_order': %s, 'shape': %s, }" % (descr, fortran, shape)


def npy_images():
    """NumPy .npy targets that a scene's target.image refuses (every build reads .npy)."""
    values = [0.5 + ((x * 7 + y * 3) % 11) / 11 for y in range(16) for x in range(16)]
    f8 = struct.pack("<256d", *values)
    good = npy(npy_dict(), f8)
    nan = struct.pack("<256d", *(values[:37] + [float("nan")] + values[38:]))
    negative = struct.pack("<256d", *(values[:100] + [-0.25] + values[101:]))
    wrong_magic = b"\x93NUMPZ" + good[6:]
    huge_length = bytearray(npy(npy_dict(), f8, version=2))
    huge_length[8:12] = struct.pack("<I", 0x7FFFFFF0)
    cases = {
        "npy_empty.npy": b"",
        "npy_magic_only.npy": b"\x93NUMPY",
        "npy_wrong_magic.npy": wrong_magic,
        "npy_version_4.npy": good[:6] + b"\x04\x00" + good[8:],
        "npy_header_claims_2gib.npy": bytes(huge_length),
        "npy_header_cut.npy": good[:40],
        "npy_header_a_list.npy": npy("[16, 16]", f8),
        "npy_header_garbage.npy": npy("{'descr': <f8, 'shape': (16, 16)}", f8),
        "npy_header_unclosed.npy": npy("{'descr': '<f8', 'fortran_order': False, 'shape': (16, 16)", f8),
        "npy_header_deep.npy": npy("(" * 5000 + ")" * 5000, f8),
        "npy_missing_shape.npy": npy("{'descr': '<f8', 'fortran_order': False}", f8),
        "npy_unknown_key.npy": npy("{'descr': '<f8', 'fortran_order': False, 'shape': (16, 16), 'x': 1}", f8),
        "npy_big_endian.npy": npy(npy_dict(">f8"), struct.pack(">256d", *values)),
        "npy_int.npy": npy(npy_dict("<i8"), struct.pack("<256q", *range(256))),
        "npy_uint8.npy": npy(npy_dict("|u1"), bytes(range(256))),
        "npy_complex.npy": npy(npy_dict("<c16", shape="(8, 16)"), f8),
        "npy_object.npy": npy(npy_dict("|O"), f8),
        "npy_structured.npy": npy("{'descr': [('r', '<f8')], 'fortran_order': False, 'shape': (16, 16)}", f8),
        "npy_1d.npy": npy(npy_dict(shape="(256,)"), f8),
        "npy_3d.npy": npy(npy_dict(shape="(16, 16, 1)"), f8),
        "npy_zero_rows.npy": npy(npy_dict(shape="(0, 16)"), b""),
        "npy_huge_shape.npy": npy(npy_dict(shape="(100000, 100000)"), f8),
        "npy_many_pixels.npy": npy(npy_dict("<f4", shape="(16384, 8192)"), f8),
        "npy_truncated.npy": good[: len(good) - 100],
        "npy_trailing_bytes.npy": good + b"\0" * 8,
        "npy_shape_mismatch.npy": npy(npy_dict(shape="(16, 17)"), f8),
        "npy_nan.npy": npy(npy_dict(), nan),
        "npy_negative.npy": npy(npy_dict(), negative),
        "npy_all_zero.npy": npy(npy_dict(), bytes(8 * 256)),
    }
    for name, data in cases.items():
        write("image/" + name, data)


def run(args, **kw):
    r = subprocess.run(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, **kw)
    if r.returncode != 0:
        sys.exit("failed: %s\n%s" % (" ".join(args), r.stdout))
    return r


def base_design(caustic, work):
    """tests/corpus/base/design: a valid design folder the design and checkpoint cases break."""
    base = os.path.join(HERE, "base")
    shutil.rmtree(base, ignore_errors=True)
    os.makedirs(base)
    s = base_scene()
    truth = surface(heights=[0.4 * ((i * 7) % 5 - 2) / 2 for i in range(36)])
    with open(os.path.join(work, "truth.json"), "w") as f:
        f.write(dump(truth))
    del s["target"]
    with open(os.path.join(work, "scene.json"), "w") as f:
        f.write(dump(s))
    run([caustic, "render", os.path.join(work, "scene.json"), "--surface",
         os.path.join(work, "truth.json"), "-o", os.path.join(base, "target.exr")])
    s["target"] = {"image": "target.exr"}
    s["optimizer"] = {"method": "spsa", "iterations": 4, "seed": 1}
    with open(os.path.join(base, "scene.json"), "w") as f:
        f.write(dump(s))
    run([caustic, "design", os.path.join(base, "scene.json"), "-o",
         os.path.join(base, "design"), "--quiet"])
    # Only what the tolerance study reads.
    for f in os.listdir(os.path.join(base, "design")):
        if f not in ("scene.json", "surface.json", "target.exr", "summary.json"):
            os.remove(os.path.join(base, "design", f))
    os.remove(os.path.join(base, "target.exr"))
    os.remove(os.path.join(base, "target.png"))
    os.remove(os.path.join(base, "scene.json"))


def designs():
    """Design folders that `caustic tolerance DIR` refuses."""
    src = os.path.join(HERE, "base", "design")
    with open(os.path.join(src, "scene.json")) as f:
        scene = json.load(f)
    with open(os.path.join(src, "surface.json")) as f:
        surf_text = f.read()

    def folder(name, replace=None, remove=()):
        d = os.path.join(HERE, "design", name)
        shutil.rmtree(d, ignore_errors=True)
        shutil.copytree(src, d)
        for f in remove:
            p = os.path.join(d, f)
            shutil.rmtree(p) if os.path.isdir(p) else os.remove(p)
        for f, data in (replace or {}).items():
            with open(os.path.join(d, f), "wb") as fh:
                fh.write(data.encode() if isinstance(data, str) else data)

    rng = random.Random(23)
    folder("no_scene", remove=["scene.json"])
    os.makedirs(os.path.join(HERE, "design", "empty"), exist_ok=True)
    with open(os.path.join(HERE, "design", "empty", ".keep"), "w") as f:
        f.write("an empty design folder\n")
    folder("scene_garbage", {"scene.json": bytes(rng.randrange(256) for _ in range(512))})
    folder("scene_truncated", {"scene.json": dump(scene)[:100]})
    folder("scene_without_target", {"scene.json": dump(with_(scene, "/target", None))})
    folder("surface_missing", remove=["surface.json"])
    folder("surface_truncated", {"surface.json": surf_text[: len(surf_text) // 2]})
    folder("surface_other_grid", {"surface.json": dump(surface(7, 7))})
    folder("surface_deep", {"surface.json": deep(100000)})
    folder("target_missing", remove=["target.exr"])
    folder("target_garbage", {"target.exr": bytes(rng.randrange(256) for _ in range(300))})
    folder("target_huge_header", {"target.exr": png(100000, 100000)})
    folder("target_zero_bytes", {"target.exr": b""})
    folder("summary_garbage", {"summary.json": b"\x00\x01garbage"})
    folder("summary_deep", {"summary.json": deep(100000)})
    folder("summary_duplicate_key", {"summary.json": '{"best_mse": 1, "best_mse": 2}'})
    tol = lambda t: {"scene.json": dump(with_(scene, "/tolerance", t))}
    folder("tolerance_unknown_key", tol({"precison_mm": 0.02}))
    folder("tolerance_wrong_type", tol({"trials": "many"}))
    folder("tolerance_too_many_precisions", tol({"precision_mm": [0.01] * 17}))
    folder("tolerance_too_many_sweeps", tol({"sweep_mm": [0.01] * 33}))
    folder("tolerance_too_many_specs", tol({"spec": ["relrms<=0.1"] * 17}))
    folder("tolerance_too_many_renders", tol({"trials": 1000000, "precision_mm": [0.01] * 16}))
    folder("tolerance_absurd_trials", tol({"trials": 10 ** 12}))
    folder("tolerance_bad_spec", tol({"spec": "relrms=0.1"}))
    folder("tolerance_nan_precision", {"scene.json": dump(with_(scene, "/tolerance", {"precision_mm": 1})).replace(
        '"precision_mm": 1', '"precision_mm": NaN')})


def checkpoints(caustic, work):
    """Checkpoints that `caustic tolerance base/design -o DIR --resume --trials 2000 --backend
    cpu` refuses (those options: the inputs of the checkpoint they break)."""
    design = os.path.join(HERE, "base", "design")

    def interrupted(extra, trials="2000"):
        out = os.path.join(work, "ck%d" % len(os.listdir(work)))
        args = [caustic, "tolerance", design, "-o", out, "--checkpoint-interval", "0",
                "--no-progress", "--backend", "cpu", "--trials", trials] + extra
        p = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        ck = os.path.join(out, "checkpoint.bin")
        while not os.path.exists(ck) and p.poll() is None:
            time.sleep(0.01)
        p.send_signal(signal.SIGINT)
        p.wait()
        with open(ck, "rb") as f:
            return f.read()

    good = interrupted([])
    first = good.index(b"\n")
    second = good.index(b"\n", first + 1)
    header = json.loads(good[first + 1:second])
    payload = good[second + 1:]

    def rebuilt(h, p=payload):
        return good[:first + 1] + json.dumps(h).encode() + b"\n" + p

    rng = random.Random(24)
    other_plan = json.loads(json.dumps(header))
    other_plan["state"]["runs"][0]["precision_mm"] = 0.5
    past = json.loads(json.dumps(header))
    past["state"]["runs"][0]["offset"] = 10 ** 9
    claim = json.loads(json.dumps(header))
    claim["payload"]["doubles"] = 2 ** 40
    unknown = json.loads(json.dumps(header))
    unknown["state"]["colour"] = 1
    cases = {
        "empty.bin": b"",
        "garbage.bin": bytes(rng.randrange(256) for _ in range(4096)),
        "magic_only.bin": good[:first + 1],
        "truncated_header.bin": good[: (first + second) // 2],
        "truncated_payload.bin": good[:-5],
        "extra_bytes.bin": good + b"\0\0\0\0\0\0\0\0",
        "flipped_payload_bit.bin": good[:second + 1 + 40] + bytes([good[second + 41] ^ 4]) + good[second + 42:],
        "other_version.bin": good.replace(b"caustic-checkpoint 1", b"caustic-checkpoint 7", 1),
        "other_command.bin": rebuilt(dict(header, command="design")),
        "header_not_an_object.bin": good[:first + 1] + b"[1, 2, 3]\n",
        "header_deep.bin": good[:first + 1] + deep(100000).encode() + b"\n",
        "header_duplicate_key.bin": good[:first + 1] + good[first + 1:second - 1] + b', "state": {}}\n' + payload,
        "claims_2e40_doubles.bin": rebuilt(claim),
        "offset_past_payload.bin": rebuilt(past),
        "run_of_another_plan.bin": rebuilt(other_plan),
        "unknown_state_key.bin": rebuilt(unknown),
        "other_seed.bin": interrupted(["--seed", "5"]),
        "other_trials.bin": interrupted([], trials="1999"),
    }
    for name, data in cases.items():
        write("checkpoint/" + name, data)


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    if sys.argv[1] == "--npy":
        npy_images()
        return
    caustic = os.path.abspath(sys.argv[1])
    work = os.path.join("/tmp", "caustic_make_corpus_%d" % os.getpid())
    os.makedirs(work)
    try:
        base_design(caustic, work)
        scenes(base_scene())
        surfaces()
        images(caustic, work)
        npy_images()
        designs()
        ck = os.path.join(work, "checkpoints")
        os.makedirs(ck)
        checkpoints(caustic, ck)
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
