#!/usr/bin/env /usr/bin/python3
"""docs/benchmarks.md is what tools/benchmark.py measures: the script is re-run into a
temporary folder and its tables must equal the ones in the page, number for number (the
runs are deterministic for given seeds; only the output folder in the printed commands
differs)."""
import os
import subprocess
import tempfile
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SLUNG = os.environ.get("SLUNG_CLI", os.path.join(ROOT, "build", "slung"))
START, END = "<!-- benchmark tables: tools/benchmark.py -->", "<!-- end of benchmark tables -->"


class Benchmark(unittest.TestCase):
    def test_the_page_holds_what_the_script_measures(self):
        with tempfile.TemporaryDirectory(prefix="slung_benchmark_") as tmp:
            r = subprocess.run(["/usr/bin/python3", os.path.join(ROOT, "tools", "benchmark.py"),
                                "--slung", SLUNG, "--out", tmp], cwd=ROOT, capture_output=True,
                               text=True, timeout=600)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            with open(os.path.join(tmp, "tables.md")) as fh:
                measured = fh.read().replace(tmp, "results/benchmark").strip()
            self.assertTrue(os.path.isfile(os.path.join(tmp, "figures", "figures",
                                                        "compare_benchmark.png")))
        with open(os.path.join(ROOT, "docs", "benchmarks.md")) as fh:
            doc = fh.read()
        page = doc[doc.index(START) + len(START):doc.index(END)].strip()
        measured_lines, page_lines = measured.splitlines(), page.splitlines()
        for i, (m, p) in enumerate(zip(measured_lines, page_lines)):
            self.assertEqual(m, p, f"docs/benchmarks.md table line {i + 1} differs from the measurement")
        self.assertEqual(len(measured_lines), len(page_lines))


if __name__ == "__main__":
    unittest.main()
