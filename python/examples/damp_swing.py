#!/usr/bin/python3
"""A position controller written in Python that damps the load's swing, flown on slung's
plant, sensors and wind (docs/python.md).

The law: a PD on the position error with the reference's acceleration fed forward, plus the
crane operator's trick -- accelerate the suspension point toward where the load is moving
relative to it. For a pendulum on a moving pivot, L theta'' = -g theta - a_pivot; with
a_pivot = k L theta' the swing gets the damping term k L theta'. Here the load's
displacement relative to the UAV is L n with n = (sin theta_L, -sin phi_L cos theta_L, ...)
(docs/model.md), so the term is k L (dtheta_L, -dphi_L, 0) for small angles.

Run from the repository after `make`:
    PYTHONPATH=build/python /usr/bin/python3 python/examples/damp_swing.py
"""
import os
import sys

import numpy as np

import slung

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


class SwingDampingPD:
    """F = m (a_ref + kp e + kd de + k L n_dot_horizontal) - m g e_z, m = m_c + m_L."""

    def __init__(self, mass, length, gravity=9.81, kp=0.5, kd=1.0, k_swing=0.0):
        self.m, self.length, self.g = mass, length, gravity
        self.kp, self.kd, self.k_swing = kp, kd, k_swing

    def start(self, measured):
        pass  # nothing to initialize; slung calls it once at t = 0

    def step(self, measured, dt):
        ref = measured["reference"]
        e = ref["r"] - measured["p_N"]
        de = ref["dr"] - measured["v_N"]
        a = ref["ddr"] + self.kp * e + self.kd * de
        # the load's horizontal velocity relative to the UAV, from the measured angle rates
        swing = self.k_swing * self.length * np.array([measured["dtheta_L"], -measured["dphi_L"], 0.0])
        a = a + swing
        return self.m * (a - np.array([0.0, 0.0, self.g]))


def fly(k_swing, scenario=None):
    scenario = scenario or slung.Scenario.load(os.path.join(ROOT, "scenarios", "step.yaml"),
                                               {"damping.mode": "none"})
    model = scenario.to_dict()
    mass = model["vehicle"]["mass"] + model["load"]["mass"]
    length = model["load"]["length"]
    sim = slung.Simulator(scenario, controller=SwingDampingPD(mass, length, k_swing=k_swing))
    return sim.run()


def main():
    rows = {}
    for k in (0.0, 0.5):
        result = fly(k)
        rows[k] = result.metrics
        print(f"k_swing = {k:3.1f}: status {result.status}, swing peak {result.metrics['swing_peak_deg']:6.2f} deg, "
              f"residual RMS {result.metrics['swing_residual_rms_deg']:6.3f} deg, "
              f"tracking error mean {result.metrics['tracking_error_mean_m']:.3f} m")
    cut = 1.0 - rows[0.5]["swing_residual_rms_deg"] / rows[0.0]["swing_residual_rms_deg"]
    print(f"the swing feedback cuts the residual swing by {100 * cut:.1f} %")
    return rows


if __name__ == "__main__":
    main()
    sys.exit(0)
