#!/usr/bin/env python3
"""Side-by-side comparison of rts with RocketPy on a single-stage rocket.

Run from the repository root after `cargo build --release --workspace` and
`bash validation/rocketpy/setup.sh`:

    validation/rocketpy/.venv/bin/python validation/rocketpy/compare.py

A. Matched configuration: rts flies matched.json; RocketPy flies the same rocket
   with its Earth rotation (Coriolis) switched off, the same US 1976 atmosphere
   (given as a 1 m table), its default Somigliana gravity (which matched.json
   reproduces with a non-rotating spherical Earth), the same thrust table with
   linear interpolation, mass flow proportional to thrust, Cd = 0.45 power on and
   off, no aerodynamic surfaces (axial drag only, no moments), the same rail and
   rail-exit point, and tight integration tolerances. Bars: apogee and apogee
   time within 1 %, maximum speed and rail-exit speed within 0.5 %.

B. Default configuration (reported, no bars): RocketPy with Environment() and
   Flight() defaults (ISA tabulated at 100 points, Coriolis of the rotating
   Earth, LSODA rtol 1e-6, unlimited step) against rts in its reference
   configuration (wgs84_rotating.json: rotating WGS-84 Earth with J2) and
   against the matched rts flight.

Exit status 0 if every bar of A is met, 1 otherwise.
"""

import csv
import json
import math
import os
import subprocess
import sys
import tempfile

from importlib.metadata import version

import numpy as np
from rocketpy import Environment, Flight, GenericMotor, Rocket

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
RTS = os.path.join(ROOT, "target", "release", "rts")
PLUGIN_DIR = os.path.join(ROOT, "target", "release")

# ---------------------------------------------------------------- the rocket
# (the same numbers are in matched.json and wgs84_rotating.json)
THRUST_TABLE = [(0.0, 0.0), (0.05, 180.0), (1.8, 150.0), (1.9, 0.0)]
PROPELLANT_MASS = 0.25  # kg
DRY_MASS = 2.25  # kg (rocket without motor; motor dry mass 0)
RADIUS = 0.04  # m, reference area pi r^2
CD = 0.45  # power on = power off, every Mach
RAIL_LENGTH = 5.0  # m
INCLINATION = 85.0  # deg
HEADING = 0.0  # deg (north)
# RocketPy coordinates (tail_to_nose, origin at the dry CM): nozzle at -0.3 m,
# rail buttons at -0.2 m and +0.2 m. Effective rail length (RocketPy's rail-exit
# definition: distance the CM travels until the upper button leaves the rail) =
# rail length - |nozzle - upper button| = 5 - 0.5 = 4.5 m = rts exit_distance.
NOZZLE_POSITION = -0.3
UPPER_BUTTON = 0.2
LOWER_BUTTON = -0.2

BAR = {"apogee": 1.0, "apogee_time": 1.0, "max_speed": 0.5, "rail_exit_speed": 0.5}
LABEL = {
    "apogee": "apogee above launch [m]",
    "apogee_time": "apogee time [s]",
    "max_speed": "maximum speed [m/s]",
    "rail_exit_speed": "rail-exit speed [m/s]",
}


# ------------------------------------------------ US Standard Atmosphere 1976
# Closed form below 86 km (the formulas of rts's us76): geometric height ->
# geopotential with r0 = 6356766 m, R* = 8314.32 J/(kmol K), M0 = 28.9644.
_R0 = 6356766.0
_G0 = 9.80665
_RSTAR = 8314.32
_M0 = 28.9644
_LAYERS = [  # base geopotential height (m'), lapse (K/m')
    (0.0, -6.5e-3), (11000.0, 0.0), (20000.0, 1.0e-3), (32000.0, 2.8e-3),
    (47000.0, 0.0), (51000.0, -2.8e-3), (71000.0, -2.0e-3), (84852.0, 0.0),
]


def _layer_bases():
    t, p = 288.15, 101325.0
    bases = []
    for i, (hb, lapse) in enumerate(_LAYERS):
        bases.append((hb, lapse, t, p))
        if i + 1 < len(_LAYERS):
            dh = _LAYERS[i + 1][0] - hb
            if lapse == 0.0:
                p = p * math.exp(-_G0 * _M0 * dh / (_RSTAR * t))
            else:
                p = p * (t / (t + lapse * dh)) ** (_G0 * _M0 / (_RSTAR * lapse))
            t = t + lapse * dh
    return bases


_BASES = _layer_bases()


def us76(z):
    """Temperature (K) and pressure (Pa) at geometric height z (m), -1 km..86 km."""
    h = _R0 * z / (_R0 + z)
    hb, lapse, tb, pb = _BASES[0]
    for base in _BASES:
        if h >= base[0]:
            hb, lapse, tb, pb = base
    t = tb + lapse * (h - hb)
    if lapse == 0.0:
        p = pb * math.exp(-_G0 * _M0 * (h - hb) / (_RSTAR * tb))
    else:
        p = pb * (tb / t) ** (_G0 * _M0 / (_RSTAR * lapse))
    return t, p


def us76_density(z):
    t, p = us76(z)
    return p * _M0 / (_RSTAR * t)


# --------------------------------------------------------------------- RocketPy
def build_rocket(shift=0.0):
    """shift > 0 moves the nozzle and both rail buttons forward by `shift` (m)
    relative to the CM, keeping the effective rail length (diagnostic only)."""
    motor = GenericMotor(
        thrust_source=[list(p) for p in THRUST_TABLE],
        burn_time=THRUST_TABLE[-1][0],
        chamber_radius=0.03,
        chamber_height=0.2,
        chamber_position=0.3 - shift,  # propellant CM, motor coordinates: at the dry CM
        propellant_initial_mass=PROPELLANT_MASS,
        nozzle_radius=0.015,
        dry_mass=0.0,
        center_of_dry_mass_position=0.3 - shift,
        dry_inertia=(0.0, 0.0, 0.0),
        nozzle_position=0.0,
        interpolation_method="linear",
        coordinate_system_orientation="nozzle_to_combustion_chamber",
    )
    rocket = Rocket(
        radius=RADIUS,
        mass=DRY_MASS,
        inertia=(0.25, 0.25, 0.002),
        power_off_drag=CD,
        power_on_drag=CD,
        center_of_mass_without_motor=0.0,
        coordinate_system_orientation="tail_to_nose",
    )
    rocket.add_motor(motor, position=NOZZLE_POSITION + shift)
    rocket.set_rail_buttons(
        upper_button_position=UPPER_BUTTON + shift,
        lower_button_position=LOWER_BUTTON + shift,
    )
    return rocket


def rocketpy_matched_environment():
    env = Environment(latitude=0.0, longitude=0.0, elevation=0.0)  # Somigliana gravity
    heights = np.arange(-100.0, 5000.0 + 1.0, 1.0)
    tp = [us76(z) for z in heights]
    env.set_atmospheric_model(
        type="custom_atmosphere",
        pressure=[[z, p] for z, (t, p) in zip(heights, tp)],
        temperature=[[z, t] for z, (t, p) in zip(heights, tp)],
        wind_u=0.0,
        wind_v=0.0,
    )
    env.earth_rotation_vector = [0.0, 0.0, 0.0]  # non-rotating Earth: no Coriolis
    return env


def rocketpy_flight(env, matched, shift=0.0):
    rocket = build_rocket(shift)
    kwargs = dict(
        rocket=rocket,
        environment=env,
        rail_length=RAIL_LENGTH,
        inclination=INCLINATION,
        heading=HEADING,
        terminate_on_apogee=True,
    )
    if matched:
        kwargs.update(
            rtol=1e-10,
            atol=[1e-7] * 3 + [1e-9] * 3 + [1e-12] * 4 + [1e-12] * 3,
            max_time_step=0.002,
        )
    flight = Flight(**kwargs)
    sol = np.array(flight.solution)
    speed = np.sqrt(sol[:, 4] ** 2 + sol[:, 5] ** 2 + sol[:, 6] ** 2)
    return {
        "apogee": float(flight.apogee - env.elevation),
        "apogee_time": float(flight.apogee_time),
        "max_speed": float(np.max(speed)),
        "rail_exit_speed": float(flight.out_of_rail_velocity),
        "rail_exit_time": float(flight.out_of_rail_time),
        "effective_rail_length": float(flight.effective_1rl),
        # distance the CM has travelled along the rail in the recorded exit state
        "rail_exit_distance": float(np.linalg.norm(
            np.array(flight.out_of_rail_state[0:3]) - [0.0, 0.0, env.elevation])),
        "steps": len(sol),
        "_flight": flight,
    }


# -------------------------------------------------------------------------- rts
def run_rts(model):
    out = tempfile.mkdtemp(prefix="rts_rocketpy_")
    cmd = [RTS, "run", os.path.join(HERE, model), "--plugin-dir", PLUGIN_DIR, "-o", out]
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0:
        sys.exit(f"rts failed ({res.returncode}): {' '.join(cmd)}\n{res.stderr}")
    with open(os.path.join(out, "summary.json")) as f:
        summary = json.load(f)
    with open(os.path.join(out, "vehicle.csv")) as f:
        rows = list(csv.reader(f))
    head = rows[0]
    data = np.array([[float(x) for x in r] for r in rows[1:]])
    col = {h.split(" [")[0]: i for i, h in enumerate(head)}
    t = data[:, col["sim.time"]]
    alt = data[:, col["out.altitude_m"]]
    v = data[:, col["air.airspeed"]]  # still air: speed relative to the Earth
    k = int(np.argmax(v))
    vmax = v[k]
    if 0 < k < len(v) - 1 and t[k + 1] - t[k] > 1e-9 and t[k] - t[k - 1] > 1e-9:
        # parabola through the three rows around the maximum (1 ms output)
        a, b, _ = np.polyfit(t[k - 1:k + 2] - t[k], v[k - 1:k + 2], 2)
        if a < 0:
            vmax = max(vmax, float(np.polyval([a, b, v[k]], -b / (2 * a))))
    events = summary["bodies"][0]["events"]
    rail = next(e for e in events if e["name"] == "phase:rail")
    return {
        "apogee": float(alt[-1] - alt[0]),
        "apogee_time": float(t[-1]),
        "max_speed": float(vmax),
        "rail_exit_speed": float(rail["states"]["rail.rail_speed"][0]),
        "rail_exit_time": float(rail["time"]),
        "_t": t,
        "_alt": alt,
        "_cols": col,
        "_data": data,
    }


# ---------------------------------------------------------------------- report
def rel(a, b):
    return 100.0 * (a - b) / b


def table(title, rts, rpy, bars, names=("rts", "RocketPy")):
    """Rows of rts (first column) against rpy (second); rel. diff = (first - second) / second."""
    print(f"\n{title}")
    print(f"  {'quantity':26s} {names[0]:>14s} {names[1]:>14s} {'rel. diff':>10s}" +
          ("   bar     result" if bars else ""))
    ok = True
    for key in ["apogee", "apogee_time", "max_speed", "rail_exit_speed"]:
        d = rel(rts[key], rpy[key])
        line = f"  {LABEL[key]:26s} {rts[key]:14.6f} {rpy[key]:14.6f} {d:+9.4f}%"
        if bars:
            passed = abs(d) <= BAR[key]
            ok &= passed
            line += f"   {BAR[key]:.1f} %   {'PASS' if passed else 'FAIL'}"
        print(line)
    return ok


def main():
    if not os.path.exists(RTS):
        sys.exit(f"{RTS} not found: run `cargo build --release --workspace` first")
    print(f"RocketPy {version('rocketpy')}, numpy {np.__version__}, rts {RTS}")

    # A. matched
    rts_m = run_rts("matched.json")
    env_m = rocketpy_matched_environment()
    rpy_m = rocketpy_flight(env_m, matched=True)

    # consistency checks of the matched inputs
    c = rts_m["_cols"]
    d = rts_m["_data"]
    z = rts_m["_alt"]
    rho_rts = d[:, c["atm.density"]]
    rho_py = np.array([us76_density(x) for x in z])
    rho_rpy = np.array([env_m.density.get_value_opt(x) for x in z])
    g_rts = np.sqrt(sum(d[:, c[f"earth.gravitation_ecef[{i}]"]] ** 2 for i in range(3)))
    g_rpy = np.array([env_m.gravity.get_value_opt(x) for x in z])
    print("\nchecks of the matched inputs along the rts trajectory (0 to "
          f"{z.max():.1f} m):")
    print(f"  rts us76 density vs this script's US 1976:     max rel diff "
          f"{np.max(np.abs(rho_rts / rho_py - 1)):.2e}")
    print(f"  rts us76 density vs RocketPy matched density:  max rel diff "
          f"{np.max(np.abs(rho_rts / rho_rpy - 1)):.2e}")
    print(f"  rts gravity vs RocketPy Somigliana gravity:    max rel diff "
          f"{np.max(np.abs(g_rts / g_rpy - 1)):.2e}")
    env_d0 = Environment()
    rho_isa = np.array([env_d0.density.get_value_opt(x) for x in z])
    print(f"  (RocketPy default ISA density vs US 1976:      max rel diff "
          f"{np.max(np.abs(rho_isa / rho_py - 1)):.2e})")
    print(f"  RocketPy effective rail length {rpy_m['effective_rail_length']:.6f} m "
          f"(rts exit_distance 4.5 m); rail exit at t = {rpy_m['rail_exit_time']:.6f} s "
          f"(rts {rts_m['rail_exit_time']:.6f} s)")
    rocket = rpy_m["_flight"].rocket
    print(f"  RocketPy total mass at 0 s {rocket.total_mass(0):.6f} kg, at burnout "
          f"{rocket.total_mass(THRUST_TABLE[-1][0]):.6f} kg; CM offset from the dry CM "
          f"{max(abs(rocket.com_to_cdm_function(tt)) for tt in np.linspace(0, 1.9, 20)):.2e} m")
    print(f"  RocketPy matched run: {rpy_m['steps']} solution points (max step 2 ms)")

    ok = table("A. matched configuration (bars: apogee, apogee time 1 %; max speed, "
               "rail-exit speed 0.5 %)", rts_m, rpy_m, bars=True)

    # Diagnostic of the residual: RocketPy's 6-DOF translational equation has the
    # term mdot_dot (r_nozzle - r_CM) / m along the body axis (not in rts, which
    # applies the thrust table as the whole propulsive force); it integrates to
    # (r_nozzle - r_CM) (mdot(burnout) - mdot(rail exit)) / m over free flight.
    # Moving the nozzle (and the buttons, keeping the 4.5 m exit) to the CM removes it.
    mdot_exit = float(rocket.total_mass_flow_rate(rpy_m["rail_exit_time"]))
    print(f"\n  predicted speed surplus of that term at burnout: "
          f"{abs(NOZZLE_POSITION) * abs(mdot_exit) / DRY_MASS:.5f} m/s")
    rpy_n = rocketpy_flight(rocketpy_matched_environment(), matched=True,
                            shift=-NOZZLE_POSITION)
    table("A1. diagnostic: RocketPy with the nozzle at the CM (same effective rail length "
          f"{rpy_n['effective_rail_length']:.3f} m)", rts_m, rpy_n, bars=False,
          names=("rts", "RPy nozzle@CM"))

    # B. default
    rts_w = run_rts("wgs84_rotating.json")
    env_d = Environment()
    rpy_d = rocketpy_flight(env_d, matched=False)
    print(f"\n  RocketPy default run: {rpy_d['steps']} solution points")
    table("B. default configurations: rts on the rotating WGS-84 Earth (wgs84_rotating.json) "
          "vs RocketPy defaults (reported, no bars)", rts_w, rpy_d, bars=False,
          names=("rts WGS-84", "RPy default"))
    table("B1. rts matched (matched.json) vs RocketPy defaults", rts_m, rpy_d, bars=False,
          names=("rts matched", "RPy default"))
    table("B2. rts on the rotating WGS-84 Earth vs rts matched (effect of rts's own Earth model)",
          rts_w, rts_m, bars=False, names=("rts WGS-84", "rts matched"))
    # Diagnostic: RocketPy's default environment (ISA table, Coriolis) with the
    # matched integration settings, to separate its default physics from its
    # default numerics.
    rpy_dt = rocketpy_flight(Environment(), matched=True)
    table("B3. diagnostic: RocketPy default environment with the matched tolerances "
          "(rtol 1e-10, max step 2 ms) vs RocketPy defaults", rpy_dt, rpy_d, bars=False,
          names=("RPy tight", "RPy default"))
    table("B4. diagnostic: rts on the rotating WGS-84 Earth vs RocketPy default environment "
          "with the matched tolerances", rts_w, rpy_dt, bars=False,
          names=("rts WGS-84", "RPy tight"))
    print(f"\n  rail exit recorded by RocketPy: matched run t = {rpy_m['rail_exit_time']:.6f} s "
          f"at {rpy_m['rail_exit_distance']:.6f} m along the rail; default run "
          f"t = {rpy_d['rail_exit_time']:.6f} s at {rpy_d['rail_exit_distance']:.6f} m "
          f"(effective rail length {rpy_d['effective_rail_length']:.3f} m; rts "
          f"t = {rts_w['rail_exit_time']:.6f} s at 4.5 m)")

    print(f"\nmatched comparison: {'ALL BARS MET' if ok else 'SOME BARS NOT MET'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
