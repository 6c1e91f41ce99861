#!/usr/bin/env python3
"""`caustic batch` of 8 generated scenes, without mpirun and over 2 MPI processes, writes the
folders that 8 single `caustic design` runs write: the same files, the same bytes but for the
wall times (summary.json's seconds, convergence.csv's seconds column).

usage: batch_same_folders.py CAUSTIC MPIEXEC BASE_DESIGN_FOLDER WORK_FOLDER
"""
import csv
import filecmp
import json
import os
import shutil
import subprocess
import sys


def without_times(x):
    if isinstance(x, dict):
        return {k: without_times(v) for k, v in x.items() if not k.startswith("seconds")}
    if isinstance(x, list):
        return [without_times(v) for v in x]
    return x


def same_folder(a, b):
    problems = []
    names_a, names_b = sorted(os.listdir(a)), sorted(os.listdir(b))
    if names_a != names_b:
        return [f"{a} holds {names_a}, {b} holds {names_b}"]
    for name in names_a:
        fa, fb = os.path.join(a, name), os.path.join(b, name)
        if name == "summary.json":
            ja, jb = (without_times(json.load(open(f))) for f in (fa, fb))
            ja.pop("scene", None), jb.pop("scene", None)  # the scene path as given
            if ja != jb:
                problems.append(f"{fb} differs from {fa} beyond its times")
        elif name == "convergence.csv":
            ra, rb = (list(csv.reader(open(f))) for f in (fa, fb))
            col = ra[0].index("seconds")
            if [r[:col] + r[col + 1:] for r in ra] != [r[:col] + r[col + 1:] for r in rb]:
                problems.append(f"{fb} differs from {fa} beyond its seconds")
        elif not filecmp.cmp(fa, fb, shallow=False):
            problems.append(f"{fb} differs from {fa}")
    return problems


def main():
    caustic, mpiexec, base, work = (os.path.abspath(p) for p in sys.argv[1:5])
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    scene0 = json.load(open(os.path.join(base, "scene.json")))
    scenes = []
    for i in range(8):  # 8 scenes: other starts, indices and light heights
        name = f"scene_{i}"
        d = os.path.join(work, "scenes", name)
        os.makedirs(d)
        shutil.copy(os.path.join(base, "target.exr"), d)
        s = json.loads(json.dumps(scene0))
        s["name"] = name
        s["optimizer"] = {"method": "gauss-newton", "iterations": 4}
        s["surface"]["init"] = {"type": "plane", "z": 0.5 * (i - 4)}
        s["material"]["ior"] = 1.33 + 0.05 * i
        s["light"]["position"][2] = 200 + 10 * i
        s["target"] = {"image": "target.exr"}
        with open(os.path.join(d, "scene.json"), "w") as f:
            json.dump(s, f, indent=1)
        scenes.append(os.path.join(d, "scene.json"))
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               OMP_WAIT_POLICY="passive")
    run = lambda cmd: subprocess.run(cmd, env=env, cwd=work, capture_output=True, text=True)
    for sc in scenes:
        name = os.path.basename(os.path.dirname(sc))
        r = run([caustic, "design", sc, "-o", os.path.join("single", name), "--quiet"])
        if r.returncode not in (0, 3):
            sys.exit(f"design {sc}: exit {r.returncode}: {r.stderr}")
    r = run([caustic, "batch", *scenes, "-o", "batch1"])
    if r.returncode not in (0, 3):
        sys.exit(f"batch: exit {r.returncode}: {r.stderr}")
    r = run([mpiexec, "-n", "2", "--oversubscribe", caustic, "batch", *scenes, "-o", "batch2"])
    if r.returncode not in (0, 3):
        sys.exit(f"batch under mpiexec: exit {r.returncode}: {r.stdout[-2000:]} {r.stderr[-2000:]}")
    problems = []
    for out in ("batch1", "batch2"):
        listing = json.load(open(os.path.join(work, out, "batch.json")))
        if [e["folder"] for e in listing["scenes"]] != \
                [os.path.join(out, f"scene_{i}") for i in range(8)]:
            problems.append(f"{out}/batch.json lists {[e['folder'] for e in listing['scenes']]}")
        for i in range(8):
            problems += same_folder(os.path.join(work, "single", f"scene_{i}"),
                                    os.path.join(work, out, f"scene_{i}"))
    if problems:
        print("\n".join(problems))
        sys.exit(1)
    print("batch_same_folders.py: 8 scenes, batch and batch over 2 processes: the single runs' folders")


if __name__ == "__main__":
    if len(sys.argv) != 5:
        print(__doc__.strip(), file=sys.stderr)
        sys.exit(2)
    main()
