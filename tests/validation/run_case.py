#!/usr/bin/env python3
"""Run one unittest case of a test file, as ctest runs each: `run_case.py FILE Class.test`.

Exit 0 when it passed, 1 when it failed or errored, and 77 when it was skipped (a gated
test without its autopilot, a suite without its optional tool): tests/CMakeLists.txt sets
SKIP_RETURN_CODE 77, so ctest counts it as skipped rather than passed.
"""
import importlib.util
import os
import sys
import unittest

SKIPPED = 77


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: run_case.py TEST_FILE Class.test_method")
    path = os.path.abspath(sys.argv[1])
    sys.dont_write_bytecode = True  # leave no __pycache__ in the source tree
    sys.path.insert(0, os.path.dirname(path))
    name = os.path.splitext(os.path.basename(path))[0]
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    suite = unittest.TestLoader().loadTestsFromName(sys.argv[2], module)
    result = unittest.TextTestRunner(verbosity=2).run(suite)
    if not result.wasSuccessful():
        return 1
    if result.testsRun > 0 and len(result.skipped) == result.testsRun:
        return SKIPPED
    return 0


if __name__ == "__main__":
    sys.exit(main())
