#!/usr/bin/env python3
"""Run one unittest case of a test file, as ctest runs each: `run_case.py FILE Class.test`.

Exit 0 when it passed, 1 when it failed or errored, and 77 when it was skipped (a gated
test without its autopilot, a suite without its optional tool): tests/CMakeLists.txt sets
SKIP_RETURN_CODE 77, so ctest counts it as skipped rather than passed.
"""
import os
import sys
import unittest

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from list_cases import load_module  # noqa: E402

SKIPPED = 77


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: run_case.py TEST_FILE Class.test_method")
    module = load_module(sys.argv[1])
    suite = unittest.TestLoader().loadTestsFromName(sys.argv[2], module)
    result = unittest.TextTestRunner(verbosity=2).run(suite)
    if not result.wasSuccessful():
        return 1
    if result.testsRun > 0 and len(result.skipped) == result.testsRun:
        return SKIPPED
    return 0


if __name__ == "__main__":
    sys.exit(main())
