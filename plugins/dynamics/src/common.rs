//! Helpers shared by the dynamics kinds: the ports' row-major matrix layout, parameter
//! checks, the geodetic position of a point on the ellipsoid, the host Earth inputs
//! (`time`, `earth_rotation_rate`, `earth_rotation_angle`, `earth_semi_major_axis`,
//! `earth_flattening`), the stage-1
//! inputs `gravitation_ecef` and `mass`, and the dispatch of the two call stages.

use nalgebra::{Matrix3, Vector3};
use rts_environment::geodesy::Ellipsoid;
use rts_plugin_api::finite::positive_finite;
use rts_plugin_api::{Declarer, Input, Io, IoMut, ModelError, Output};

use crate::euler231_eom::dcm_ecef_from_eci;

/// Row-major values of a matrix (the ports' layout; nalgebra stores column-major).
pub(crate) fn row_major(m: &Matrix3<f64>) -> [f64; 9] {
    [
        m[(0, 0)],
        m[(0, 1)],
        m[(0, 2)],
        m[(1, 0)],
        m[(1, 1)],
        m[(1, 2)],
        m[(2, 0)],
        m[(2, 1)],
        m[(2, 2)],
    ]
}

/// A value given as parameter `name` checked to lie in `[lo, hi]` (finite).
pub(crate) fn in_range(
    name: &str,
    value: f64,
    lo: f64,
    hi: f64,
    unit: &str,
) -> Result<f64, ModelError> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(value)
    } else {
        Err(ModelError::parameter(format!(
            "parameter `{name}` must be in [{lo}, {hi}] {unit}, got {value}"
        )))
    }
}

/// Matrix of row-major port values.
pub(crate) fn from_row_major(v: &[f64; 9]) -> Matrix3<f64> {
    Matrix3::from_row_slice(v)
}

/// A 3-vector input (its first three values; zeros past the end of a shorter input, as
/// `Io::vector3`), without `Io::vector3`'s copy through a variable-length `memcpy`.
pub(crate) fn input_vector3(io: &Io<'_>, h: Input) -> Vector3<f64> {
    match *io.input(h) {
        [x, y, z, ..] => Vector3::new(x, y, z),
        _ => Vector3::from(io.vector3(h)),
    }
}

/// A 3x3 matrix input given row-major (its first nine values; zeros past the end of a shorter
/// input, as `Io::matrix3`), without `Io::matrix3`'s copy through a variable-length `memcpy`.
pub(crate) fn input_matrix3(io: &Io<'_>, h: Input) -> Matrix3<f64> {
    match *io.input(h) {
        [a, b, c, d, e, f, g, h, i, ..] => Matrix3::new(a, b, c, d, e, f, g, h, i),
        _ => from_row_major(&io.matrix3(h)),
    }
}

/// Checks that every value of parameter `name` is finite.
pub(crate) fn check_finite(name: &str, values: &[f64]) -> Result<(), ModelError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(ModelError::parameter(format!(
            "parameter `{name}` must be finite, got {values:?}"
        )))
    }
}

/// The 3-2-1 angles of parameter `euler321_deg` ([yaw, pitch, roll], deg) checked (yaw and
/// roll in [-360, 360], pitch in [-90, 90]), in degrees.
pub(crate) fn euler321_deg(angles: [f64; 3]) -> Result<[f64; 3], ModelError> {
    let [yaw, pitch, roll] = angles;
    Ok([
        in_range("euler321_deg[0] (yaw)", yaw, -360.0, 360.0, "deg")?,
        in_range("euler321_deg[1] (pitch)", pitch, -90.0, 90.0, "deg")?,
        in_range("euler321_deg[2] (roll)", roll, -360.0, 360.0, "deg")?,
    ])
}

/// ECEF position (m) of the geodetic latitude, longitude (rad) and height (m) on `ellipsoid`,
/// refusing a height at or below -N (1 - e^2) (parameter `geodetic_altitude`).
pub(crate) fn geodetic_position(
    ellipsoid: &Ellipsoid,
    latitude: f64,
    longitude: f64,
    height: f64,
) -> Result<Vector3<f64>, ModelError> {
    // Below -N (1 - e^2) the inward normal has crossed the equatorial plane: not a geodetic
    // position of this latitude.
    let deepest = -ellipsoid.prime_vertical_radius(latitude) * (1.0 - ellipsoid.e2());
    if height <= deepest {
        return Err(ModelError::parameter(format!(
            "parameter `geodetic_altitude` must be above -N (1 - e^2) = {deepest} m at this \
             latitude, got {height} m"
        )));
    }
    Ok(ellipsoid.geodetic_to_ecef(latitude, longitude, height))
}

/// The ECI position and velocity outputs of a kind whose states are Earth-fixed: diagnostic
/// (no model the derivatives need reads them), so left unwritten at trial calls.
pub(crate) struct EciOutputs {
    position_eci: Output,
    velocity_eci: Output,
}

impl EciOutputs {
    pub(crate) fn declare(d: &mut Declarer) -> Self {
        EciOutputs {
            position_eci: d
                .port(
                    "position_eci",
                    3,
                    "m",
                    "eci",
                    "CM position, ECI (ECEF = R3(theta0 + Omega t) ECI; = ECEF at t = 0 \
                     without a launch epoch), m",
                )
                .diagnostic_output(),
            velocity_eci: d
                .port(
                    "velocity_eci",
                    3,
                    "m/s",
                    "eci",
                    "inertial velocity (d/dt of the ECI position), ECI components, m/s",
                )
                .diagnostic_output(),
        }
    }

    /// Write `C_IE r` and `C_IE (v_rel + Omega x r)` for the ECEF position `r` (m) and the
    /// Earth-relative velocity `v_rel` (m/s, ECEF), at the time, Earth rate and rotation angle
    /// of the host inputs `earth`; nothing at a trial call.
    pub(crate) fn write(
        &self,
        io: &mut Io<'_>,
        earth: &EarthInputs,
        r: &Vector3<f64>,
        v_rel: &Vector3<f64>,
    ) {
        if io.trial() {
            return;
        }
        let omega_earth = io.scalar(earth.rotation_rate);
        let c_ie = dcm_ecef_from_eci(
            io.scalar(earth.time),
            omega_earth,
            io.scalar(earth.rotation_angle),
        )
        .transpose();
        let r_eci = c_ie * r;
        let v_eci = c_ie * (v_rel + Vector3::new(0.0, 0.0, omega_earth).cross(r));
        io.set(self.position_eci, r_eci.as_slice());
        io.set(self.velocity_eci, v_eci.as_slice());
    }
}

/// The host inputs of a dynamics kind: `time`, `earth_rotation_rate`, `earth_rotation_angle`
/// (stage 0) and the ellipsoid `earth_semi_major_axis`, `earth_flattening` (read in
/// `initialise`).
pub(crate) struct EarthInputs {
    pub time: Input,
    pub rotation_rate: Input,
    pub rotation_angle: Input,
    pub semi_major_axis: Input,
    pub flattening: Input,
}

impl EarthInputs {
    pub(crate) fn declare(d: &mut Declarer) -> Self {
        EarthInputs {
            time: d.input("time", "s", "simulation time (sim.time), s"),
            rotation_rate: d.input(
                "earth_rotation_rate",
                "rad/s",
                "Earth rotation rate Omega about ECEF z (sim.earth_rotation_rate), rad/s",
            ),
            rotation_angle: d.input(
                "earth_rotation_angle",
                "rad",
                "Earth rotation angle theta0 at t = 0 (sim.earth_rotation_angle): angle of the \
                 ECEF x axis from the ECI x axis about Z, C_EI(t) = R3(theta0 + Omega t), rad \
                 (0 without a launch epoch)",
            ),
            semi_major_axis: d.input(
                "earth_semi_major_axis",
                "m",
                "Earth equatorial radius a, m; read in initialise (geodetic -> ECEF)",
            ),
            flattening: d.input(
                "earth_flattening",
                "1",
                "Earth flattening f (dimensionless); read in initialise (geodetic -> ECEF)",
            ),
        }
    }

    /// The ellipsoid, the rotation rate (rad/s) and the rotation angle at t = 0 (rad), checked
    /// (in `initialise`; errors name the input).
    pub(crate) fn read(
        &self,
        io: &IoMut<'_>,
        kind: &str,
    ) -> Result<(Ellipsoid, f64, f64), ModelError> {
        let check = |h: Input, name: &str, ok: fn(f64) -> bool, what: &str| {
            let v = io.scalar(h);
            if v.is_finite() && ok(v) {
                Ok(v)
            } else {
                Err(ModelError::parameter(format!(
                    "{kind}: Earth constant `{name}` (input from sim.{name}) must be {what}, \
                     got {v}"
                )))
            }
        };
        let a = check(
            self.semi_major_axis,
            "earth_semi_major_axis",
            |v| v > 0.0,
            "positive (m)",
        )?;
        let f = check(
            self.flattening,
            "earth_flattening",
            |v| (0.0..1.0).contains(&v),
            "in [0, 1)",
        )?;
        let omega = check(
            self.rotation_rate,
            "earth_rotation_rate",
            |_| true,
            "finite (rad/s)",
        )?;
        let theta0 = check(
            self.rotation_angle,
            "earth_rotation_angle",
            |_| true,
            "finite (rad)",
        )?;
        Ok((Ellipsoid { a, f }, omega, theta0))
    }
}

/// Declares the stage-1 input `gravitation_ecef` (attraction only, m/s^2, ECEF).
pub(crate) fn declare_gravitation_ecef(d: &mut Declarer) -> Input {
    d.port(
        "gravitation_ecef",
        3,
        "m/s^2",
        "ecef",
        "gravitational acceleration (attraction only, no centrifugal term), ECEF, m/s^2",
    )
    .stage(1)
    .input()
}

/// Declares the stage-1 input `mass` (kg).
pub(crate) fn declare_mass(d: &mut Declarer) -> Input {
    d.port("mass", 1, "kg", "none", "vehicle mass, kg")
        .stage(1)
        .input()
}

/// The input `mass` (kg), or a domain error of `kind` unless positive and finite.
pub(crate) fn positive_mass(io: &Io<'_>, mass: Input, kind: &str) -> Result<f64, ModelError> {
    let m = io.scalar(mass);
    if positive_finite(m) {
        Ok(m)
    } else {
        Err(ModelError::domain(format!(
            "{kind}: input `mass` must be positive and finite"
        )))
    }
}

/// Runs call stage `io.stage()` of a two-stage kind: `stage_0` or `stage_1`, a model error
/// naming `kind` for any other stage. Allocates nothing (but for the error).
pub(crate) fn two_stages<'a>(
    io: &mut Io<'a>,
    kind: &str,
    stage_0: impl FnOnce(&mut Io<'a>) -> Result<(), ModelError>,
    stage_1: impl FnOnce(&mut Io<'a>) -> Result<(), ModelError>,
) -> Result<(), ModelError> {
    match io.stage() {
        0 => stage_0(io),
        1 => stage_1(io),
        _ => Err(ModelError::model(format!(
            "{kind} has two call stages (0 and 1)"
        ))),
    }
}
