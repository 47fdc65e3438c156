#!/usr/bin/env /usr/bin/python3
"""docs/benchmarks.md is what tools/benchmark.py measures: the script is re-run into a
temporary folder, flying the tuned values the page names, and its tables must equal the
page's, cell by cell.

The runs are deterministic for given seeds on one machine. On another CPU glibc may pick
other variants of exp, sin or pow (FMA), and a swing that the page shows growing is
sensitive to the last bit. So a number may differ by 2 % of itself or by 2 units of its
last printed digit; every other cell (names, statuses, commands, "-") must be identical."""
import os
import re
import subprocess
import tempfile
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SLUNG = os.environ.get("SLUNG_CLI", os.path.join(ROOT, "build", "slung"))
START, END = "<!-- benchmark tables: tools/benchmark.py -->", "<!-- end of benchmark tables -->"
NUMBER = re.compile(r"^-?\d+(\.\d+)?$")


def close(measured, page):
    if not (NUMBER.match(measured) and NUMBER.match(page)):
        return measured == page
    decimals = len(page.split(".")[1]) if "." in page else 0
    unit = 10.0 ** -decimals
    a, b = float(measured), float(page)
    return abs(a - b) <= max(0.02 * abs(b), 2 * unit) + 1e-12


class Benchmark(unittest.TestCase):
    def test_the_page_holds_what_the_script_measures(self):
        with open(os.path.join(ROOT, "docs", "benchmarks.md")) as fh:
            doc = fh.read()
        page = doc[doc.index(START) + len(START):doc.index(END)].strip()
        chosen = re.search(r"^Chosen: (.*)\.$", page, re.M).group(1)
        tuned = ",".join(re.findall(r"`([^`]+)`", chosen))
        with tempfile.TemporaryDirectory(prefix="slung_benchmark_") as tmp:
            r = subprocess.run(["/usr/bin/python3", os.path.join(ROOT, "tools", "benchmark.py"),
                                "--slung", SLUNG, "--out", tmp, "--tuned", tuned], cwd=ROOT,
                               capture_output=True, text=True, timeout=600)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            with open(os.path.join(tmp, "tables.md")) as fh:
                measured = fh.read().replace(tmp, "results/benchmark").strip()
            self.assertTrue(os.path.isfile(os.path.join(tmp, "figures", "figures",
                                                        "compare_benchmark.png")))
        measured_lines, page_lines = measured.splitlines(), page.splitlines()
        self.assertEqual(len(measured_lines), len(page_lines))
        for i, (m, p) in enumerate(zip(measured_lines, page_lines)):
            if p.startswith("Chosen:"):
                continue  # the tuning's own choice may differ where two costs are within 2 %
            mc, pc = m.split("|"), p.split("|")
            self.assertEqual(len(mc), len(pc), f"table line {i + 1}: {m!r} against {p!r}")
            for a, b in zip(mc, pc):
                self.assertTrue(close(a.strip(), b.strip()),
                                f"docs/benchmarks.md table line {i + 1}: measured {a.strip()!r}, "
                                f"the page says {b.strip()!r}\n  {m}\n  {p}")

    def test_the_comparison_allows_only_small_differences(self):
        self.assertTrue(close("0.108", "0.109"))
        self.assertTrue(close("80.5", "80.1"))
        self.assertFalse(close("0.120", "0.109"))
        self.assertFalse(close("completed", "diverged"))
        self.assertFalse(close("-", "0.1"))


if __name__ == "__main__":
    unittest.main()
