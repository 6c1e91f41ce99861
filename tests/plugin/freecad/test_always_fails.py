"""A check that fails: ctest expects the runner to fail on it (FreeCad.FailingCheckFailsTheRun),
which shows that a failing check in freecadcmd does fail the test."""
import unittest


class FailingCheck(unittest.TestCase):
    def test_fails(self):
        self.assertEqual(1, 2)
