"""Runs the workbench's unittest suites inside freecadcmd and exits with their result.

freecadcmd exits 0 when a script raises, so the exit code is set here: 0 when every test
passed, 1 otherwise. Run as
  HOME=<home with the workbench installed> freecadcmd -c "exec(open('run_tests.py').read())"
with CAUSTIC_FREECAD_TESTS naming the test modules (comma-separated, from this folder).
"""
import os
import sys
import traceback
import unittest


def main():
    here = os.environ["CAUSTIC_FREECAD_TEST_DIR"]
    sys.path.insert(0, here)
    names = [n for n in os.environ.get("CAUSTIC_FREECAD_TESTS", "test_workbench").split(",") if n]
    suite = unittest.TestSuite()
    for name in names:
        suite.addTests(unittest.defaultTestLoader.loadTestsFromName(name))
    if suite.countTestCases() == 0:
        print("no tests found in " + ", ".join(names))
        return 1
    result = unittest.TextTestRunner(stream=sys.stdout, verbosity=2).run(suite)
    return 0 if result.wasSuccessful() else 1


try:
    code = main()
except BaseException:  # a failure to even load the tests is a failure, not a pass
    traceback.print_exc()
    code = 1
sys.stdout.flush()
os._exit(code)
