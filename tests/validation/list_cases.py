#!/usr/bin/env python3
"""Print the unittest cases of a test file, one Class.test_method a line, without running them.

tests/CMakeLists.txt runs this at configure time and makes every case a ctest test, so a
case added to a file is picked up (the file is a configure dependency). The file is
imported, not run: its module-level code must not need the built CLI.
"""
import importlib.util
import os
import sys
import unittest


def cases(suite):
    for test in suite:
        if isinstance(test, unittest.TestSuite):
            yield from cases(test)
        else:
            yield test


def load_module(path):
    """The test file at `path` as a module (its folder first on sys.path, no bytecode)."""
    path = os.path.abspath(path)
    sys.dont_write_bytecode = True  # leave no __pycache__ in the source tree
    sys.path.insert(0, os.path.dirname(path))
    name = os.path.splitext(os.path.basename(path))[0]
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: list_cases.py TEST_FILE")
    path = os.path.abspath(sys.argv[1])
    module = load_module(path)
    loader = unittest.TestLoader()
    tests = list(cases(loader.loadTestsFromModule(module)))
    if loader.errors:
        sys.exit(f"list_cases.py: cannot load the cases of {path}:\n" + "\n".join(loader.errors))
    ids = [f"{type(t).__name__}.{t._testMethodName}" for t in tests]
    print("\n".join(ids))


if __name__ == "__main__":
    main()
