#!/usr/bin/env python3
"""Reference pressure ratios of the US76 closed form's layers, for the us76 model's test
`pressure_ratio_is_within_four_eps_of_the_exact_ratio` (plugins/environment/src/us76.rs).

    python3 -m venv /tmp/mp && /tmp/mp/bin/pip install mpmath
    /tmp/mp/bin/python plugins/environment/data/us76_pressure_ratio.py > plugins/environment/data/us76_pressure_ratio.csv

For each of the seven layers below 86 km, every 250 m' from its base to its top: the exact
ratio p / p_b of the model's double-precision inputs (the base temperature T_b as the model
sums it up the layers in double precision, the gradient L, the height dh above the base,
g0 M0 / R* as the model rounds it), evaluated with mpmath at 200 bits and printed to 17
significant digits (round trip to the nearest double):
    gradient layers:   (T_b / (T_b + L dh)) ** (g0 M0 / (R* L))
    isothermal layers: exp(-(g0 M0 / R*) dh / T_b)
Python's floats are IEEE doubles as Rust's f64, so the inputs are the model's bit for bit.
"""

import mpmath

mpmath.mp.prec = 200

G0 = 9.80665
M0 = 28.9644e-3
R_STAR = 8.31432
HYDROSTATIC = G0 * M0 / R_STAR
H_BASE = [0.0, 11e3, 20e3, 32e3, 47e3, 51e3, 71e3]
LAPSE = [-6.5e-3, 0.0, 1.0e-3, 2.8e-3, 0.0, -2.8e-3, -2.0e-3]
R0 = 6356766.0
TOP = R0 * 86000.0 / (R0 + 86000.0)
STEP = 250.0

t_bases = [288.15]
for i in range(1, 7):
    t_bases.append(t_bases[-1] + LAPSE[i - 1] * (H_BASE[i] - H_BASE[i - 1]))

print("layer,dh_m,pressure_ratio")
for layer in range(7):
    t_b = mpmath.mpf(t_bases[layer])
    lapse = LAPSE[layer]
    end = H_BASE[layer + 1] if layer < 6 else TOP
    k = 0
    while True:
        dh = min(k * STEP, end - H_BASE[layer])
        x = mpmath.mpf(dh)
        if lapse == 0.0:
            ratio = mpmath.exp(-mpmath.mpf(HYDROSTATIC) * x / t_b)
        else:
            big_l = mpmath.mpf(lapse)
            ratio = (t_b / (t_b + big_l * x)) ** (mpmath.mpf(HYDROSTATIC) / big_l)
        print(f"{layer},{dh!r},{float(ratio)!r}")
        if dh == end - H_BASE[layer]:
            break
        k += 1
