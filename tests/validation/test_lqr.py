#!/usr/bin/env /usr/bin/python3
"""slung's LQR design against SciPy (an independent Riccati solver and matrix exponential).

LQR_REFERENCE names the lqr_reference program (tests/validation/lqr_reference.cpp), which
prints slung's discrete model, weights, Riccati solution and gain for two vehicles and two
control periods."""
import json
import os
import subprocess
import unittest

import numpy as np
import scipy.linalg


def designs():
    out = subprocess.run([os.environ["LQR_REFERENCE"]], check=True, capture_output=True,
                         text=True, timeout=60).stdout
    return json.loads(out)


class Lqr(unittest.TestCase):
    def test_riccati_solution_and_gain_match_scipy(self):
        for d in designs():
            with self.subTest(vehicle=d["vehicle"], T=d["T"]):
                self.assertTrue(d["converged"])
                A, B, Q, R = (np.array(d[k]) for k in ("Ad", "Bd", "Q", "R"))
                P = scipy.linalg.solve_discrete_are(A, B, Q, R)
                K = np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)
                # both solvers are backward stable; P spans ~1e2..1e6, the relative
                # difference of two double-precision solutions stays far below 1e-6
                self.assertLess(np.max(np.abs(np.array(d["P"]) - P)) / np.max(np.abs(P)), 1e-8)
                self.assertLess(np.max(np.abs(np.array(d["K"]) - K)) / np.max(np.abs(K)), 1e-8)
                self.assertLess(max(abs(np.linalg.eigvals(A - B @ K))), 1.0)

    def test_weights_are_brysons_rule_of_the_documented_defaults(self):
        # Q = diag(1 / x_max^2) over [p (3), phi, theta, v (3), dphi, dtheta, xi (3)] and
        # R = I / (0.15 m g)^2, from docs/benchmarks.md's defaults, computed here on their own
        d2r = np.pi / 180.0
        xmax = [0.5] * 3 + [10 * d2r] * 2 + [1.0] * 3 + [30 * d2r] * 2 + [2.0] * 3
        for d in designs():
            with self.subTest(vehicle=d["vehicle"], T=d["T"]):
                mass = {"paper": 2.75, "small": 1.5}[d["vehicle"]]
                np.testing.assert_allclose(np.array(d["Q"]), np.diag(1.0 / np.square(xmax)), rtol=1e-12)
                np.testing.assert_allclose(np.array(d["R"]), np.eye(3) / (0.15 * mass * 9.81) ** 2,
                                           rtol=1e-12)

    def test_discretization_matches_scipy_expm(self):
        # Ad, Bd are the ZOH of a continuous (A, B): exp([A B; 0 0] T) = [Ad Bd; 0 I], so
        # log(Ad) / T recovers A and the top-right block of the continuous augmented matrix
        # reproduces Bd
        for d in designs():
            with self.subTest(vehicle=d["vehicle"], T=d["T"]):
                Ad, Bd, T = np.array(d["Ad"]), np.array(d["Bd"]), d["T"]
                Ac = np.real(scipy.linalg.logm(Ad)) / T
                n, m = Bd.shape
                # Bd = int_0^T exp(Ac s) ds Bc  =>  Bc = (int ...)^-1 Bd
                M = np.zeros((2 * n, 2 * n))
                M[:n, :n] = Ac * T
                M[:n, n:] = np.eye(n) * T
                E = scipy.linalg.expm(M)
                Bc = np.linalg.solve(E[:n, n:], Bd)
                Mb = np.zeros((n + m, n + m))
                Mb[:n, :n] = Ac * T
                Mb[:n, n:] = Bc * T
                Eb = scipy.linalg.expm(Mb)
                self.assertLess(np.max(np.abs(Eb[:n, :n] - Ad)), 1e-9)
                self.assertLess(np.max(np.abs(Eb[:n, n:] - Bd)), 1e-9)
                # the continuous model is the hover linearization: eta' = nu, x'' not
                # depending on x (translation invariance), z'' = F_z / M
                self.assertLess(np.max(np.abs(Ac[:5, 5:10] - np.eye(5))), 1e-6)
                self.assertLess(np.max(np.abs(Ac[5:10, 0:3])), 1e-6)
                mass = {"paper": 2.75, "small": 1.5}[d["vehicle"]]
                self.assertAlmostEqual(Bc[7, 2], 1.0 / mass, places=6)


if __name__ == "__main__":
    unittest.main()
