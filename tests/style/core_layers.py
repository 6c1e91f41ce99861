#!/usr/bin/env python3
"""The engine's layers (core/CMakeLists.txt): a file in core/include/caustic/<layer>/ or
core/src/<layer>/ includes engine headers of its own layer and of those before it only, and
every engine header and source lies in one of the layers.

usage: core_layers.py CORE_FOLDER    (exit 1 naming each file and include that breaks it)
"""
import pathlib
import re
import sys

LAYERS = ["base", "scene", "render", "derivatives", "optimize", "design"]
INCLUDE = re.compile(r'^\s*#\s*include\s+"caustic/(\w+)/(\w+\.h)"', re.MULTILINE)


def main(core: pathlib.Path) -> int:
    rank = {name: i for i, name in enumerate(LAYERS)}
    problems = []
    roots = [core / "include" / "caustic", core / "src"]
    for root in roots:
        for path in sorted(root.rglob("*")):
            if path.suffix not in (".h", ".cpp") or not path.is_file():
                continue
            layer = path.parent.name
            if path.parent.parent != root or layer not in rank:
                problems.append(f"{path}: not in a layer's folder ({', '.join(LAYERS)})")
                continue
            for m in INCLUDE.finditer(path.read_text(encoding="utf-8")):
                used = m.group(1)
                if used not in rank:
                    problems.append(f"{path}: includes caustic/{used}/{m.group(2)}, no layer")
                elif rank[used] > rank[layer]:
                    problems.append(f"{path}: layer {layer} includes caustic/{used}/{m.group(2)} "
                                    f"of the later layer {used}")
    for p in problems:
        print(p)
    return 1 if problems else 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print(__doc__.strip(), file=sys.stderr)
        sys.exit(2)
    sys.exit(main(pathlib.Path(sys.argv[1])))
