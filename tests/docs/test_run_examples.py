"""run_examples.py: what a marker makes it run and check, and that a failing example fails."""
import os
import pathlib
import re
import shutil
import subprocess
import sys

import pytest

HERE = pathlib.Path(__file__).resolve().parent
SOURCE_DIR = pathlib.Path(os.environ.get("CAUSTIC_SOURCE_DIR", HERE.parents[1]))
BUILD_DIR = pathlib.Path(os.environ.get("CAUSTIC_BUILD_DIR", SOURCE_DIR / "build"))
RUNNER = HERE / "run_examples.py"


def run(tmp_path, text):
    doc = tmp_path / "doc.md"
    doc.write_text(text)
    p = subprocess.run([sys.executable, str(RUNNER), str(doc), "--source", str(SOURCE_DIR),
                        "--build", str(BUILD_DIR)], capture_output=True, text=True)
    return p.returncode, p.stdout + p.stderr


def test_a_passing_example_passes_and_its_outputs_stay_out_of_the_checkout(tmp_path):
    name = "docs_runner_probe_%d.txt" % os.getpid()
    code, out = run(tmp_path, "text\n\n<!-- example: creates %s -->\n```sh\n"
                    "echo written > %s\ntest -f samples/water/scene.json\n```\n" % (name, name))
    assert code == 0, out
    assert not (SOURCE_DIR / name).exists()
    assert "1 example(s), 1 run, all passed" in out


def test_a_failing_example_fails_the_file_and_stops_it(tmp_path):
    code, out = run(tmp_path, "<!-- example -->\n```sh\ntrue\nfalse\necho after\n```\n\n"
                    "<!-- example -->\n```sh\necho second block\n```\n")
    assert code == 1
    assert "doc.md:2: exit code 1" in out and "2 example(s), 1 run, failed" in out
    assert not re.search(r"^after$", out, re.M) and "second block" not in out


def test_a_failing_command_in_a_pipe_fails_it(tmp_path):
    code, out = run(tmp_path, "<!-- example -->\n```bash\nfalse | cat\n```\n")
    assert code == 1, out


def test_a_raising_python_example_fails(tmp_path):
    code, out = run(tmp_path, "<!-- example -->\n```python\nraise SystemExit(3)\n```\n")
    assert code == 1 and "exit code 3" in out


def test_python_examples_import_the_built_module(tmp_path):
    code, out = run(tmp_path, "<!-- example -->\n```python\nimport caustic\n"
                    "caustic.load_scene('samples/water/scene.json')\n```\n")
    assert code == 0, out


def test_every_shell_and_python_block_needs_a_marker(tmp_path):
    code, out = run(tmp_path, "```sh\necho unmarked\n```\n")
    assert code == 1 and "doc.md:1: a ```sh block without a marker" in out
    assert not re.search(r"^unmarked$", out, re.M)  # nothing runs when a block is unmarked
    code, out = run(tmp_path, "<!-- not run: a synopsis -->\n```sh\nexit 1\n```\n\n"
                    "```\nplain blocks are text\n```\n")
    assert code == 0, out


def test_a_not_run_marker_needs_a_reason_and_directives_are_checked(tmp_path):
    code, out = run(tmp_path, "<!-- not run -->\n```sh\ntrue\n```\n")
    assert code == 1 and "expected" in out
    code, out = run(tmp_path, "<!-- example: writes x -->\n```sh\ntrue\n```\n")
    assert code == 1 and "writes x" in out


def test_exits_names_the_codes_that_pass(tmp_path):
    code, out = run(tmp_path, "<!-- example: exits 0 1 -->\n```sh\nexit 1\n```\n")
    assert code == 0, out
    code, out = run(tmp_path, "<!-- example: exits 0 1 -->\n```sh\nexit 2\n```\n")
    assert code == 1 and "exit code 2" in out


def test_creates_fails_for_a_missing_or_empty_file(tmp_path):
    code, out = run(tmp_path, "<!-- example: creates a.txt -->\n```sh\ntrue\n```\n")
    assert code == 1 and "a.txt was not written" in out
    code, out = run(tmp_path, "<!-- example: creates a.txt -->\n```sh\ntouch a.txt\n```\n")
    assert code == 1 and "a.txt is empty" in out


def test_prints_matches_the_documented_output_in_order(tmp_path):
    block = "<!-- example: prints -->\n```sh\necho one; echo two; echo three\n```\n\n"
    code, out = run(tmp_path, block + "```\none\n...\nthree\n```\n")
    assert code == 0, out
    code, out = run(tmp_path, block + "```\nthree\none\n```\n")
    assert code == 1 and "lacks the documented line 'one'" in out


def test_replace_runs_the_shorter_variant_and_must_match(tmp_path):
    code, out = run(tmp_path, '<!-- example: replace "sleep 100" "true" -->\n```sh\n'
                    "sleep 100\n```\n")
    assert code == 0, out
    code, out = run(tmp_path, '<!-- example: replace "absent" "x" -->\n```sh\ntrue\n```\n')
    assert code == 1 and "'absent' is not in the block" in out


def test_file_writes_the_block_for_a_later_example(tmp_path):
    code, out = run(tmp_path, "<!-- example: file s.py -->\n```python\nprint(6 * 7)\n```\n\n"
                    "<!-- example: prints -->\n```sh\n/usr/bin/python3 s.py\n```\n\n```\n42\n```\n")
    assert code == 0, out


def freecad_example():
    text = (SOURCE_DIR / "docs/freecad.md").read_text()
    m = re.search(r"<!-- example: file (\S+) -->\n```python\n(.*?)```", text, re.S)
    assert m, "docs/freecad.md has no headless example written to a file"
    return m.group(1), m.group(2)


@pytest.mark.skipif(shutil.which("freecadcmd") is None, reason="freecadcmd not installed")
def test_the_documented_freecad_script_runs_once_and_exits_1_when_it_raises(tmp_path):
    # freecadcmd imports a script argument as a module and, when that raises, runs the file
    # again as __main__ and exits 0: the documented form must stop that.
    name, script = freecad_example()
    first = re.search(r"^try:\n(\s+)", script, re.M)
    assert first, "the example's work is expected in one try block"
    indent = first.group(1)
    broken = script.replace(first.group(0), first.group(0) + "print('RUNNING', flush=True)\n"
                            + indent + "raise RuntimeError('planned failure')\n" + indent, 1)
    (tmp_path / name).write_text(broken)
    env = dict(os.environ, HOME=str(tmp_path))
    p = subprocess.run(["freecadcmd", name], cwd=tmp_path, env=env, capture_output=True,
                       text=True, timeout=300)
    out = p.stdout + p.stderr
    assert p.returncode == 1, out
    assert out.count("RUNNING") == 1, out
    assert "planned failure" in out
