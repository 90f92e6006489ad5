//! Model kind `standard_outputs`: the user-facing quantities of a flight, for the output file.
//!
//! Always (SI, geodetic): `altitude_m`, `latitude_deg`, `longitude_deg`, `velocity_ned_m_s`
//! (velocity relative to the Earth in geodetic NED), `euler321_deg` (yaw, pitch, roll of the
//! body relative to geodetic NED: `C_BN = C_BE C_NEᵀ`, angles by
//! [`rts_dynamics::attitude::euler321_from_dcm`]) and `rate_inertial_body_deg_s`.
//!
//! With `nesc_columns: true`, also one scalar output per column of the NASA NESC 6-DOF
//! check-case CSVs, named exactly like the CSV header and in its US customary units (see
//! [`NESC_COLUMNS`]), so that a run's CSV compares column by column with the reference files.
//! Two NESC names, `latitude_deg` and `longitude_deg`, are also SI names (with the same
//! meaning and unit): in NESC mode they are declared once, as NESC columns. The NESC `mach`
//! column is the aerodynamics model's `mach` output itself (this model reads it, so it cannot
//! also write a port of that name).
//!
//! Conversions (exact definitions): 1 ft = 0.3048 m; 1 lbf = 0.45359237 kg x 9.80665 m/s^2;
//! 1 slug = 1 lbf s^2/ft; 1 kt = 1852/3600 m/s; T[R] = 1.8 T[K].

use nalgebra::{Matrix3, Vector3};
use rts_dynamics::attitude::euler321_from_dcm;
use rts_plugin_api::{
    CreateContext, Declarer, Input, Io, KindInfo, Model, ModelError, Output, ParamDoc,
};
use serde::Deserialize;

/// Metres per foot.
pub const FT: f64 = 0.3048;
/// Newtons per pound-force: 0.45359237 kg x 9.80665 m/s^2 (4.4482216152605 N).
pub const LBF: f64 = 0.453_592_37 * 9.806_65;
/// Kilograms per slug: 1 lbf s^2 / ft (14.593902937 kg).
pub const SLUG: f64 = LBF / FT;
/// kg/m^3 per slug/ft^3 (515.378818).
pub const SLUG_PER_FT3: f64 = SLUG / (FT * FT * FT);
/// Pa per lbf/ft^2 (47.880259).
pub const LBF_PER_FT2: f64 = LBF / (FT * FT);
/// N m per ft lbf (1.3558179).
pub const FT_LBF: f64 = FT * LBF;
/// m/s per knot (international nautical mile per hour).
pub const KNOT: f64 = 1852.0 / 3600.0;
/// Rankine degrees per kelvin.
pub const RANKINE_PER_KELVIN: f64 = 1.8;

/// Number of NESC columns this model writes (every column of the NESC CSVs but `time` and
/// `mach`).
pub const NESC_COLUMN_COUNT: usize = 35;

/// The NESC columns in the order of the SIM 06 files: (port name = CSV header, unit, doc).
pub const NESC_COLUMNS: [(&str, &str, &str); NESC_COLUMN_COUNT] = [
    ("eiPosition_ft_X", "ft", "CM position, ECI X component, ft"),
    ("eiPosition_ft_Y", "ft", "CM position, ECI Y component, ft"),
    ("eiPosition_ft_Z", "ft", "CM position, ECI Z component, ft"),
    ("gePosition_ft_X", "ft", "CM position, ECEF X component, ft"),
    ("gePosition_ft_Y", "ft", "CM position, ECEF Y component, ft"),
    ("gePosition_ft_Z", "ft", "CM position, ECEF Z component, ft"),
    (
        "eiVelocity_ft_s_X",
        "ft/s",
        "inertial velocity, ECI X component, ft/s",
    ),
    (
        "eiVelocity_ft_s_Y",
        "ft/s",
        "inertial velocity, ECI Y component, ft/s",
    ),
    (
        "eiVelocity_ft_s_Z",
        "ft/s",
        "inertial velocity, ECI Z component, ft/s",
    ),
    (
        "feVelocity_ft_s_X",
        "ft/s",
        "velocity relative to the Earth, geodetic north, ft/s",
    ),
    (
        "feVelocity_ft_s_Y",
        "ft/s",
        "velocity relative to the Earth, east, ft/s",
    ),
    (
        "feVelocity_ft_s_Z",
        "ft/s",
        "velocity relative to the Earth, geodetic down, ft/s",
    ),
    (
        "altitudeMsl_ft",
        "ft",
        "geodetic height above the reference ellipsoid, ft",
    ),
    ("longitude_deg", "deg", "longitude, east positive, deg"),
    ("latitude_deg", "deg", "geodetic latitude, deg"),
    (
        "localGravity_ft_s2",
        "ft/s^2",
        "magnitude of the gravitation (no centrifugal term), ft/s^2",
    ),
    (
        "eulerAngle_deg_Yaw",
        "deg",
        "3-2-1 yaw (heading) of the body from geodetic NED, deg",
    ),
    (
        "eulerAngle_deg_Pitch",
        "deg",
        "3-2-1 pitch of the body from geodetic NED, deg",
    ),
    (
        "eulerAngle_deg_Roll",
        "deg",
        "3-2-1 roll (bank) of the body from geodetic NED, deg",
    ),
    (
        "bodyAngularRateWrtEi_deg_s_Roll",
        "deg/s",
        "body rate relative to ECI, body x (p), deg/s",
    ),
    (
        "bodyAngularRateWrtEi_deg_s_Pitch",
        "deg/s",
        "body rate relative to ECI, body y (q), deg/s",
    ),
    (
        "bodyAngularRateWrtEi_deg_s_Yaw",
        "deg/s",
        "body rate relative to ECI, body z (r), deg/s",
    ),
    (
        "altitudeRateWrtMsl_ft_min",
        "ft/min",
        "rate of climb -V_down (geodetic), ft/min",
    ),
    ("speedOfSound_ft_s", "ft/s", "speed of sound, ft/s"),
    ("airDensity_slug_ft3", "slug/ft^3", "air density, slug/ft^3"),
    (
        "ambientPressure_lbf_ft2",
        "lbf/ft^2",
        "static pressure, lbf/ft^2",
    ),
    (
        "ambientTemperature_dgR",
        "R",
        "static temperature, degrees Rankine",
    ),
    (
        "aero_bodyForce_lbf_X",
        "lbf",
        "aerodynamic force, body x, lbf",
    ),
    (
        "aero_bodyForce_lbf_Y",
        "lbf",
        "aerodynamic force, body y, lbf",
    ),
    (
        "aero_bodyForce_lbf_Z",
        "lbf",
        "aerodynamic force, body z, lbf",
    ),
    (
        "aero_bodyMoment_ftlbf_L",
        "ft*lbf",
        "aerodynamic moment about the CM, body x, ft*lbf",
    ),
    (
        "aero_bodyMoment_ftlbf_M",
        "ft*lbf",
        "aerodynamic moment about the CM, body y, ft*lbf",
    ),
    (
        "aero_bodyMoment_ftlbf_N",
        "ft*lbf",
        "aerodynamic moment about the CM, body z, ft*lbf",
    ),
    (
        "dynamicPressure_lbf_ft2",
        "lbf/ft^2",
        "dynamic pressure, lbf/ft^2",
    ),
    ("trueAirspeed_nmi_h", "kt", "true airspeed, knots"),
];

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Params {
    #[serde(default)]
    nesc_columns: bool,
}

/// The inputs of the NESC columns that the SI set does not need.
struct NescInputs {
    temperature: Input,
    pressure: Input,
    density: Input,
    speed_of_sound: Input,
    airspeed: Input,
    dynamic_pressure: Input,
    aero_force_body: Input,
    aero_moment_body: Input,
    columns: Vec<Output>,
}

/// The `standard_outputs` model.
pub struct StandardOutputs {
    position_ecef: Input,
    velocity_rel_ecef: Input,
    dcm_body_from_ecef: Input,
    rate_inertial_body: Input,
    position_eci: Input,
    velocity_eci: Input,
    geodetic_altitude: Input,
    geodetic_latitude: Input,
    longitude: Input,
    dcm_ned_from_ecef: Input,
    gravitation_ecef: Input,
    altitude_m: Output,
    /// SI latitude and longitude (absent in NESC mode, where the NESC columns of the same
    /// names carry them).
    latitude_longitude_deg: Option<(Output, Output)>,
    velocity_ned_m_s: Output,
    euler321_deg: Output,
    rate_inertial_body_deg_s: Output,
    nesc: Option<NescInputs>,
}

fn from_row_major(v: &[f64; 9]) -> Matrix3<f64> {
    Matrix3::from_row_slice(v)
}

impl StandardOutputs {
    /// Constructor of the kind: parse the parameters, declare the ports.
    pub fn create(ctx: &CreateContext<'_>, d: &mut Declarer) -> Result<Box<dyn Model>, ModelError> {
        let p: Params = ctx.params()?;
        let v3 = |d: &mut Declarer, name: &str, unit: &str, frame: &str, doc: &str| {
            d.port(name, 3, unit, frame, doc).input()
        };
        let position_ecef = v3(d, "position_ecef", "m", "ecef", "CM position, ECEF, m");
        let velocity_rel_ecef = v3(
            d,
            "velocity_rel_ecef",
            "m/s",
            "ecef",
            "velocity relative to the Earth, ECEF components, m/s",
        );
        let dcm_body_from_ecef = d
            .port(
                "dcm_body_from_ecef",
                9,
                "1",
                "body<-ecef",
                "direction-cosine matrix C_BE (v_body = C_BE v_ecef), row-major",
            )
            .input();
        let rate_inertial_body = v3(
            d,
            "rate_inertial_body",
            "rad/s",
            "body",
            "body angular velocity relative to ECI, body axes, rad/s",
        );
        let position_eci = v3(d, "position_eci", "m", "eci", "CM position, ECI, m");
        let velocity_eci = v3(
            d,
            "velocity_eci",
            "m/s",
            "eci",
            "inertial velocity, ECI components, m/s",
        );
        let geodetic_altitude = d.input(
            "geodetic_altitude",
            "m",
            "height above the reference ellipsoid, m",
        );
        let geodetic_latitude = d.input("geodetic_latitude", "rad", "geodetic latitude, rad");
        let longitude = d.input("longitude", "rad", "longitude, east positive, rad");
        let dcm_ned_from_ecef = d
            .port(
                "dcm_ned_from_ecef",
                9,
                "1",
                "ned<-ecef",
                "direction-cosine matrix C_NE to geodetic NED (v_ned = C_NE v_ecef), row-major",
            )
            .input();
        let gravitation_ecef = v3(
            d,
            "gravitation_ecef",
            "m/s^2",
            "ecef",
            "gravitational acceleration (no centrifugal term), ECEF, m/s^2",
        );

        let altitude_m = d.output(
            "altitude_m",
            "m",
            "geodetic height above the reference ellipsoid, m",
        );
        let latitude_longitude_deg = if p.nesc_columns {
            None
        } else {
            Some((
                d.output("latitude_deg", "deg", "geodetic latitude, deg"),
                d.output("longitude_deg", "deg", "longitude, east positive, deg"),
            ))
        };
        let velocity_ned_m_s = d
            .port(
                "velocity_ned_m_s",
                3,
                "m/s",
                "ned",
                "velocity relative to the Earth, geodetic NED components (N, E, D), m/s",
            )
            .output();
        let euler321_deg = d
            .port(
                "euler321_deg",
                3,
                "deg",
                "body<-ned",
                "3-2-1 Euler angles (yaw, pitch, roll) of the body from geodetic NED, deg",
            )
            .output();
        let rate_inertial_body_deg_s = d
            .port(
                "rate_inertial_body_deg_s",
                3,
                "deg/s",
                "body",
                "body angular velocity relative to ECI (p, q, r), body axes, deg/s",
            )
            .output();

        let nesc = if p.nesc_columns {
            let temperature = d.input("temperature", "K", "static air temperature, K");
            let pressure = d.input("pressure", "Pa", "static air pressure, Pa");
            let density = d.input("density", "kg/m^3", "air density, kg/m^3");
            let speed_of_sound = d.input("speed_of_sound", "m/s", "speed of sound, m/s");
            let airspeed = d.input("airspeed", "m/s", "true airspeed, m/s");
            // declared per the port contract (so that a flight model in NESC mode always has
            // a model writing the NESC `mach` column, air.mach); not converted
            d.input("mach", "1", "Mach number, dimensionless (not converted)");
            let dynamic_pressure = d.input("dynamic_pressure", "Pa", "dynamic pressure, Pa");
            let aero_force_body = v3(
                d,
                "aero_force_body",
                "N",
                "body",
                "aerodynamic force, body axes, N (connect to aero.force_body)",
            );
            let aero_moment_body = v3(
                d,
                "aero_moment_body",
                "N*m",
                "body",
                "aerodynamic moment about the CM, body axes, N*m (connect to aero.moment_body)",
            );
            let columns = NESC_COLUMNS
                .iter()
                .map(|(name, unit, doc)| d.output(name, unit, doc))
                .collect();
            Some(NescInputs {
                temperature,
                pressure,
                density,
                speed_of_sound,
                airspeed,
                dynamic_pressure,
                aero_force_body,
                aero_moment_body,
                columns,
            })
        } else {
            None
        };

        Ok(Box::new(StandardOutputs {
            position_ecef,
            velocity_rel_ecef,
            dcm_body_from_ecef,
            rate_inertial_body,
            position_eci,
            velocity_eci,
            geodetic_altitude,
            geodetic_latitude,
            longitude,
            dcm_ned_from_ecef,
            gravitation_ecef,
            altitude_m,
            latitude_longitude_deg,
            velocity_ned_m_s,
            euler321_deg,
            rate_inertial_body_deg_s,
            nesc,
        }))
    }
}

impl Model for StandardOutputs {
    fn derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        let c_be = from_row_major(&io.matrix3(self.dcm_body_from_ecef));
        let c_ne = from_row_major(&io.matrix3(self.dcm_ned_from_ecef));
        let v_ned = c_ne * Vector3::from(io.vector3(self.velocity_rel_ecef));
        let (yaw, pitch, roll) = euler321_from_dcm(&(c_be * c_ne.transpose()));
        let euler_deg = [yaw.to_degrees(), pitch.to_degrees(), roll.to_degrees()];
        let rates_deg = Vector3::from(io.vector3(self.rate_inertial_body)).map(f64::to_degrees);
        let altitude = io.scalar(self.geodetic_altitude);
        let latitude_deg = io.scalar(self.geodetic_latitude).to_degrees();
        let longitude_deg = io.scalar(self.longitude).to_degrees();

        io.set_scalar(self.altitude_m, altitude);
        if let Some((lat, lon)) = self.latitude_longitude_deg {
            io.set_scalar(lat, latitude_deg);
            io.set_scalar(lon, longitude_deg);
        }
        io.set(self.velocity_ned_m_s, v_ned.as_slice());
        io.set(self.euler321_deg, &euler_deg);
        io.set(self.rate_inertial_body_deg_s, rates_deg.as_slice());

        let Some(n) = &self.nesc else {
            return Ok(());
        };
        let r_eci = Vector3::from(io.vector3(self.position_eci)) / FT;
        let r_ecef = Vector3::from(io.vector3(self.position_ecef)) / FT;
        let v_eci = Vector3::from(io.vector3(self.velocity_eci)) / FT;
        let v_ned_ft = v_ned / FT;
        let gravity = Vector3::from(io.vector3(self.gravitation_ecef)).norm() / FT;
        let force = Vector3::from(io.vector3(n.aero_force_body)) / LBF;
        let moment = Vector3::from(io.vector3(n.aero_moment_body)) / FT_LBF;
        let values: [f64; NESC_COLUMN_COUNT] = [
            r_eci.x,
            r_eci.y,
            r_eci.z,
            r_ecef.x,
            r_ecef.y,
            r_ecef.z,
            v_eci.x,
            v_eci.y,
            v_eci.z,
            v_ned_ft.x,
            v_ned_ft.y,
            v_ned_ft.z,
            altitude / FT,
            longitude_deg,
            latitude_deg,
            gravity,
            euler_deg[0],
            euler_deg[1],
            euler_deg[2],
            rates_deg.x,
            rates_deg.y,
            rates_deg.z,
            -v_ned_ft.z * 60.0,
            io.scalar(n.speed_of_sound) / FT,
            io.scalar(n.density) / SLUG_PER_FT3,
            io.scalar(n.pressure) / LBF_PER_FT2,
            io.scalar(n.temperature) * RANKINE_PER_KELVIN,
            force.x,
            force.y,
            force.z,
            moment.x,
            moment.y,
            moment.z,
            io.scalar(n.dynamic_pressure) / LBF_PER_FT2,
            io.scalar(n.airspeed) / KNOT,
        ];
        for (h, v) in n.columns.iter().zip(values) {
            io.set_scalar(*h, v);
        }
        Ok(())
    }
}

/// Parameter documentation of `standard_outputs`.
const PARAMS: &[ParamDoc] = &[ParamDoc {
    name: "nesc_columns",
    unit: "1",
    doc: "also write the NESC check-case columns under their CSV names in US customary units \
          (reads the atmosphere, mach, dynamic_pressure, airspeed and aero_force_body / \
          aero_moment_body, which the flight model connects to aero.force_body / \
          aero.moment_body); default false",
}];

/// The `standard_outputs` kind.
pub const KIND: KindInfo = KindInfo {
    name: "standard_outputs",
    doc: "User-facing outputs: geodetic altitude, latitude and longitude (deg), velocity \
          relative to the Earth in geodetic NED, 3-2-1 Euler angles (yaw, pitch, roll, deg) of \
          the body relative to geodetic NED, inertial body rates (deg/s); with nesc_columns, \
          also every column of the NASA NESC 6-DOF check-case CSVs (except time and mach) \
          under its CSV name, in US customary units.",
    params: PARAMS,
    example_params: r#"{"nesc_columns": false}"#,
    create: StandardOutputs::create,
};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::LIBRARY;
    use rts_dynamics::attitude::dcm_321;
    use rts_environment::geodesy::{self, Ellipsoid};
    use rts_environment::{gravity, us76};
    use rts_plugin_api::decl::{PortRole, INPUT_ROLES, OUTPUT_ROLES, STATE_ROLES};
    use rts_plugin_api::instance::{Instance, StaticInstance};
    use rts_plugin_api::{Buffers, ErrorKind, Library};
    use serde_json::json;
    use std::collections::HashMap;
    use std::path::{Path, PathBuf};

    const OMEGA: f64 = 7.292_115e-5;
    /// GM and J2 of the core NESC sims (NESC README).
    const GM: f64 = 3.986_004_418e14;
    const J2: f64 = 1.082_629_821e-3;

    /// A statically linked instance with its buffers addressed by port name.
    struct Harness {
        inst: StaticInstance,
        inputs: Vec<f64>,
        states: Vec<f64>,
        outputs: Vec<f64>,
        derivatives: Vec<f64>,
        offsets: HashMap<(u8, String), (usize, usize)>,
    }

    const IN: u8 = 0;
    const STATE: u8 = 1;
    const OUT: u8 = 2;

    fn create(
        library: &Library,
        kind: &str,
        params: serde_json::Value,
    ) -> Result<Harness, ModelError> {
        let inst = rts_plugin_api::testing::create(library, kind, params.clone())?;
        let decl = inst.declaration().clone();
        let mut offsets = HashMap::new();
        for (roles, key) in [
            (&INPUT_ROLES[..], IN),
            (&STATE_ROLES[..], STATE),
            (&OUTPUT_ROLES[..], OUT),
        ] {
            let mut at = 0;
            for p in decl.ports.iter().filter(|p| roles.contains(&p.role)) {
                offsets.insert((key, p.name.clone()), (at, p.size as usize));
                at += p.size as usize;
            }
        }
        Ok(Harness {
            inputs: vec![0.0; decl.len_of(&INPUT_ROLES)],
            states: decl
                .ports
                .iter()
                .filter(|p| p.role == PortRole::State)
                .flat_map(|p| p.initial.clone())
                .collect(),
            outputs: vec![f64::NAN; decl.len_of(&OUTPUT_ROLES)],
            derivatives: vec![0.0; decl.len_of(&STATE_ROLES)],
            inst,
            offsets,
        })
    }

    fn outputs(nesc: bool) -> Harness {
        create(
            &LIBRARY,
            "standard_outputs",
            json!({ "nesc_columns": nesc }),
        )
        .unwrap()
    }

    impl Harness {
        fn range(&self, key: u8, name: &str) -> std::ops::Range<usize> {
            let (at, size) = self.offsets[&(key, name.to_string())];
            at..at + size
        }
        fn has(&self, key: u8, name: &str) -> bool {
            self.offsets.contains_key(&(key, name.to_string()))
        }
        fn set(&mut self, name: &str, v: &[f64]) {
            let r = self.range(IN, name);
            self.inputs[r].copy_from_slice(v);
        }
        fn out(&self, name: &str) -> &[f64] {
            &self.outputs[self.range(OUT, name)]
        }
        fn value(&self, key: u8, name: &str) -> &[f64] {
            match key {
                STATE => &self.states[self.range(STATE, name)],
                _ => self.out(name),
            }
        }
        fn initialise(&mut self) -> Result<(), ModelError> {
            self.inst.initialise(Buffers {
                time: 0.0,
                stage: 0,
                inputs: &self.inputs,
                states: &mut self.states,
                outputs: &mut self.outputs,
                derivatives: &mut [],
            })
        }
        fn call(&mut self, stage: u32) -> Result<(), ModelError> {
            self.inst.derivatives(Buffers {
                time: 0.0,
                stage,
                inputs: &self.inputs,
                states: &mut self.states,
                outputs: &mut self.outputs,
                derivatives: &mut self.derivatives,
            })
        }
    }

    /// A flight condition in the user's terms (geodetic, NED, 3-2-1), at t = 0.
    struct Condition {
        lat_deg: f64,
        lon_deg: f64,
        height: f64,
        v_ned: Vector3<f64>,
        ypr_deg: [f64; 3],
        /// Body rates relative to the Earth, rad/s.
        rates_rel_earth: Vector3<f64>,
    }

    /// Feed the inputs of the SI set (what the dynamics and Earth models would write).
    fn feed(h: &mut Harness, c: &Condition) {
        let (lat, lon) = (c.lat_deg.to_radians(), c.lon_deg.to_radians());
        let r = Ellipsoid::WGS84.geodetic_to_ecef(lat, lon, c.height);
        let c_ne = geodesy::dcm_ned_from_ecef(lat, lon);
        let [y, p, rl] = c.ypr_deg.map(f64::to_radians);
        let c_be = dcm_321(y, p, rl) * c_ne;
        let v_rel = c_ne.transpose() * c.v_ned;
        let earth_rate = Vector3::new(0.0, 0.0, OMEGA);
        let row_major = |m: Matrix3<f64>| {
            let t = m.transpose();
            t.as_slice().to_vec()
        };
        h.set("position_ecef", r.as_slice());
        h.set("velocity_rel_ecef", v_rel.as_slice());
        h.set("dcm_body_from_ecef", &row_major(c_be));
        h.set(
            "rate_inertial_body",
            (c.rates_rel_earth + c_be * earth_rate).as_slice(),
        );
        h.set("position_eci", r.as_slice());
        h.set("velocity_eci", (v_rel + earth_rate.cross(&r)).as_slice());
        h.set("geodetic_altitude", &[c.height]);
        h.set("geodetic_latitude", &[lat]);
        h.set("longitude", &[lon]);
        h.set("dcm_ned_from_ecef", &row_major(c_ne));
        h.set(
            "gravitation_ecef",
            gravity::j2_ecef(GM, 6_378_137.0, J2, &r).as_slice(),
        );
    }

    /// The shared data directory: `RTS_SHARED_DIR`, or `../../../shared` from this crate.
    fn shared_dir() -> PathBuf {
        let dir = std::env::var_os("RTS_SHARED_DIR")
            .map(PathBuf::from)
            .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared"));
        assert!(
            dir.is_dir(),
            "shared data directory {} not found (set RTS_SHARED_DIR)",
            dir.display()
        );
        dir
    }

    /// Header and first data row of a NESC CSV (first occurrence of a repeated name).
    fn first_row(case_dir: &str, file: &str) -> (Vec<String>, HashMap<String, f64>) {
        let path = shared_dir()
            .join("reference/nesc")
            .join(case_dir)
            .join(file);
        let text = std::fs::read_to_string(&path)
            .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
        let mut lines = text.lines();
        let mut next = || {
            lines
                .next()
                .unwrap_or_else(|| panic!("{} has no data row", path.display()))
                .split(',')
                .map(|s| s.trim().to_string())
                .collect::<Vec<String>>()
        };
        let header = next();
        let values = next();
        let mut row = HashMap::new();
        for (name, v) in header.iter().zip(&values) {
            let v: f64 = v
                .parse()
                .unwrap_or_else(|e| panic!("{}: column {name}: {e}", path.display()));
            row.entry(name.clone()).or_insert(v);
        }
        (header, row)
    }

    /// Compare NESC columns: |ours - ref| <= rel |ref| + abs; returns the worst relative
    /// excess (error / allowed).
    fn compare(h: &Harness, row: &HashMap<String, f64>, names: &[&str], rel: f64, abs: f64) -> f64 {
        let mut worst = 0.0_f64;
        for name in names {
            let reference = row[*name];
            let ours = h.out(name)[0];
            let err = (ours - reference).abs();
            let allowed = rel * reference.abs() + abs;
            eprintln!("  {name}: ours {ours} ref {reference} err {err:e}");
            assert!(
                err <= allowed,
                "{name}: ours {ours}, reference {reference}, error {err:e}"
            );
            worst = worst.max(err / allowed);
        }
        worst
    }

    const KINEMATIC_COLUMNS: [&str; 22] = [
        "eiPosition_ft_X",
        "eiPosition_ft_Y",
        "eiPosition_ft_Z",
        "gePosition_ft_X",
        "gePosition_ft_Y",
        "gePosition_ft_Z",
        "eiVelocity_ft_s_X",
        "eiVelocity_ft_s_Y",
        "eiVelocity_ft_s_Z",
        "feVelocity_ft_s_X",
        "feVelocity_ft_s_Y",
        "feVelocity_ft_s_Z",
        "altitudeMsl_ft",
        "longitude_deg",
        "latitude_deg",
        "localGravity_ft_s2",
        "eulerAngle_deg_Yaw",
        "eulerAngle_deg_Pitch",
        "eulerAngle_deg_Roll",
        "bodyAngularRateWrtEi_deg_s_Roll",
        "bodyAngularRateWrtEi_deg_s_Pitch",
        "bodyAngularRateWrtEi_deg_s_Yaw",
    ];

    const CASE_1: Condition = Condition {
        lat_deg: 0.0,
        lon_deg: 0.0,
        height: 30_000.0 * FT,
        v_ned: Vector3::new(0.0, 0.0, 0.0),
        ypr_deg: [0.0; 3],
        rates_rel_earth: Vector3::new(-OMEGA, 0.0, 0.0),
    };

    #[test]
    fn declares_the_contract_ports() {
        use PortRole::*;
        let common_inputs: [(&str, u32, &str, &str); 11] = [
            ("position_ecef", 3, "m", "ecef"),
            ("velocity_rel_ecef", 3, "m/s", "ecef"),
            ("dcm_body_from_ecef", 9, "1", "body<-ecef"),
            ("rate_inertial_body", 3, "rad/s", "body"),
            ("position_eci", 3, "m", "eci"),
            ("velocity_eci", 3, "m/s", "eci"),
            ("geodetic_altitude", 1, "m", "none"),
            ("geodetic_latitude", 1, "rad", "none"),
            ("longitude", 1, "rad", "none"),
            ("dcm_ned_from_ecef", 9, "1", "ned<-ecef"),
            ("gravitation_ecef", 3, "m/s^2", "ecef"),
        ];
        let nesc_inputs: [(&str, u32, &str, &str); 9] = [
            ("temperature", 1, "K", "none"),
            ("pressure", 1, "Pa", "none"),
            ("density", 1, "kg/m^3", "none"),
            ("speed_of_sound", 1, "m/s", "none"),
            ("airspeed", 1, "m/s", "none"),
            ("mach", 1, "1", "none"),
            ("dynamic_pressure", 1, "Pa", "none"),
            ("aero_force_body", 3, "N", "body"),
            ("aero_moment_body", 3, "N*m", "body"),
        ];
        let si_outputs: [(&str, u32, &str, &str); 6] = [
            ("altitude_m", 1, "m", "none"),
            ("latitude_deg", 1, "deg", "none"),
            ("longitude_deg", 1, "deg", "none"),
            ("velocity_ned_m_s", 3, "m/s", "ned"),
            ("euler321_deg", 3, "deg", "body<-ned"),
            ("rate_inertial_body_deg_s", 3, "deg/s", "body"),
        ];
        let ports = |h: &Harness, role: PortRole| -> Vec<(String, u32, String, String)> {
            h.inst
                .declaration()
                .ports
                .iter()
                .filter(|p| p.role == role)
                .inspect(|p| assert!(!p.doc.is_empty() && p.stage == 0))
                .map(|p| (p.name.clone(), p.size, p.unit.clone(), p.frame.clone()))
                .collect()
        };
        let own = |v: &[(&str, u32, &str, &str)]| -> Vec<(String, u32, String, String)> {
            v.iter()
                .map(|(n, s, u, f)| (n.to_string(), *s, u.to_string(), f.to_string()))
                .collect()
        };

        let si = outputs(false);
        assert_eq!(ports(&si, Input), own(&common_inputs));
        assert_eq!(ports(&si, Output), own(&si_outputs));
        assert_eq!(si.inst.declaration().stages(), 1);

        let nesc = outputs(true);
        let mut inputs = own(&common_inputs);
        inputs.extend(own(&nesc_inputs));
        assert_eq!(ports(&nesc, Input), inputs);
        let names: Vec<String> = ports(&nesc, Output).into_iter().map(|p| p.0).collect();
        // SI set without latitude_deg / longitude_deg, then the NESC columns
        let mut expected: Vec<String> = si_outputs
            .iter()
            .map(|p| p.0.to_string())
            .filter(|n| n != "latitude_deg" && n != "longitude_deg")
            .collect();
        expected.extend(NESC_COLUMNS.iter().map(|c| c.0.to_string()));
        assert_eq!(names, expected);
        for (name, unit, _) in NESC_COLUMNS {
            let p = nesc
                .inst
                .declaration()
                .ports
                .iter()
                .find(|p| p.name == name)
                .unwrap();
            assert_eq!(
                (p.size, p.frame.as_str(), p.unit.as_str()),
                (1, "none", unit)
            );
        }

        // the NESC names are exactly the columns of SIM 05 and 06 but `time` and `mach`
        for (dir, file) in [
            ("Atmos_01_DroppedSphere", "Atmos_01_sim_06.csv"),
            ("Atmos_09_EastwardCannonball", "Atmos_09_sim_05.csv"),
        ] {
            let (header, _) = first_row(dir, file);
            let mut csv: Vec<&str> = header
                .iter()
                .map(String::as_str)
                .filter(|n| *n != "time" && *n != "mach")
                .collect();
            csv.sort_unstable();
            csv.dedup();
            let mut ours: Vec<&str> = NESC_COLUMNS.iter().map(|c| c.0).collect();
            ours.sort_unstable();
            assert_eq!(ours, csv, "{file}");
        }
        let example: serde_json::Value = serde_json::from_str(KIND.example_params).unwrap();
        assert!(create(&LIBRARY, "standard_outputs", example).is_ok());
        assert!(create(&LIBRARY, "standard_outputs", json!({})).is_ok());
        assert_eq!(LIBRARY.name, "auxiliary");
    }

    #[test]
    fn parameter_errors_name_the_parameter() {
        for (params, word) in [
            (json!({"nesc_column": true}), "nesc_column"),
            (json!({"nesc_columns": "yes"}), "nesc_columns"),
            (json!(3), "JSON object"),
        ] {
            match create(&LIBRARY, "standard_outputs", params) {
                Ok(_) => panic!("expected an error for {word}"),
                Err(e) => {
                    assert_eq!(e.kind, ErrorKind::Parameter);
                    assert!(e.message.contains(word), "{e}");
                }
            }
        }
    }

    /// NESC case 1 at t = 0: the kinematic columns against SIM 04's first row (SIM 06 for
    /// gePosition, which SIM 04 does not write).
    #[test]
    fn case_1_first_row_matches_nesc_sim_04() {
        let mut h = outputs(true);
        feed(&mut h, &CASE_1);
        h.call(0).unwrap();
        let (_, sim04) = first_row("Atmos_01_DroppedSphere", "Atmos_01_sim_04.csv");
        let (_, sim06) = first_row("Atmos_01_DroppedSphere", "Atmos_01_sim_06.csv");
        let (ge, rest): (Vec<&str>, Vec<&str>) = KINEMATIC_COLUMNS
            .iter()
            .partition(|c| c.starts_with("gePosition"));
        // SIM 04 prints 12 significant digits (2.4e-12 relative on eiPosition_X); 1e-9
        // relative as the brief asks, 1e-9 (ft, ft/s, deg, deg/s) where the value is zero
        let worst =
            compare(&h, &sim04, &rest, 1e-9, 1e-9).max(compare(&h, &sim06, &ge, 1e-9, 1e-9));
        eprintln!("case 1 row 0: worst error / allowed = {worst:e}");
        // the SI set of the same state
        assert_eq!(h.out("altitude_m"), &[30_000.0 * FT]);
        assert_eq!(h.out("velocity_ned_m_s"), &[0.0; 3]);
        assert_eq!(h.out("euler321_deg"), &[0.0; 3]);
        assert!(h
            .out("rate_inertial_body_deg_s")
            .iter()
            .all(|w| w.abs() < 1e-18));
        assert_eq!(h.out("latitude_deg"), &[0.0]);
    }

    /// NESC case 9 (eastward cannonball, yaw 90 deg, climbing at 45 deg, sea level) at t = 0:
    /// all 35 columns against SIM 05's first row, with the US76 atmosphere and the sphere's
    /// drag (CD 0.1, S 0.1963495 ft^2) as the environment and aerodynamics models would write
    /// them.
    #[test]
    fn case_9_first_row_matches_nesc_sim_05() {
        let mut h = outputs(true);
        let c = Condition {
            lat_deg: 0.0,
            lon_deg: 0.0,
            height: 0.0,
            v_ned: Vector3::new(0.0, 1000.0, -1000.0) * FT,
            ypr_deg: [90.0, 0.0, 0.0],
            rates_rel_earth: Vector3::zeros(),
        };
        feed(&mut h, &c);
        let atm = us76::us76(0.0).unwrap();
        let airspeed = c.v_ned.norm();
        let qbar = 0.5 * atm.density_kg_m3 * airspeed * airspeed;
        let c_be = Matrix3::from_row_slice(&h.inputs[h.range(IN, "dcm_body_from_ecef")]);
        let v_body = c_be * Vector3::from_column_slice(&h.inputs[h.range(IN, "velocity_rel_ecef")]);
        let drag = -qbar * 0.196_349_5 * FT * FT * 0.1 * v_body / airspeed;
        h.set("temperature", &[atm.temperature_k]);
        h.set("pressure", &[atm.pressure_pa]);
        h.set("density", &[atm.density_kg_m3]);
        h.set("speed_of_sound", &[atm.speed_of_sound_m_s]);
        h.set("airspeed", &[airspeed]);
        h.set("mach", &[airspeed / atm.speed_of_sound_m_s]);
        h.set("dynamic_pressure", &[qbar]);
        h.set("aero_force_body", drag.as_slice());
        h.set("aero_moment_body", &[0.0; 3]);
        h.call(0).unwrap();
        let (_, sim05) = first_row("Atmos_09_EastwardCannonball", "Atmos_09_sim_05.csv");
        // kinematics: SIM 05 prints 16 digits; 1e-9 relative, 1e-9 absolute at zeros
        // (its feVelocity_X is cos(90 deg) noise, 6e-14 ft/s)
        let worst = compare(&h, &sim05, &KINEMATIC_COLUMNS, 1e-9, 1e-9);
        assert_eq!(h.out("altitudeRateWrtMsl_ft_min"), &[60_000.0]);
        // atmosphere and aero: the sims' sea-level constants are rounded (0.0023769 slug/ft^3
        // against US76's 1.225 kg/m^3 = 0.00237689: 3.3e-6; 2116.22 against 2116.2166
        // lbf/ft^2: 1.6e-6), and SIM 05 stores qbar and TAS as float32 (6e-8): 1e-5 relative
        let air = [
            "speedOfSound_ft_s",
            "airDensity_slug_ft3",
            "ambientPressure_lbf_ft2",
            "ambientTemperature_dgR",
            "aero_bodyForce_lbf_X",
            "aero_bodyForce_lbf_Y",
            "aero_bodyForce_lbf_Z",
            "aero_bodyMoment_ftlbf_L",
            "aero_bodyMoment_ftlbf_M",
            "aero_bodyMoment_ftlbf_N",
            "dynamicPressure_lbf_ft2",
            "trueAirspeed_nmi_h",
        ];
        let worst_air = compare(&h, &sim05, &air, 1e-5, 1e-12);
        eprintln!("case 9 row 0: worst error / allowed: kinematics {worst:e}, air {worst_air:e}");
        // the conversion factors themselves, against the NESC README's rounded ones
        assert!((SLUG_PER_FT3 - 515.378_818_4).abs() < 1e-7);
        assert!((LBF_PER_FT2 - 47.880_258_98).abs() < 1e-8);
        assert!((KNOT / FT - 1.687_809_857_1).abs() < 1e-10);
        assert!((SLUG - 14.593_902_9).abs() < 1e-7);
    }

    /// A general state: the SI outputs reproduce the condition they were built from.
    #[test]
    fn si_outputs_at_a_general_state() {
        let mut h = outputs(false);
        let c = Condition {
            lat_deg: -35.0,
            lon_deg: 140.0,
            height: 12_345.0,
            v_ned: Vector3::new(120.0, -80.0, -300.0),
            ypr_deg: [-150.0, 25.0, 70.0],
            rates_rel_earth: Vector3::new(0.1, -0.2, 0.3),
        };
        feed(&mut h, &c);
        h.call(0).unwrap();
        let v_err = (Vector3::from_column_slice(h.out("velocity_ned_m_s")) - c.v_ned).norm();
        let a_err =
            (Vector3::from_column_slice(h.out("euler321_deg")) - Vector3::from(c.ypr_deg)).amax();
        eprintln!("general state: NED velocity {v_err:e} m/s, Euler {a_err:e} deg");
        // products of orthonormal matrices: a few ulps of 350 m/s and of the angles in deg
        assert!(v_err < 1e-12 && a_err < 1e-12);
        assert_eq!(h.out("altitude_m"), &[12_345.0]);
        assert!((h.out("latitude_deg")[0] + 35.0).abs() < 1e-13);
        assert!((h.out("longitude_deg")[0] - 140.0).abs() < 1e-13);
        let w = &h.inputs[h.range(IN, "rate_inertial_body")];
        for (a, b) in h.out("rate_inertial_body_deg_s").iter().zip(w) {
            assert_eq!(*a, b.to_degrees());
        }
        // NESC mode: rate of climb in ft/min and the same angles
        let mut n = outputs(true);
        feed(&mut n, &c);
        n.call(0).unwrap();
        let climb = n.out("altitudeRateWrtMsl_ft_min")[0];
        assert!((climb - 300.0 / FT * 60.0).abs() < 1e-9, "{climb}");
        assert_eq!(n.out("eulerAngle_deg_Roll")[0], h.out("euler321_deg")[2]);
        assert_eq!(n.out("latitude_deg"), h.out("latitude_deg"));
    }

    /// The dynamics model's ports feed this model by name (same size, unit and frame), and
    /// its NESC case 1 initial state gives SIM 04's first row.
    #[test]
    fn fed_by_the_dynamics_model() {
        let mut motion = create(
            &rts_dynamics::LIBRARY,
            "six_dof_euler231",
            json!({
                "geodetic_latitude_deg": 0.0,
                "longitude_deg": 0.0,
                "geodetic_altitude": 9144.0,
                "velocity_rel_ned": [0.0, 0.0, 0.0],
                "euler321_deg": [0.0, 0.0, 0.0],
                "rate_inertial_body_deg_s": [0.0, 0.0, 0.0]
            }),
        )
        .unwrap();
        motion.set("earth_semi_major_axis", &[6_378_137.0]);
        motion.set("earth_flattening", &[1.0 / 298.257_223_563]);
        motion.set("earth_rotation_rate", &[OMEGA]);
        motion.initialise().unwrap();
        motion.call(0).unwrap();

        let mut h = outputs(true);
        feed(&mut h, &CASE_1); // the Earth model's part; the dynamics' part is replaced below
        let decl = motion.inst.declaration().clone();
        let mut from_motion = Vec::new();
        for ip in h.inst.declaration().ports.clone() {
            let Some(src) = decl.ports.iter().find(|p| {
                p.name == ip.name && matches!(p.role, PortRole::Output | PortRole::State)
            }) else {
                continue;
            };
            assert_eq!(
                (src.size, &src.unit, &src.frame),
                (ip.size, &ip.unit, &ip.frame),
                "{}",
                ip.name
            );
            let key = if src.role == PortRole::State {
                STATE
            } else {
                OUT
            };
            let v = motion.value(key, &ip.name).to_vec();
            h.set(&ip.name, &v);
            from_motion.push(ip.name.clone());
        }
        assert_eq!(
            from_motion,
            [
                "position_ecef",
                "velocity_rel_ecef",
                "dcm_body_from_ecef",
                "rate_inertial_body",
                "position_eci",
                "velocity_eci"
            ]
        );
        assert!(!h.has(IN, "geocentric_latitude"));
        h.call(0).unwrap();
        let (_, sim04) = first_row("Atmos_01_DroppedSphere", "Atmos_01_sim_04.csv");
        let cols: Vec<&str> = KINEMATIC_COLUMNS
            .iter()
            .copied()
            .filter(|c| !c.starts_with("gePosition"))
            .collect();
        // as case_1_first_row_matches_nesc_sim_04
        compare(&h, &sim04, &cols, 1e-9, 1e-9);
    }
}
