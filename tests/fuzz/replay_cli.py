#!/usr/bin/env python3
"""Runs inputs a fuzzing run found through the `caustic` command, as a user would meet them.

    replay_cli.py CAUSTIC FUZZ_DIR [--per-target N]

FUZZ_DIR/<target>/new holds what libFuzzer wrote (scripts/test-checks.sh). Each input must
be accepted (exit 0) or refused with exit code 2 and one line on stderr, in time, leaving no
file behind. These are inputs no corpus holds: the same property, checked on new ones.
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BASE = os.path.join(ROOT, "tests", "corpus", "base", "design")


def snapshot(d):
    out = {}
    for dirpath, _, files in os.walk(d):
        for f in files:
            p = os.path.join(dirpath, f)
            with open(p, "rb") as fh:
                out[os.path.relpath(p, d)] = fh.read()
    return out


def command(caustic, target, data, work):
    if target == "scene":
        p = os.path.join(work, "scene.json")
        with open(p, "wb") as f:
            f.write(data)
        return [caustic, "info", p]
    if target == "surface":
        p = os.path.join(work, "surface.json")
        with open(p, "wb") as f:
            f.write(data)
        return [caustic, "render", os.path.join(BASE, "scene.json"), "--surface", p, "-o",
                os.path.join(work, "out", "c.exr")]
    p = os.path.join(work, "target.img")
    with open(p, "wb") as f:
        f.write(data)
    with open(os.path.join(BASE, "scene.json")) as f:
        s = json.load(f)
    s["surface"]["init"]["path"] = os.path.join(BASE, "surface.json")
    s["target"] = {"image": p}
    with open(os.path.join(work, "scene.json"), "w") as f:
        json.dump(s, f)
    return [caustic, "info", os.path.join(work, "scene.json")]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("caustic")
    ap.add_argument("fuzz_dir")
    ap.add_argument("--per-target", type=int, default=25)
    a = ap.parse_args()
    failures, checked = [], 0
    for target in ("scene", "surface", "image"):
        new = os.path.join(a.fuzz_dir, target, "new")
        if not os.path.isdir(new):
            continue
        for name in sorted(os.listdir(new))[: a.per_target]:
            with open(os.path.join(new, name), "rb") as f:
                data = f.read()
            work = tempfile.mkdtemp(prefix="caustic_replay_")
            try:
                os.makedirs(os.path.join(work, "out"))
                cmd = command(os.path.abspath(a.caustic), target, data, work)
                before = snapshot(work)
                try:
                    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                       timeout=120)
                except subprocess.TimeoutExpired:
                    failures.append("%s/%s: no answer in 120 s" % (target, name))
                    continue
                err = r.stderr.decode(errors="replace")
                checked += 1
                if r.returncode == 0:
                    continue
                if r.returncode != 2:
                    failures.append("%s/%s: exit %d: %s" % (target, name, r.returncode, err[-500:]))
                elif err.count("\n") != 1 or not err.startswith("caustic: error: "):
                    failures.append("%s/%s: not one line: %r" % (target, name, err[:500]))
                elif snapshot(work) != before:
                    failures.append("%s/%s: refused, but files were written" % (target, name))
            finally:
                shutil.rmtree(work, ignore_errors=True)
    for f in failures:
        print("replay: " + f, file=sys.stderr)
    print("replay: %d new fuzzing inputs through the command line, %d failed" % (checked, len(failures)))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
