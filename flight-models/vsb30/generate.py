#!/usr/bin/env python3
"""Generate the VSB-30 flight models and thrust curves of this folder from engineering estimates.

Every number of vsb30.json / vsb30_365kg.json / s31.eng / s30.eng is computed here from the
inputs in the INPUTS section, each with its source or its estimate and method (README.md
repeats them in tables). Run from anywhere:

    python3 flight-models/vsb30/generate.py          # rewrite the files of this folder
    python3 flight-models/vsb30/generate.py --check  # exit 1 if a file differs from its output

Standard library only. Stations are metres aft of the nose of the whole vehicle; they are the
same in every body (the structure does not move at a separation).
"""

import json
import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
G0 = 9.80665
RHO_PROPELLANT = 1772.0  # kg/m^3, HTPB/AP composite (vehicles-data.md 1.3: KSP mod density, G)

# ---------------------------------------------------------------------------------------------
# INPUTS (source or estimate; README.md "Numbers")
# ---------------------------------------------------------------------------------------------
DIAMETER = 0.557  # m, S30/S31 case diameter (AEB Sonda III; SSC TEXUS 51/52 page)
RADIUS = DIAMETER / 2.0
REF_AREA = math.pi * DIAMETER**2 / 4.0
CASE_INNER_RADIUS = 0.265  # m, estimate: 13.5 mm of steel wall plus insulation inside 278.5 mm

# Launch site: the Skylark tower at Esrange (vehicles-data.md 1.1: 67 53'35" N, 21 6'25" E).
LAUNCH_LAT = 67.0 + 53.0 / 60.0 + 35.0 / 3600.0
LAUNCH_LON = 21.0 + 6.0 / 60.0 + 25.0 / 3600.0
LAUNCH_HEIGHT = 330.0  # m above the ellipsoid, estimate (Esrange plateau ~300-340 m; not sourced)
GROUND_HEIGHT = LAUNCH_HEIGHT  # impacts on a level ground at the launcher's height (simplification)
ELEVATION_DEG = 87.0  # estimate (vehicles-data.md 6.9: 85-87 deg); the high end, for a 60-90 km range
AZIMUTH_DEG = 0.0  # estimate: Esrange flights land north of the range (TEXUS 49/50)
RAIL_EXIT_DISTANCE = 29.0  # m, estimate: tuned so that rail exit speed is ~60 m/s (SpaceDaily)

# Timeline (estimates; vehicles-data.md 6.1 and 6.5)
S30_IGNITION_DELAY = 9.0  # s after S31 burnout (sequencer time; not public)
DESPIN_DELAY = 20.0  # s after S30 burnout: yo-yo release (above ~70 km: no aerodynamic spin-up after it)
PAYLOAD_SEPARATION_DELAY = 5.0  # s after the yo-yo release
PARACHUTE_ALTITUDE = 5000.0  # m, estimate (main parachute deployment height above the ellipsoid)


def motor_curve(shape, burn_time, impulse):
    """A thrust curve (vacuum) of the normalised shape [(t/tb, F/Favg)], scaled to `impulse`
    (trapezoidal area, the fixed_motor's linear interpolation)."""
    t = [s * burn_time for s, _ in shape]
    f = [v for _, v in shape]
    area = sum(0.5 * (f[i] + f[i + 1]) * (t[i + 1] - t[i]) for i in range(len(t) - 1))
    k = impulse / area
    return t, [k * v for v in f]


# S31: 650 kg (vehicles.md), Isp_vac estimate, regressive wagon-wheel shape (vehicles-data 6.1)
S31 = {
    "propellant": 650.0,
    "isp_vacuum": 258.0,  # s, estimate (HTPB composite, short low-expansion booster nozzle)
    "burn_time": 13.0,  # s, estimate (vehicles-data 6.1: 12-14 s)
    "exit_radius": 0.19,  # m, estimate: exit diameter 0.68 of the case (vehicles-data 6.2)
    "shape": [(0.0, 0.0), (0.015, 1.62), (0.10, 1.50), (0.30, 1.22), (0.50, 1.08), (0.70, 0.96),
              (0.85, 0.86), (0.93, 0.55), (1.0, 0.0)],
}
# S30: 880 kg (vehicles.md), near-neutral shape, 1-2 s rise, 2-3 s tail-off (vehicles-data 6.1)
S30 = {
    "propellant": 880.0,
    "isp_vacuum": 265.0,  # s, estimate (HTPB composite, upper-stage nozzle)
    "burn_time": 21.5,  # s, estimate (vehicles-data 6.1: 19-22 s)
    "exit_radius": 0.20,  # m, estimate (A_e 0.126 m^2: 102 kN SL <-> 115 kN vacuum, 1.4 cross-check)
    "shape": [(0.0, 0.0), (0.06, 1.0), (0.30, 1.06), (0.55, 1.06), (0.80, 1.02), (0.88, 0.95),
              (0.95, 0.40), (1.0, 0.0)],
}


def add_curve(m):
    impulse = m["propellant"] * m["isp_vacuum"] * G0
    m["impulse"] = impulse
    m["time"], m["thrust"] = motor_curve(m["shape"], m["burn_time"], impulse)
    m["exit_area"] = math.pi * m["exit_radius"] ** 2


add_curve(S31)
add_curve(S30)

# Geometry (stations, m aft of the nose), estimates (README "Geometry"): overall length 12.6 m
# (sources: 12.5-12.8 m).
NOSE_LENGTH = 1.6  # ogive nose of the payload
PAYLOAD_END = 5.2
S30_CASE = (5.5, 8.5)
S30_GRAIN = (5.6, 8.4)
S30_EXIT = 8.9
S31_INTERSTAGE = (8.9, 9.6)
S31_CASE = (9.6, 12.0)
S31_GRAIN = (9.7, 11.9)
S31_EXIT = 12.6

# Fins (estimates, README "Aerodynamics"): four per set, trapezoidal.
S31_FINS = {"n": 4, "root": 1.10, "tip": 0.50, "span": 0.62, "le_station": 11.40, "sweep": 0.50,
            "cant_deg": 0.35}
S30_FINS = {"n": 4, "root": 1.05, "tip": 0.50, "span": 0.62, "le_station": 7.55, "sweep": 0.55,
            "cant_deg": 0.20}


def cyl_shell(m, r, length):
    """Thin cylindrical shell about its own CM: [Ixx, Iyy, Izz]."""
    ix = m * r * r
    it = m * (r * r / 2.0 + length**2 / 12.0)
    return [ix, it, it]


def hollow_cyl(m, ro, ri, length):
    ix = m * (ro * ro + ri * ri) / 2.0
    it = m * ((ro * ro + ri * ri) / 4.0 + length**2 / 12.0)
    return [ix, it, it]


def solid_cyl(m, r, length):
    return hollow_cyl(m, r, 0.0, length)


def fin_set(m, fins):
    """N flat plates of total mass m: axial moment m r_c^2 with r_c the radius of the plate
    centroid; transverse moment half of it plus the chordwise spread."""
    rc = RADIUS + fins["span"] * (fins["root"] + 2 * fins["tip"]) / (3 * (fins["root"] + fins["tip"]))
    ix = m * rc * rc
    it = ix / 2.0 + m * fins["root"] ** 2 / 12.0
    return [ix, it, it]


def fin_centroid_station(fins):
    cr, ct, sw = fins["root"], fins["tip"], fins["sweep"]
    # chordwise centroid of a trapezoid with its tip leading edge `sweep` aft of the root's
    x = (cr * cr + cr * ct + ct * ct + sw * (cr + 2 * ct)) / (3 * (cr + ct))
    return fins["le_station"] + x


def grain(m_p, station):
    lo, hi = station
    length = hi - lo
    volume = m_p / RHO_PROPELLANT
    port = math.sqrt(max(0.0, math.pi * CASE_INNER_RADIUS**2 * length - volume) / (math.pi * length))
    return hollow_cyl(m_p, CASE_INNER_RADIUS, port, length), port


def payload_components(payload_mass):
    # Payload: nose cone, experiment modules, service and recovery systems, 0-5.2 m; modelled as
    # a solid cylinder of radius 0.2 m (axial) and a uniform rod (transverse) centred at 2.7 m
    # (a little aft of mid-length: the nose cone is light).
    ln = PAYLOAD_END
    return [{"name": "payload", "mass": payload_mass, "cm_station": 2.7,
             "inertia_diag": [payload_mass * 0.2**2 / 2.0 * 1.5,
                              payload_mass * (ln**2 / 12.0 + 0.2**2 / 4.0),
                              payload_mass * (ln**2 / 12.0 + 0.2**2 / 4.0)]}]


YOYO_MASS = 1.5  # kg each, estimate (sized with the cable length for full despin, README)
YOYO_STATION = 5.35  # on the S30 forward adapter


def yoyo_component(name, sign):
    return {"name": name, "mass": YOYO_MASS, "cm_station": YOYO_STATION,
            "cm_offset": [0.0, sign * RADIUS], "inertia_diag": [round(yoyo_inertia(), 9)] * 3}


def yoyo_inertia():
    """A yo-yo mass as a steel sphere (7850 kg/m^3): 0.4 m r^2 about its centre."""
    r = (YOYO_MASS / (7850.0 * 4.0 / 3.0 * math.pi)) ** (1.0 / 3.0)
    return 0.4 * YOYO_MASS * r * r


S30_PARTS = [
    ("s30_adapter", 27.0, 5.35, lambda m: cyl_shell(m, RADIUS, 0.3)),
    ("s30_case", 200.0, 7.0, lambda m: cyl_shell(m, 0.272, S30_CASE[1] - S30_CASE[0])),
    ("s30_nozzle", 50.0, 8.65, lambda m: cyl_shell(m, 0.17, 0.5)),
    ("s30_fins", 50.0, fin_centroid_station(S30_FINS), lambda m: fin_set(m, S30_FINS)),
]
S31_PARTS = [
    ("s31_interstage", 45.0, 9.25, lambda m: cyl_shell(m, RADIUS, 0.7)),
    ("s31_case", 205.0, 10.8, lambda m: cyl_shell(m, 0.272, S31_CASE[1] - S31_CASE[0])),
    ("s31_nozzle", 55.0, 12.3, lambda m: cyl_shell(m, 0.17, 0.6)),
    ("s31_fins", 68.0, fin_centroid_station(S31_FINS), lambda m: fin_set(m, S31_FINS)),
    ("s31_roll_motors", 17.0, 11.2, lambda m: [m * RADIUS**2, m * RADIUS**2 / 2, m * RADIUS**2 / 2]),
]


def parts(lst):
    return [{"name": n, "mass": m, "cm_station": round(x, 6), "inertia_diag": [round(v, 6) for v in f(m)]}
            for n, m, x, f in lst]


S30_GRAIN_I, S30_PORT = grain(S30["propellant"], S30_GRAIN)
S31_GRAIN_I, S31_PORT = grain(S31["propellant"], S31_GRAIN)
S30_GRAIN_X = 0.5 * (S30_GRAIN[0] + S30_GRAIN[1])
S31_GRAIN_X = 0.5 * (S31_GRAIN[0] + S31_GRAIN[1])


def propellant(name, m, x, inertia, burning):
    if burning:
        return {"name": name, "propellant": True, "mass_full": m, "cm_station": x,
                "inertia_diag_full": [round(v, 6) for v in inertia]}
    return {"name": name, "mass": m, "cm_station": x, "inertia_diag": [round(v, 6) for v in inertia]}


def composite(components, fed=None):
    """Mass, CM station and inertia [Ixx, Iyy] of a list of components (propellant full)."""
    mt = 0.0
    mx = 0.0
    for c in components:
        m = c.get("mass", c.get("mass_full"))
        mt += m
        mx += m * c["cm_station"]
    xc = mx / mt
    ix = 0.0
    iy = 0.0
    for c in components:
        m = c.get("mass", c.get("mass_full"))
        i = c.get("inertia_diag", c.get("inertia_diag_full"))
        off = c.get("cm_offset", [0.0, 0.0])
        ix += i[0] + m * (off[0] ** 2 + off[1] ** 2)
        iy += i[1] + m * ((c["cm_station"] - xc) ** 2 + off[1] ** 2)
    return mt, xc, ix, iy


# ---------------------------------------------------------------------------------------------
# Aerodynamics: component build-up (README "Aerodynamics")
# ---------------------------------------------------------------------------------------------
MACH = [0.0, 0.5, 0.8, 0.9, 1.0, 1.1, 1.2, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0]


def fin_cn_alpha(fins, mach):
    """Normal-force slope of a fin set (per rad, on REF_AREA): Barrowman below Mach 0.8 (with
    Prandtl-Glauert), linear supersonic panel theory 4/beta on the exposed area of N/2 panels above
    Mach 1.2, linear in between; body-fin interference 1 + R/(s + R)."""
    n, cr, ct, s = fins["n"], fins["root"], fins["tip"], fins["span"]
    k_int = 1.0 + RADIUS / (s + RADIUS)
    lm = math.hypot(s, fins["sweep"] + ct / 2.0 - cr / 2.0)

    def sub(m):
        pg = 1.0 / math.sqrt(1.0 - min(m, 0.8) ** 2)
        return k_int * pg * 4.0 * n * (s / DIAMETER) ** 2 / (1.0 + math.sqrt(1.0 + (2.0 * lm / (cr + ct)) ** 2))

    def sup(m):
        beta = math.sqrt(m * m - 1.0)
        area = 0.5 * (cr + ct) * s
        return k_int * (n / 2.0) * 4.0 / beta * area / REF_AREA

    if mach <= 0.8:
        return sub(mach)
    if mach >= 1.2:
        return min(sup(mach), sub(0.8))
    w = (mach - 0.8) / 0.4
    return (1 - w) * sub(0.8) + w * min(sup(1.2), sub(0.8))


def fin_cp(fins, mach):
    """Fin-set CP station: Barrowman subsonic, the area centroid supersonic, linear between."""
    cr, ct, sw = fins["root"], fins["tip"], fins["sweep"]
    xs = fins["le_station"] + sw * (cr + 2 * ct) / (3 * (cr + ct)) + (cr + ct - cr * ct / (cr + ct)) / 6.0
    xsup = fin_centroid_station(fins)
    if mach <= 0.8:
        return xs
    if mach >= 1.2:
        return xsup
    w = (mach - 0.8) / 0.4
    return (1 - w) * xs + w * xsup


NOSE_CN = 2.0  # slender-body theory, per rad
NOSE_CP = 0.466 * NOSE_LENGTH  # tangent ogive (Barrowman)
BODY_LIFT_K = 1.0  # crossflow body lift is neglected in the linear slope (small alpha)


def ca_template(mach):
    """Zero-lift axial-force shape of a fin-stabilised slender rocket (vehicles-data.md 6.6):
    flat to Mach 0.8, a linear rise to 1.8x at Mach 1.1, then falling as (1.1/M)^0.5 (0.6x at
    Mach 10). Returns (shape, base-drag share of it): the base share is 0.30 subsonic, 0.25
    supersonic (the base pressure falls as Mach rises)."""
    if mach <= 0.8:
        shape = 1.0
    elif mach <= 1.1:
        shape = 1.0 + 0.8 * (mach - 0.8) / 0.3
    else:
        shape = 1.8 * (1.1 / mach) ** 0.5
    base = 0.30 if mach <= 1.1 else 0.25
    return shape, base


def aero_tables(fin_sets, cm_ref, cant_ref_deg, ca0, nose=True):
    cn, cp, ca_off, ca_on, cmq, clp, cld = [], [], [], [], [], [], []
    for m in MACH:
        fins = [(fin_cn_alpha(f, m), fin_cp(f, m), f) for f in fin_sets]
        ncn = NOSE_CN if nose else 0.0
        cna = ncn + sum(c for c, _, _ in fins)
        x = (ncn * NOSE_CP + sum(c * xp for c, xp, _ in fins)) / cna
        cn.append(round(cna, 5))
        cp.append(round(x, 5))
        shape, base = ca_template(m)
        ca_off.append(round(ca0 * shape, 5))
        # power on: the jet fills most of the base (exit area about half the base area): 60 %
        # of the base drag removed
        ca_on.append(round(ca0 * shape * (1.0 - 0.6 * base), 5))
        # pitch damping about cm_ref: -2 sum CN_i ((x_i - x_cm)/d)^2, plus the nose
        dmp = -2.0 * (ncn * ((NOSE_CP - cm_ref) / DIAMETER) ** 2
                      + sum(c * ((xp - cm_ref) / DIAMETER) ** 2 for c, xp, _ in fins))
        cmq.append(round(dmp, 4))
        # roll: single-fin slope C1 = 2 CN_set / N at the mean-aerodynamic-chord radius r_f:
        # damping -2 N C1 (r_f/d)^2, cant forcing N C1 (r_f/d) delta (per rad of cant_ref)
        lp = 0.0
        ld = 0.0
        for c, _, f in fins:
            c1 = 2.0 * c / f["n"]
            rf = RADIUS + f["span"] * (f["root"] + 2 * f["tip"]) / (3 * (f["root"] + f["tip"]))
            lp += -2.0 * f["n"] * c1 * (rf / DIAMETER) ** 2
            ld += f["n"] * c1 * (rf / DIAMETER) * f["cant_deg"] / cant_ref_deg
        clp.append(round(lp, 4))
        cld.append(round(ld, 4))
    return {"cn_alpha": cn, "cp_station": cp, "ca_power_off": ca_off, "ca_power_on": ca_on,
            "cm_q": cmq, "cl_p": clp, "cl_delta": cld}


def linear_aero(tables, power):
    p = {"reference_area": round(REF_AREA, 8), "reference_length": DIAMETER, "mach": MACH,
         "ca_power_off": tables["ca_power_off"], "cn_alpha": tables["cn_alpha"],
         "cp_station": tables["cp_station"], "cm_q": tables["cm_q"], "cl_p": tables["cl_p"],
         "power": power}
    if power == "on":
        p["ca_power_on"] = tables["ca_power_on"]
    if any(abs(v) > 0 for v in tables["cl_delta"]):
        p["cl_delta"] = tables["cl_delta"]
        p["fin_cant_deg"] = 1.0
    return {"kind": "linear_axisymmetric", "params": p}


# ---------------------------------------------------------------------------------------------
# Flight-model builders
# ---------------------------------------------------------------------------------------------
EARTH = {"semi_major_axis": 6378137.0, "flattening": 1.0 / 298.257223563, "gm": 3.986004418e14,
         "j2": 1.082629821e-3, "rotation_rate": 7.292115e-5}
PLUGINS = ["environment", "mass", "aerodynamics", "propulsion", "dynamics", "auxiliary"]
RTOL = 1e-5  # the loosest decade at which `rts run --convergence` (tolerances / 10) moves the apogee by < 1 m (0.31 m) and every impact point by < 10 m (2.4 m, the yo-yos): the integrator ends its steps at the thrust-curve corners (breakpoints)
H_MAX = 2.0


def env_models():
    return {
        "earth": {"kind": "wgs84_j2"},
        "atm": {"kind": "us76"},
        "wind": {"kind": "still_air"},
        "air": {"kind": "air_data"},
        "out": {"kind": "standard_outputs"},
        "range": {"kind": "launch_range", "params": {"launch_latitude_deg": LAUNCH_LAT,
                                                      "launch_longitude_deg": LAUNCH_LON}},
    }


ENV = ["earth", "atm", "wind", "air", "out", "range"]


def motor(m, thrust_station, eng_file):
    return {"kind": "fixed_motor", "params": {
        "eng_file": eng_file, "reference": "vacuum", "exit_area": round(m["exit_area"], 8),
        "propellant_mass": m["propellant"],
        "thrust_station": thrust_station, "exit_station": thrust_station,
        "exit_radius": m["exit_radius"]}}


def stack_components():
    return (payload_components(PAYLOAD_MASS)
            + [yoyo_component("yoyo_1", 1.0), yoyo_component("yoyo_2", -1.0)]
            + parts(S30_PARTS)
            + [propellant("s30_propellant", S30["propellant"], S30_GRAIN_X, S30_GRAIN_I, False)]
            + parts(S31_PARTS)
            + [propellant("s31_propellant", S31["propellant"], S31_GRAIN_X, S31_GRAIN_I, True)])


def upper_components(burning=True):
    return (payload_components(PAYLOAD_MASS)
            + [yoyo_component("yoyo_1", 1.0), yoyo_component("yoyo_2", -1.0)]
            + parts(S30_PARTS)
            + [propellant("s30_propellant", S30["propellant"], S30_GRAIN_X, S30_GRAIN_I, burning)])


def eng_text(name, m, length_mm):
    lines = [f"; {name}: estimated vacuum thrust curve (flight-models/vsb30/generate.py; not a",
             f"; measured curve). Impulse {m['impulse']:.1f} N*s = {m['propellant']} kg x "
             f"{m['isp_vacuum']} s x g0; burn {m['burn_time']} s.",
             f"{name} {DIAMETER * 1000:.0f} {length_mm:.0f} 0 {m['propellant']:.3f} "
             f"{m['propellant']:.3f} IAE-estimate"]
    for t, f in zip(m["time"], m["thrust"]):
        lines.append(f"   {t:.4f} {f:.3f}")
    return "\n".join(lines) + "\n"


def write_eng(path, name, m, length_mm):
    with open(path, "w") as fh:
        fh.write(eng_text(name, m, length_mm))


PAYLOAD_MASS = 400.0


def stack_body():
    comps = stack_components()
    _, xcm, _, _ = composite(comps)
    aero = aero_tables([S31_FINS, S30_FINS], xcm, 1.0, STACK_CA0)
    models = env_models()
    models.update({
        "s31": motor(S31, S31_EXIT, "s31.eng"),
        "roll_motors": {"kind": "spin_motors", "params": {"torque": {
            "time": [0.0, 0.1, SIR_BURN - 0.1, SIR_BURN],
            "torque": [0.0, SIR_TORQUE, SIR_TORQUE, 0.0]}}},
        "mass": {"kind": "component_mass", "params": {"components": comps}},
        "aero": linear_aero(aero, "on"),
        "rail": {"kind": "rail_launch", "params": {
            "geodetic_latitude_deg": LAUNCH_LAT, "longitude_deg": LAUNCH_LON,
            "geodetic_altitude": LAUNCH_HEIGHT + xcm_height(xcm), "elevation_deg": ELEVATION_DEG,
            "azimuth_deg": AZIMUTH_DEG, "exit_distance": RAIL_EXIT_DISTANCE}},
        "motion": {"kind": "six_dof_euler231", "params": {"initial_state": "inputs",
                                                          "variable_mass_moments": "full"}},
    })
    connect = {
        "mass.s31_propellant_mass": "s31.propellant_mass",
        "mass.s31_propellant_flow": "s31.mass_flow",
        "motion.initial_position_ecef": "rail.position_ecef",
        "motion.initial_velocity_rel_ecef": "rail.velocity_rel_ecef",
        "motion.initial_dcm_body_from_ecef": "rail.dcm_body_from_ecef",
        "motion.initial_rate_inertial_body": "rail.rate_inertial_body",
    }
    phases = [
        {"name": "rail", "models": ENV + ["s31", "mass", "aero", "rail"],
         "until": {"event": "rail.exit"}},
        {"name": "s31_burn", "models": ENV + ["s31", "roll_motors", "mass", "aero", "motion"],
         "until": {"event": "s31.burnout"}},
    ]
    return {"models": models, "connect": connect, "phases": phases}, xcm, aero


def xcm_height(xcm):
    """Height of the CM above the rail's foot: the nozzle exit at the foot, the CM
    (S31_EXIT - xcm) up the rail."""
    return (S31_EXIT - xcm) * math.sin(math.radians(ELEVATION_DEG))


def upper_single(init):
    """The S30 stack flown as one body from hand-written initial conditions (tuning)."""
    init = dict(init)
    t0 = init.pop("_t0")
    comps = upper_components(True)
    _, xcm, _, _ = composite(comps)
    aero = aero_tables([S30_FINS], xcm, 1.0, UPPER_CA0)
    models = env_models()
    models.update({
        "s30": motor(S30, S30_EXIT, "s30.eng"),
        "mass": {"kind": "component_mass", "params": {"components": comps}},
        "mass_unlit": {"kind": "component_mass", "params": {"components": upper_components(False)}},
        "aero_off": linear_aero(aero, "off"),
        "aero_on": linear_aero(aero, "on"),
        "motion": {"kind": "six_dof_euler231", "params": dict(init, variable_mass_moments="full")},
    })
    connect = {"mass.s30_propellant_mass": "s30.propellant_mass",
               "mass.s30_propellant_flow": "s30.mass_flow"}
    phases = [
        {"name": "coast", "models": ENV + ["mass_unlit", "aero_off", "motion"],
         "until": {"time": t0 + S30_IGNITION_DELAY}},
        {"name": "s30_burn", "models": ENV + ["s30", "mass", "aero_on", "motion"],
         "until": {"event": "s30.burnout"}},
        {"name": "climb", "models": ENV + ["s30", "mass", "aero_off", "motion"],
         "until": {"variable": "out.altitude_m", "crosses": 100000.0, "direction": "up"}},
        {"name": "to_apogee", "models": ENV + ["s30", "mass", "aero_off", "motion"],
         "until": {"variable": "out.velocity_ned_m_s", "index": 2, "crosses": 0.0, "direction": "up"}},
        {"name": "fall", "models": ENV + ["s30", "mass", "aero_off", "motion"],
         "until": {"variable": "out.altitude_m", "crosses": 100000.0, "direction": "down"}},
    ]
    return {"models": models, "connect": connect, "phases": phases}, xcm, aero


def flight(name, desc, body, start_time=None):
    d = {"name": name, "description": desc, "plugins": PLUGINS, "earth": EARTH,
         "integrator": {"method": "dopri5", "rtol": RTOL, "h_max": H_MAX}}
    d.update(body)
    d["output"] = {"interval": 0.5, "column_names": "qualified"}
    return d


STACK_CA0 = 0.45
UPPER_CA0 = 0.40
SIR_TORQUE = 600.0
SIR_BURN = 1.5


def dump(path, obj):
    with open(path, "w") as fh:
        fh.write(json.dumps(obj, indent=1) + "\n")



# ---------------------------------------------------------------------------------------------
# The multi-body flight
# ---------------------------------------------------------------------------------------------
YOYO_SPHERE_RADIUS = (YOYO_MASS / (7850.0 * 4.0 / 3.0 * math.pi)) ** (1.0 / 3.0)  # steel sphere
YOYO_INERTIA = 0.4 * YOYO_MASS * YOYO_SPHERE_RADIUS**2
YOYO_CD = 1.0  # estimate: sphere (0.5 subsonic, ~0.9 supersonic) plus its trailing cord
YOYO_CORD = None  # m, set below: full despin of the despun body's roll inertia

PAYLOAD_TUMBLE_CD = 1.0  # on the mean projected area of a tumbling cylinder (surface / 4)
S30_TUMBLE_CD = 1.0
CHUTE_TOUCHDOWN_SPEED = 30.0 / 3.6  # m/s, ESA MASER captions (vehicles-data.md 1.1)
CHUTE_INFLATION_TIME = 8.0  # s, estimate (a reefed main canopy opening over several seconds)
CHUTE_INFLATION_EXPONENT = 2.0  # estimate: slow start of the opening
RHO_GROUND = 1.1865  # kg/m^3, US76 at 330 m (the chute is sized at touchdown)
DROGUE_MACH = 0.8  # estimate: the drogue deploys once the tumbling payload is subsonic
DROGUE_DESCENT_SPEED = 50.0  # m/s at the main's deployment height, estimate (drogue sizing)
RHO_MAIN_DEPLOYMENT = 0.7364  # kg/m^3, US76 at 5 km (the drogue is sized there)
DROGUE_INFLATION_TIME = 1.0  # s, estimate (a small unreefed drogue)

SEPARATION_CONNECT = ["position_ecef", "velocity_rel_ecef", "dcm_body_from_ecef", "rate_inertial_body"]

OUTPUT_VARIABLES = ["out.*", "range.*", "air.mach", "air.dynamic_pressure",
                    "air.total_angle_of_attack", "mass.mass", "mass.cm_station", "mass.inertia"]


def separated_motion(parent, skip_rate=False):
    connect = {f"motion.initial_{p}": f"{parent}.motion.{p}" for p in SEPARATION_CONNECT
               if not (skip_rate and p == "rate_inertial_body")}
    connect["motion.initial_cm_station"] = f"{parent}.mass.cm_station"
    return {"kind": "six_dof_euler231", "params": {"initial_state": "separation",
                                                   "variable_mass_moments": "full"}}, connect


def ground_phase(name, models, h_max=None):
    p = {"name": name, "models": models,
         "until": {"variable": "out.altitude_m", "crosses": GROUND_HEIGHT, "direction": "down"}}
    if h_max:
        p["h_max"] = h_max
    return p


def tumbling_drag(area, cd):
    return {"kind": "constant_coefficients", "params": {"reference_area": round(area, 6), "cd": cd}}


def tumbling_area(length):
    """Mean projected area of a tumbling convex cylinder: a quarter of its surface (Cauchy)."""
    return (math.pi * DIAMETER * length + 2.0 * REF_AREA) / 4.0


def bodies():
    out = {}
    stack, xcm_stack, aero_stack = stack_body()
    out["stack"] = stack

    # S31 spent stage: drag-separates at S31 burnout (no separation system, vehicles.md)
    comps31 = parts(S31_PARTS)
    _, x31, _, _ = composite(comps31)
    aero31 = aero_tables([S31_FINS], x31, 1.0, S31_SPENT_CA0, nose=False)
    aero31 = dict(aero31)
    m, c = separated_motion("stack")
    models = env_models()
    models.update({"mass": {"kind": "component_mass", "params": {"components": comps31}},
                   "aero": linear_aero_spent(aero31), "motion": m})
    out["s31_spent"] = {"separates_from": {"body": "stack", "event": "phase:s31_burn"},
                        "models": models, "connect": c,
                        "phases": [ground_phase("fall", "all")]}

    # Upper stack: S30 + payload, S30 ignition after a coast, burn, coast to the yo-yo release
    comps = upper_components(True)
    _, xcm, _, _ = composite(comps)
    aero = aero_tables([S30_FINS], xcm, 1.0, UPPER_CA0)
    m, c = separated_motion("stack")
    c["motion.cm_station"] = "mass_unlit.cm_station"
    models = env_models()
    models.update({
        "s30": motor(S30, S30_EXIT, "s30.eng"),
        "mass_unlit": {"kind": "component_mass", "params": {"components": upper_components(False)}},
        "mass": {"kind": "component_mass", "params": {"components": comps}},
        "aero_off": linear_aero(aero, "off"),
        "aero_on": linear_aero(aero, "on"),
        "motion": m,
    })
    c.update({"mass.s30_propellant_mass": "s30.propellant_mass",
              "mass.s30_propellant_flow": "s30.mass_flow"})
    out["upper"] = {"separates_from": {"body": "stack", "event": "phase:s31_burn"},
                    "models": models, "connect": c, "phases": [
        {"name": "coast", "models": ENV + ["mass_unlit", "aero_off", "motion"],
         "until": {"after": "start", "delay": S30_IGNITION_DELAY}},
        {"name": "s30_burn", "models": ENV + ["s30", "mass", "aero_on", "motion"],
         "until": {"event": "s30.burnout"}},
        {"name": "spin_coast", "models": ENV + ["s30", "mass", "aero_off", "motion"],
         "until": {"after": "phase:s30_burn", "delay": DESPIN_DELAY}},
    ]}

    # Despun upper stack (payload + spent S30, yo-yos released)
    comps_d = payload_components(PAYLOAD_MASS) + parts(S30_PARTS)
    md, xd, ixd, _ = composite(comps_d)
    cord = yoyo_cord(ixd)
    m, c = separated_motion("upper", skip_rate=True)
    c["motion.initial_rate_inertial_body"] = "yoyo.rate_inertial_body_despun"
    c["yoyo.initial_rate_inertial_body"] = "upper.motion.rate_inertial_body"
    models = env_models()
    models.update({
        "mass": {"kind": "component_mass", "params": {"components": comps_d}},
        "aero": linear_aero(aero_tables([S30_FINS], xd, 1.0, UPPER_CA0), "off"),
        "yoyo": {"kind": "yo_yo_despin", "params": {"yo_yo_mass": 2 * YOYO_MASS, "radius": RADIUS,
                                                    "cord_length": round(cord, 6)}},
        "motion": m,
    })
    out["despun"] = {"separates_from": {"body": "upper", "event": "phase:spin_coast"},
                     "models": models, "connect": c, "phases": [
        {"name": "coast", "until": {"after": "start", "delay": PAYLOAD_SEPARATION_DELAY}}]}

    # Yo-yos: point masses flung off the hub at the release. Each body carries its own
    # yo_yo_despin (the same device parameters and the despun body's roll inertia, reading the
    # upper stack's rates at the release) for the yo-yo's release position and inertial
    # velocity relative to the despun CM (attachment angle 90 / 270 deg: body +z / -z, where the
    # components sit); its own rotation is that of the despun payload (a point mass: its
    # attitude does not matter, and a 12 rad/s spin would only force small steps).
    for k, sign in (("yoyo_1", 1.0), ("yoyo_2", -1.0)):
        m, c = separated_motion("upper", skip_rate=True)
        m["params"]["release_state"] = "inputs"
        c["motion.initial_rate_inertial_body"] = "release.rate_inertial_body_despun"
        c["motion.release_position_body"] = "release.yo_yo_position_body"
        c["motion.release_velocity_body"] = "release.yo_yo_velocity_body"
        c["release.initial_rate_inertial_body"] = "upper.motion.rate_inertial_body"
        models = env_models()
        models.update({
            "mass": {"kind": "component_mass", "params": {"components": [yoyo_component(k, sign)]}},
            "aero": tumbling_drag(math.pi * YOYO_SPHERE_RADIUS**2, YOYO_CD),
            "release": {"kind": "yo_yo_despin", "params": {
                "yo_yo_mass": 2 * YOYO_MASS, "radius": RADIUS, "cord_length": round(cord, 6),
                "roll_inertia": round(ixd, 9), "attachment_angle_deg": 90.0 if sign > 0 else 270.0}},
            "motion": m})
        out[k] = {"separates_from": {"body": "upper", "event": "phase:spin_coast"},
                  "models": models, "connect": c, "phases": [ground_phase("fall", "all")]}

    # Payload: free flight, re-entry, parachute descent
    comps_p = payload_components(PAYLOAD_MASS)
    m, c = separated_motion("despun")
    models = env_models()
    models.update({
        "mass": {"kind": "component_mass", "params": {"components": comps_p}},
        "aero": tumbling_drag(tumbling_area(PAYLOAD_END), PAYLOAD_TUMBLE_CD),
        "drogue": {"kind": "parachute", "params": {
            "drag_area": round(drogue_area(PAYLOAD_MASS), 4),
            "inflation_time": DROGUE_INFLATION_TIME}},
        "chute": {"kind": "parachute", "params": {
            "drag_area": round(chute_area(PAYLOAD_MASS), 4), "inflation_time": CHUTE_INFLATION_TIME,
            "inflation_exponent": CHUTE_INFLATION_EXPONENT}},
        "motion": m})
    free = ENV + ["mass", "aero", "motion"]
    out["payload"] = {"separates_from": {"body": "despun", "event": "phase:coast"},
                      "models": models, "connect": c, "phases": [
        {"name": "climb", "models": free,
         "until": {"variable": "out.altitude_m", "crosses": 100000.0, "direction": "up"}},
        {"name": "to_apogee", "models": free,
         "until": {"variable": "out.velocity_ned_m_s", "index": 2, "crosses": 0.0, "direction": "up"}},
        {"name": "descent", "models": free,
         "until": {"variable": "out.altitude_m", "crosses": 100000.0, "direction": "down"}},
        # Drogue below Mach 0.8 (or at the main's height if the payload is still faster
        # there), released when the main opens at 5 km.
        {"name": "reentry", "models": free,
         "until": {"any": [
             {"variable": "air.mach", "crosses": DROGUE_MACH, "direction": "down"},
             {"variable": "out.altitude_m", "crosses": PARACHUTE_ALTITUDE, "direction": "down"}]}},
        {"name": "drogue", "models": free + ["drogue"],
         "until": {"variable": "out.altitude_m", "crosses": PARACHUTE_ALTITUDE, "direction": "down"}},
        ground_phase("parachute", free + ["chute"]),
    ]}

    # Spent S30 (with its adapter), from the payload separation
    comps_s30 = parts(S30_PARTS)
    m, c = separated_motion("despun")
    models = env_models()
    models.update({
        "mass": {"kind": "component_mass", "params": {"components": comps_s30}},
        "aero": tumbling_drag(tumbling_area(S30_EXIT - PAYLOAD_END), S30_TUMBLE_CD),
        "motion": m})
    out["s30_spent"] = {"separates_from": {"body": "despun", "event": "phase:coast"},
                        "models": models, "connect": c, "phases": [ground_phase("fall", "all")]}
    return out


def linear_aero_spent(tables):
    return linear_aero(tables, "off")


def yoyo_cord(roll_inertia):
    """Cord length for a full despin (tangential release): l = sqrt(I/m + R^2)."""
    return math.sqrt(roll_inertia / (2 * YOYO_MASS) + RADIUS**2) * YOYO_CORD_FRACTION


def drogue_area(mass):
    return 2.0 * mass * G0 / (RHO_MAIN_DEPLOYMENT * DROGUE_DESCENT_SPEED**2)


def chute_area(mass):
    return 2.0 * mass * G0 / (RHO_GROUND * CHUTE_TOUCHDOWN_SPEED**2)


YOYO_CORD_FRACTION = 1.0
S31_SPENT_CA0 = 0.9  # blunt open forward end (the interstage) plus base


def full_flight(payload_mass):
    global PAYLOAD_MASS
    PAYLOAD_MASS = payload_mass
    d = {"name": f"VSB-30 with a {payload_mass:.0f} kg payload from Esrange",
         "description": "Estimated VSB-30 flight (flight-models/vsb30/README.md): every number "
                        "from generate.py, with its source or estimate in the README.",
         "plugins": PLUGINS, "earth": EARTH,
         "integrator": {"method": "dopri5", "rtol": RTOL, "h_max": H_MAX},
         "bodies": bodies(),
         "output": {"interval": 0.5, "variables": OUTPUT_VARIABLES, "column_names": "qualified"}}
    return d


def dispersion_flight():
    """The 400 kg flight with a launch-dispersion campaign (`rts mc`): estimates of the usual
    launcher and fin tolerances of a sounding-rocket range, not sourced. The launcher setting
    is dispersed in the stack (the only body that reads it); a fin-cant error on the S31 fins
    (the stack's aerodynamics only: the upper stage keeps its nominal cant)."""
    d = full_flight(400.0)
    d["name"] = "VSB-30, 400 kg payload, launch dispersions (Monte Carlo)"
    d["output"]["interval"] = 5.0
    d["monte_carlo"] = {
        "dispersions": {
            # launcher elevation and azimuth setting errors, 1 sigma (estimates)
            "elevation": {"target": "bodies.stack.models.rail.params.elevation_deg",
                          "normal": {"sigma": 0.1}},
            "azimuth": {"target": "bodies.stack.models.rail.params.azimuth_deg",
                        "normal": {"sigma": 0.5}},
            # S31 fin-cant error, 1 sigma (estimate: 0.05 deg of a 1 deg cant)
            "s31_fin_cant": {"target": "bodies.stack.models.aero.params.fin_cant_deg",
                             "normal": {"sigma": 0.05}},
        },
        "summary": {
            "apogee": {"body": "payload", "variable": "out.altitude_m", "stat": "max"},
        },
        "ellipses": {"k_sigma": [1, 2, 3], "probability": [0.5, 0.9, 0.99]},
        "kml_origin_deg": [LAUNCH_LAT, LAUNCH_LON],
    }
    return d


def outputs():
    return {
        "vsb30_dispersion.json": json.dumps(dispersion_flight(), indent=1) + "\n",
        "s31.eng": eng_text("S31", S31, (S31_EXIT - S31_INTERSTAGE[1]) * 1000),
        "s30.eng": eng_text("S30", S30, (S30_EXIT - S30_CASE[0]) * 1000),
        "vsb30.json": json.dumps(full_flight(400.0), indent=1) + "\n",
        "vsb30_365kg.json": json.dumps(full_flight(365.0), indent=1) + "\n",
    }


def write_all(check):
    stale = []
    for name, text in outputs().items():
        path = os.path.join(HERE, name)
        if check:
            with open(path) as fh:
                if fh.read() != text:
                    stale.append(name)
        else:
            with open(path, "w") as fh:
                fh.write(text)
    if stale:
        print("out of date (run generate.py):", ", ".join(stale))
        sys.exit(1)


def tune():
    import csv
    import subprocess
    root = os.path.abspath(os.path.join(HERE, "..", ".."))
    rts = os.path.join(root, "target", os.environ.get("PROFILE", "debug"), "rts")
    tmp = "/tmp/vsb30-tune"
    os.makedirs(tmp, exist_ok=True)
    write_eng(os.path.join(tmp, "s31.eng"), "S31", S31, 3700)
    write_eng(os.path.join(tmp, "s30.eng"), "S30", S30, 3400)
    body, xcm, aero = stack_body()
    dump(os.path.join(tmp, "stack.json"), flight("stack", "", body))
    subprocess.run([rts, "run", os.path.join(tmp, "stack.json"), "-o", os.path.join(tmp, "stack")], check=True)
    rows = list(csv.DictReader(open(os.path.join(tmp, "stack", "vehicle.csv"))))
    last = rows[-1]
    get = lambda k: float(last[k])
    keys = list(last.keys())
    def col(prefix):
        return [k for k in keys if k.startswith(prefix)]
    print("stack end t", get(col("sim.time")[0]) if col("sim.time") else None)
    for k in keys:
        if any(s in k for s in ["out.altitude", "out.velocity_ned", "out.euler", "out.rate_inertial", "range.ground_range", "air.mach", "mass.mass"]):
            print("  ", k, last[k])
    init = {"initial_state": "params",
            "geodetic_latitude_deg": get(col("out.latitude_deg")[0]),
            "longitude_deg": get(col("out.longitude_deg")[0]),
            "geodetic_altitude": get(col("out.altitude_m")[0]),
            "velocity_rel_ned": [get(k) for k in col("out.velocity_ned_m_s")],
            "euler321_deg": [get(k) for k in col("out.euler321_deg")],
            "rate_inertial_body_deg_s": [get(k) for k in col("out.rate_inertial_body_deg_s")],
            "_t0": get(keys[0])}
    t0 = init["_t0"]
    body, xcm, aero = upper_single(init)
    f = flight("upper", "", body)
    f["start_time"] = t0
    dump(os.path.join(tmp, "upper.json"), f)


if __name__ == "__main__":
    if "--tune" in sys.argv:
        tune()
    else:
        write_all("--check" in sys.argv)
