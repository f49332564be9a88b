#!/usr/bin/python3
"""Independent reference values for tests/closures/test_drag.cpp: the four drag closures written
afresh from the papers (see include/spoutdem/closures/drag.hpp for the references and the β
convention), evaluated in Python double precision. Prints one C++ initialiser line per state:
{eps_f, d, slip, model, beta}. Usage: tools/closure_reference.py"""
import math

MU, RHO = 1.8e-5, 1.2


def re(eps_f, d, slip):
    return eps_f * RHO * slip * d / MU


def koch_hill(eps_f, d, slip):
    p = 1.0 - eps_f
    if p < 0.4:
        f0 = (1 + 3 * math.sqrt(p / 2) + (135 / 64) * p * (math.log(p) if p > 0 else 0) + 16.14 * p) / (
            1 + 0.681 * p - 8.48 * p ** 2 + 8.16 * p ** 3)
    else:
        f0 = 10 * p / eps_f ** 3
    f3 = 0.0673 + 0.212 * p + 0.0232 / eps_f ** 5
    return 18 * MU * eps_f ** 2 * p / d ** 2 * (f0 + 0.5 * f3 * re(eps_f, d, slip))


def beetstra(eps_f, d, slip):
    p, r = 1.0 - eps_f, re(eps_f, d, slip)
    f = 10 * p / eps_f ** 2 + eps_f ** 2 * (1 + 1.5 * math.sqrt(p))
    f += 0.413 * r / (24 * eps_f ** 2) * (1 / eps_f + 3 * p * eps_f + 8.4 * r ** -0.343) / (
        1 + 10 ** (3 * p) * r ** (-(1 + 4 * p) / 2))
    return 18 * MU * eps_f * p / d ** 2 * f


def cd(r):
    return 24 / r * (1 + 0.15 * r ** 0.687) if r < 1000 else 0.44


def gidaspow(eps_f, d, slip):
    p = 1.0 - eps_f
    if eps_f < 0.8:
        return 150 * p ** 2 * MU / (eps_f * d ** 2) + 1.75 * p * RHO * slip / d
    return 0.75 * cd(re(eps_f, d, slip)) * eps_f * p * RHO * slip / d * eps_f ** -2.65


def schiller_naumann(eps_f, d, slip):
    p = 1.0 - eps_f
    return 0.75 * cd(RHO * slip * d / MU) * p * RHO * slip / d


MODELS = [("koch_hill", koch_hill), ("beetstra", beetstra), ("wen_yu_ergun", gidaspow),
          ("schiller_naumann", schiller_naumann)]
for eps_f in (0.99, 0.9, 0.7, 0.45):
    for d in (0.0015, 0.0025):
        for slip in (0.05, 1.0, 8.0):
            for name, f in MODELS:
                print(f"    {{{eps_f}, {d}, {slip}, DragModel::{name}, {f(eps_f, d, slip)!r}}},")
