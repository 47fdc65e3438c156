#!/usr/bin/python3
"""Independent reference for slung's model: derive the UAV + pendulum-load equations with
sympy's KanesMethod (no use of the paper's matrices) and evaluate the mass matrix and the
forcing vector at random states.

  M(eta) nu' = forcing(eta, nu, F, w),   forcing = F + w - C nu - G   (no damping; D is added
  by the test, as it is diagonal by definition in eq. (12))

Writes tests/data/kane_reference.csv. Run: /usr/bin/python3 tools/gen_kane_reference.py
"""
import csv
import pathlib
import random

import sympy as sp
from sympy.physics import mechanics as me


def derive():
    x, y, z, phi, theta = me.dynamicsymbols("x y z phi theta")
    ux, uy, uz, uphi, utheta = me.dynamicsymbols("ux uy uz uphi utheta")
    mc, mL, L, g = sp.symbols("m_c m_L L g", positive=True)
    Fx, Fy, Fz, wx, wy, wz = sp.symbols("F_x F_y F_z w_x w_y w_z")

    N = me.ReferenceFrame("N")  # NED, z down
    A = N.orientnew("A", "Axis", [phi, N.x])    # first about x ...
    B = A.orientnew("B", "Axis", [theta, A.y])  # ... then about the new y
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", x * N.x + y * N.y + z * N.z)  # UAV
    Q = P.locatenew("Q", L * B.z)                      # load, at p + L n
    P.set_vel(N, ux * N.x + uy * N.y + uz * N.z)
    A.set_ang_vel(N, uphi * N.x)
    B.set_ang_vel(A, utheta * A.y)
    Q.v2pt_theory(P, N, B)

    uav = me.Particle("uav", P, mc)
    load = me.Particle("load", Q, mL)
    loads = [(P, mc * g * N.z + (Fx + wx) * N.x + (Fy + wy) * N.y + (Fz + wz) * N.z),
             (Q, mL * g * N.z)]
    q = [x, y, z, phi, theta]
    u = [ux, uy, uz, uphi, utheta]
    kd = [qi.diff() - ui for qi, ui in zip(q, u)]
    km = me.KanesMethod(N, q_ind=q, u_ind=u, kd_eqs=kd)
    km.kanes_equations([uav, load], loads)
    MM = km.mass_matrix
    forcing = km.forcing
    syms = [mc, mL, L, g, x, y, z, phi, theta, ux, uy, uz, uphi, utheta, Fx, Fy, Fz, wx, wy, wz]
    plain = sp.symbols("mc mL L g x y z phi theta vx vy vz dphi dtheta Fx Fy Fz wx wy wz")
    sub = dict(zip(q + u, plain[4:14]))
    MM = MM.subs(sub)
    forcing = forcing.subs(sub)
    plain_map = dict(zip([mc, mL, L, g, Fx, Fy, Fz, wx, wy, wz], [plain[i] for i in (0, 1, 2, 3, 14, 15, 16, 17, 18, 19)]))
    return MM.subs(plain_map), forcing.subs(plain_map), plain


def main():
    MM, forcing, syms = derive()
    f_M = sp.lambdify(syms, MM, "numpy")
    f_f = sp.lambdify(syms, forcing, "numpy")
    rng = random.Random(20261212)
    rows = []
    for _ in range(64):
        vals = [rng.uniform(0.5, 5.0), rng.uniform(0.05, 2.0), rng.uniform(0.5, 6.0), rng.uniform(9.0, 10.0),
                rng.uniform(-50, 50), rng.uniform(-50, 50), rng.uniform(-50, 0),
                rng.uniform(-1.4, 1.4), rng.uniform(-1.4, 1.4),
                rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-3, 3), rng.uniform(-3, 3),
                rng.uniform(-30, 30), rng.uniform(-30, 30), rng.uniform(-60, 0),
                rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-5, 5)]
        M = f_M(*vals)
        f = f_f(*vals)
        rows.append(vals + [float(M[i][j]) for i in range(5) for j in range(5)] + [float(f[i][0]) for i in range(5)])
    header = [str(s) for s in syms] + [f"M{i}{j}" for i in range(5) for j in range(5)] + [f"f{i}" for i in range(5)]
    out = pathlib.Path(__file__).resolve().parent.parent / "tests" / "data" / "kane_reference.csv"
    out.parent.mkdir(parents=True, exist_ok=True)
    with open(out, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        for r in rows:
            w.writerow([repr(v) for v in r])
    print(f"wrote {len(rows)} states to {out}")


if __name__ == "__main__":
    main()
