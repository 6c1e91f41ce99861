#!/usr/bin/env python3
"""Runs the examples of a Markdown file as a reader would type them (docs/robustness.md,
"Documented examples").

usage: run_examples.py FILE.md --source DIR --build DIR [--list] [--keep]

Every ```sh, ```bash and ```python block of FILE.md must be preceded by a marker, an HTML
comment on the line before its fence (Markdown does not show it):

  <!-- example -->                   run the block; it must exit with 0
  <!-- example: DIRECTIVES -->       run it with these directives, separated by ";"
  <!-- not run: REASON -->           a block that is deliberately not run, and why

Directives:
  creates F [F ...]       these files (or folders) exist afterwards and are not empty
  prints                  every line of the plain ``` block that follows the example appears
                          in its output, in order; a line "..." stands for any lines
  file NAME               write the block to NAME in the working folder instead of running it
                          (a later example runs it)
  replace "OLD" "NEW"     the test runs the block with OLD replaced by NEW; the prose beside
                          the block must say so (a shorter run of a long example)
  exits N [N ...]         the exit codes that pass (default 0): for a command whose exit code
                          is a verdict, such as a benchmark's pass or fail
  timeout S               seconds the block may take (default 600)

The marked blocks of a file run in order in one fresh temporary working folder, in which
every top-level entry git tracks in the checkout (samples/, scripts/, bench/, ...) is a link,
and build/ a link to the build tree under test: paths read as from the checkout root, and whatever a
block writes lands in the temporary folder. build/bin is first on PATH (the docs' `caustic`),
HOME and TMPDIR are folders of the working folder. Shell blocks run in bash with -e and
pipefail, Python blocks in /usr/bin/python3 with PYTHONPATH=build/python. An unmarked block,
an unknown directive or a failing example fails the file: exit code 1.
"""
import argparse
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
import time

RUN_LANGS = ("sh", "bash", "python")
MARKER = re.compile(r"^\s*<!--\s*(example|not run)\s*(?::\s*(.*?))?\s*-->\s*$")
FENCE = re.compile(r"^(\s*)(```+)\s*([A-Za-z0-9_+-]*)\s*$")


class Block:
    def __init__(self, line, lang, text, marker, directives):
        self.line, self.lang, self.text = line, lang, text
        self.marker, self.directives = marker, directives
        self.output = None  # the plain block after it, for `prints`


def parse(path):
    """The fenced blocks of `path` as Block objects, with their markers and directives.
    Raises ValueError naming the line of a malformed marker."""
    with open(path, encoding="utf-8") as f:
        lines = f.read().split("\n")
    blocks, i = [], 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        indent, ticks, lang = m.groups()
        start = i
        i += 1
        body = []
        while i < len(lines) and not re.match(r"^\s*" + ticks + r"\s*$", lines[i]):
            body.append(lines[i][len(indent):] if lines[i].startswith(indent) else lines[i])
            i += 1
        i += 1
        marker, directives = None, []
        prev = start - 1
        if prev >= 0:
            mm = MARKER.match(lines[prev])
            if mm:
                marker = mm.group(1)
                if marker == "example" and mm.group(2):
                    directives = parse_directives(mm.group(2), path, prev + 1)
                if marker == "not run" and not mm.group(2):
                    raise ValueError("%s:%d: expected a reason after 'not run:'" % (path, prev + 1))
            elif "<!--" in lines[prev] and ("example" in lines[prev] or "not run" in lines[prev]):
                raise ValueError("%s:%d: expected <!-- example -->, <!-- example: DIRECTIVES --> "
                                 "or <!-- not run: REASON -->, got %s" % (path, prev + 1,
                                                                          lines[prev].strip()))
        block = Block(start + 1, lang.lower(), "\n".join(body) + "\n", marker, directives)
        if blocks and blocks[-1].marker == "example" and lang == "" and blocks[-1].output is None:
            blocks[-1].output = block.text
        blocks.append(block)
    return blocks


def parse_directives(text, path, line):
    lexer = shlex.shlex(text, posix=True, punctuation_chars=";")
    lexer.whitespace_split, lexer.commenters = True, ""
    try:
        tokens = list(lexer)
    except ValueError as e:
        raise ValueError("%s:%d: %s in the marker" % (path, line, e))
    parts, words = [], []
    for t in tokens + [";"]:
        if t and set(t) == {";"}:
            if words:
                parts.append(words)
            words = []
        else:
            words.append(t)
    out = []
    for words in parts:
        name, args = words[0], words[1:]
        part = " ".join(words)
        ok = {"creates": len(args) >= 1, "prints": not args, "file": len(args) == 1,
              "replace": len(args) == 2, "timeout": len(args) == 1 and args[0].isdigit(),
              "exits": len(args) >= 1 and all(a.isdigit() for a in args)}
        if name not in ok or not ok[name]:
            raise ValueError("%s:%d: expected a directive creates F..., prints, file NAME, "
                             "replace \"OLD\" \"NEW\", exits N... or timeout S, got %s"
                             % (path, line, part.strip()))
        out.append((name, args))
    return out


def checkout_entries(source):
    """The checkout's own top-level entries: those git tracks (not out/ or build/ that a run
    left there, which a block must not write into), or every entry outside git."""
    try:
        files = subprocess.run(["git", "-C", source, "ls-files"], capture_output=True,
                               text=True, check=True).stdout.split("\n")
        entries = {f.split("/", 1)[0] for f in files if f}
    except (OSError, subprocess.CalledProcessError):
        entries = set(os.listdir(source))
    return sorted(e for e in entries if e not in (".git", "build") and os.path.exists(
        os.path.join(source, e)))


def working_folder(root, source, build):
    """Links the checkout's top-level entries into `root`, build/ to the tree under test."""
    for entry in checkout_entries(source):
        os.symlink(os.path.join(source, entry), os.path.join(root, entry))
    os.symlink(build, os.path.join(root, "build"))
    for d in ("home", "tmp"):
        os.makedirs(os.path.join(root, ".docs-" + d))


def check_prints(expected, output):
    """The lines of `expected` in `output` in order ("..." skips any); the first missing
    line, or None."""
    got = [l.rstrip() for l in output.split("\n")]
    pos = 0
    for want in expected.rstrip("\n").split("\n"):
        want = want.rstrip()
        if want.strip() == "...":
            continue
        while pos < len(got) and got[pos] != want:
            pos += 1
        if pos == len(got):
            return want
        pos += 1
    return None


def run_block(block, n, root, env):
    """Runs one example; returns None or what went wrong."""
    opts = {}
    for name, args in block.directives:
        opts.setdefault(name, []).append(args)
    text = block.text
    for old, new in opts.get("replace", []):
        if old not in text:
            return "replace: %r is not in the block" % old
        text = text.replace(old, new)
    if "file" in opts:
        with open(os.path.join(root, opts["file"][0][0]), "w") as f:
            f.write(text)
        print("wrote %s" % opts["file"][0][0])
        return None
    timeout = int(opts["timeout"][0][0]) if "timeout" in opts else 600
    script = os.path.join(root, ".docs-tmp", "block%d.%s" % (n, "py" if block.lang == "python" else "sh"))
    with open(script, "w") as f:
        f.write(text)
    if block.lang == "python":
        cmd = ["/usr/bin/python3", script]
    else:
        cmd = ["bash", "-e", "-o", "pipefail", "-x", script]
    print(text, end="", flush=True)
    start = time.monotonic()
    try:
        p = subprocess.run(cmd, cwd=root, env=env, stdout=subprocess.PIPE,
                           stderr=subprocess.STDOUT, timeout=timeout)
    except subprocess.TimeoutExpired as e:
        sys.stdout.write((e.output or b"").decode("utf-8", "replace"))
        return "did not finish within %d s" % timeout
    out = p.stdout.decode("utf-8", "replace")
    sys.stdout.write(out)
    print("(exit code %d after %.0f s)" % (p.returncode, time.monotonic() - start), flush=True)
    passing = [int(c) for c in opts["exits"][0]] if "exits" in opts else [0]
    if p.returncode not in passing:
        return "exit code %d" % p.returncode
    for args in opts.get("creates", []):
        for name in args:
            path = os.path.join(root, name)
            if not os.path.exists(path):
                return "creates: %s was not written" % name
            if os.path.isdir(path) and not os.listdir(path) or \
                    os.path.isfile(path) and os.path.getsize(path) == 0:
                return "creates: %s is empty" % name
    if "prints" in opts:
        if block.output is None:
            return "prints: no plain ``` block follows the example"
        missing = check_prints(block.output, out)
        if missing is not None:
            return "prints: the output lacks the documented line %r" % missing
    return None


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("markdown")
    ap.add_argument("--source", required=True, help="the checkout")
    ap.add_argument("--build", required=True, help="the build tree under test")
    ap.add_argument("--list", action="store_true", help="list the blocks, run nothing")
    ap.add_argument("--keep", action="store_true", help="keep the working folder")
    a = ap.parse_args()
    name = os.path.relpath(os.path.abspath(a.markdown), os.path.abspath(a.source))
    if name.startswith(".."):
        name = a.markdown
    try:
        blocks = parse(a.markdown)
    except ValueError as e:
        print("run_examples.py: " + str(e))
        return 1
    failures = []
    for b in blocks:
        if b.lang in RUN_LANGS and b.marker is None:
            failures.append("%s:%d: a ```%s block without a marker (<!-- example --> or "
                            "<!-- not run: REASON --> on the line before)" % (name, b.line, b.lang))
        elif b.marker == "example" and b.lang not in RUN_LANGS:
            failures.append("%s:%d: an example must be a ```sh, ```bash or ```python block, "
                            "got ```%s" % (name, b.line, b.lang))
    examples = [b for b in blocks if b.marker == "example" and b.lang in RUN_LANGS]
    if a.list:
        for b in blocks:
            if b.lang in RUN_LANGS:
                print("%s:%d %s %s %s" % (name, b.line, b.lang, b.marker, b.directives))
        return 0
    if failures:
        print("\n".join(failures))
        return 1
    ran = 0
    root = tempfile.mkdtemp(prefix="caustic_docs_")
    env = dict(os.environ)
    env.update({
        "PATH": os.path.join(root, "build", "bin") + os.pathsep + env.get("PATH", ""),
        "PYTHONPATH": os.path.join(root, "build", "python"),
        "HOME": os.path.join(root, ".docs-home"),
        "TMPDIR": os.path.join(root, ".docs-tmp"),
        "PYTHONDONTWRITEBYTECODE": "1",
        # FreeCAD's start page is a Chromium view, which refuses to run as root without this.
        "QTWEBENGINE_DISABLE_SANDBOX": "1",
    })
    try:
        working_folder(root, os.path.abspath(a.source), os.path.abspath(a.build))
        for n, b in enumerate(examples):
            print("=== %s:%d (%s)" % (name, b.line, b.lang), flush=True)
            ran += 1
            error = run_block(b, n, root, env)
            if error:
                failures.append("%s:%d: %s" % (name, b.line, error))
                break  # later examples build on this one's outputs
    finally:
        if a.keep:
            print("working folder kept: " + root)
        else:
            shutil.rmtree(root, ignore_errors=True)
    for f in failures:
        print("FAILED " + f)
    print("%s: %d example(s), %d run, %s" % (name, len(examples), ran,
                                             "failed" if failures else "all passed"))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
