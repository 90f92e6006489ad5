//! Air data (kind `air_data`): the vehicle's motion relative to the air, from its
//! Earth-relative velocity and the wind.
//!
//! With `v` the velocity of the centre of mass relative to the Earth in body axes, `w` the wind
//! (the air's velocity relative to the Earth) in geodetic NED, `C_BE` and `C_NE` the rotations
//! from ECEF to body and to NED axes:
//!
//! * air-relative velocity `v_a = v - C_BE C_NE^T w = (u, v, w)` in body axes;
//! * airspeed `V = |v_a|`, Mach `V / a`, dynamic pressure `qbar = rho V^2 / 2`;
//! * angle of attack `alpha = atan2(w, u)` (in the body x-z plane; 0 when u = w = 0),
//!   sideslip `beta = asin(v / V)` and total angle of attack `alpha_T = acos(u / V)` (the
//!   angle between body x and the air-relative velocity), both 0 at `V = 0`. So
//!   `cos alpha_T = cos alpha cos beta`.
//!
//! All three wind components are rotated (the wind models write a zero down component). The
//! body rates relative to the air are the rates relative to the Earth (`rate_rel_earth_body`
//! of the dynamics), since the air turns with the Earth; they need no model here.

use rts_plugin_api::finite::{non_negative_finite, positive_finite};
use rts_plugin_api::params::Params;
use rts_plugin_api::{CreateContext, Declarer, Input, Io, KindInfo, Model, ModelError, Output};

use crate::input_array;

/// The kind `air_data`.
pub const AIR_DATA: KindInfo = KindInfo {
    name: "air_data",
    doc: "Air data from the Earth-relative velocity and the wind: air-relative velocity in \
          body axes v_rel_body - C_BE C_NE^T wind_ned, airspeed V, Mach V/a, dynamic pressure \
          rho V^2/2, angle of attack atan2(w, u), sideslip asin(v/V) and total angle of attack \
          acos(u/V) (angles 0 at V = 0). Density or speed of sound out of range, or a \
          non-finite velocity, is a domain error. No parameters.",
    params: &[],
    example_params: "{}",
    create: AirData::create,
};

/// An instance of kind `air_data`.
pub struct AirData {
    velocity: Input,
    wind: Input,
    dcm_body: Input,
    dcm_ned: Input,
    density: Input,
    speed_of_sound: Input,
    velocity_air: Output,
    airspeed: Output,
    mach: Output,
    dynamic_pressure: Output,
    alpha: Output,
    beta: Output,
    alpha_total: Output,
}

impl AirData {
    fn create(ctx: &CreateContext<'_>, d: &mut Declarer) -> Result<Box<dyn Model>, ModelError> {
        Params::new(ctx.params, "air_data", &[])?;
        let velocity = d
            .port(
                "velocity_rel_body",
                3,
                "m/s",
                "body",
                "velocity of the centre of mass relative to the Earth, body axes, m/s",
            )
            .input();
        let wind = d
            .port(
                "wind_ned",
                3,
                "m/s",
                "ned",
                "wind: velocity of the air relative to the Earth, geodetic NED axes, m/s",
            )
            .input();
        let dcm_body = d
            .port(
                "dcm_body_from_ecef",
                9,
                "1",
                "body<-ecef",
                "rotation from ECEF to body axes, row-major, v_body = C v_ecef",
            )
            .input();
        let dcm_ned = d
            .port(
                "dcm_ned_from_ecef",
                9,
                "1",
                "ned<-ecef",
                "rotation from ECEF to geodetic NED axes, row-major, v_ned = C v_ecef",
            )
            .input();
        let density = d.input("density", "kg/m^3", "air density, kg/m^3");
        let speed_of_sound = d.input("speed_of_sound", "m/s", "speed of sound, m/s");
        let velocity_air = d
            .port(
                "velocity_air_body",
                3,
                "m/s",
                "body",
                "velocity of the centre of mass relative to the air (u, v, w), body axes, m/s",
            )
            .output();
        let airspeed = d.output(
            "airspeed",
            "m/s",
            "true airspeed V = |velocity_air_body|, m/s",
        );
        let mach = d.output("mach", "1", "Mach number V/a, dimensionless");
        let dynamic_pressure = d.output(
            "dynamic_pressure",
            "Pa",
            "dynamic pressure rho V^2 / 2 on the airspeed, Pa",
        );
        // The angles are diagnostic: skipped at trial calls when the derivatives' models read
        // only the air-relative velocity, Mach number and dynamic pressure.
        let alpha = d
            .port(
                "angle_of_attack",
                1,
                "rad",
                "none",
                "angle of attack atan2(w, u) of the air-relative velocity in body axes, in \
                 [-pi, pi] (0 when u = w = 0), rad",
            )
            .diagnostic_output();
        let beta = d
            .port(
                "sideslip",
                1,
                "rad",
                "none",
                "sideslip angle asin(v/V) of the air-relative velocity in body axes, in \
                 [-pi/2, pi/2] (0 at V = 0), rad",
            )
            .diagnostic_output();
        let alpha_total = d
            .port(
                "total_angle_of_attack",
                1,
                "rad",
                "none",
                "total angle of attack acos(u/V) between body x and the air-relative velocity, \
                 in [0, pi] (0 at V = 0), rad",
            )
            .diagnostic_output();
        Ok(Box::new(AirData {
            velocity,
            wind,
            dcm_body,
            dcm_ned,
            density,
            speed_of_sound,
            velocity_air,
            airspeed,
            mach,
            dynamic_pressure,
            alpha,
            beta,
            alpha_total,
        }))
    }
}

/// `C^T x` for a row-major 3x3 `C`.
#[inline(always)]
fn transpose_times(c: &[f64; 9], x: &[f64; 3]) -> [f64; 3] {
    [
        c[0] * x[0] + c[3] * x[1] + c[6] * x[2],
        c[1] * x[0] + c[4] * x[1] + c[7] * x[2],
        c[2] * x[0] + c[5] * x[1] + c[8] * x[2],
    ]
}

/// `C x` for a row-major 3x3 `C`.
#[inline(always)]
fn times(c: &[f64; 9], x: &[f64; 3]) -> [f64; 3] {
    [
        c[0] * x[0] + c[1] * x[1] + c[2] * x[2],
        c[3] * x[0] + c[4] * x[1] + c[5] * x[2],
        c[6] * x[0] + c[7] * x[1] + c[8] * x[2],
    ]
}

impl Model for AirData {
    fn derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        let v = input_array::<3>(io.input(self.velocity))?;
        let wind_ned = input_array::<3>(io.input(self.wind))?;
        let c_be = input_array::<9>(io.input(self.dcm_body))?;
        let c_ne = input_array::<9>(io.input(self.dcm_ned))?;
        let rho = io.scalar(self.density);
        let a = io.scalar(self.speed_of_sound);
        if !(non_negative_finite(rho)) {
            return Err(ModelError::domain(
                "density is negative or not finite: no air data",
            ));
        }
        if !(positive_finite(a)) {
            return Err(ModelError::domain(
                "speed_of_sound is not positive and finite: no Mach number",
            ));
        }
        let wind_body = times(c_be, &transpose_times(c_ne, wind_ned));
        let [u, vy, w] = [
            v[0] - wind_body[0],
            v[1] - wind_body[1],
            v[2] - wind_body[2],
        ];
        // The expression constant_coefficients used before it read air data, so that the
        // NESC results stayed bit-for-bit the same in still air.
        let speed = (u * u + vy * vy + w * w).sqrt();
        if !speed.is_finite() {
            return Err(ModelError::domain(
                "velocity_rel_body, wind_ned or a DCM is not finite: no air-relative velocity",
            ));
        }
        io.set(self.velocity_air, &[u, vy, w]);
        io.set_scalar(self.airspeed, speed);
        io.set_scalar(self.mach, speed / a);
        io.set_scalar(self.dynamic_pressure, 0.5 * rho * speed * speed);
        if io.trial() {
            return Ok(());
        }
        let alpha = if u == 0.0 && w == 0.0 {
            0.0 // atan2(+-0, -0) would be +-pi
        } else {
            w.atan2(u)
        };
        // sqrt(fl(x^2) + ...) >= |x| in binary floating point, so the ratios are within
        // [-1, 1]; the clamp only guards the subnormal range.
        let (beta, alpha_total) = if speed == 0.0 {
            (0.0, 0.0)
        } else {
            (
                (vy / speed).clamp(-1.0, 1.0).asin(),
                (u / speed).clamp(-1.0, 1.0).acos(),
            )
        };
        io.set_scalar(self.alpha, alpha);
        io.set_scalar(self.beta, beta);
        io.set_scalar(self.alpha_total, alpha_total);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::LIBRARY;
    use nalgebra::{Matrix3, Vector3};
    use rts_plugin_api::decl::PortRole;
    use rts_plugin_api::instance::{Instance, StaticInstance};
    use rts_plugin_api::{Buffers, ErrorKind};
    use serde_json::json;
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

    // US customary units from their exact definitions.
    const FT: f64 = 0.3048;
    const LBF: f64 = 0.453_592_37 * 9.806_65; // N
    const SLUG: f64 = LBF / FT; // kg
    const SLUG_FT3: f64 = SLUG / (FT * FT * FT); // kg/m^3
    const LBF_FT2: f64 = LBF / (FT * FT); // Pa

    fn create(params: serde_json::Value) -> Result<StaticInstance, ModelError> {
        rts_plugin_api::testing::create(&LIBRARY, "air_data", params.clone())
    }

    fn row_major(m: &Matrix3<f64>) -> [f64; 9] {
        let mut out = [0.0; 9];
        for i in 0..3 {
            for j in 0..3 {
                out[3 * i + j] = m[(i, j)];
            }
        }
        out
    }

    /// Rotation from ECEF to geodetic NED at geodetic latitude `lat` and longitude `lon`.
    fn c_ne(lat: f64, lon: f64) -> Matrix3<f64> {
        let (sp, cp) = lat.sin_cos();
        let (sl, cl) = lon.sin_cos();
        Matrix3::new(
            -sp * cl,
            -sp * sl,
            cp,
            -sl,
            cl,
            0.0,
            -cp * cl,
            -cp * sl,
            -sp,
        )
    }

    /// Rotation from NED to body of the 3-2-1 Euler angles yaw, pitch, roll (rad).
    fn c_bn(yaw: f64, pitch: f64, roll: f64) -> Matrix3<f64> {
        let r1 = |x: f64| {
            let (s, c) = x.sin_cos();
            Matrix3::new(1.0, 0.0, 0.0, 0.0, c, s, 0.0, -s, c)
        };
        let r2 = |x: f64| {
            let (s, c) = x.sin_cos();
            Matrix3::new(c, 0.0, -s, 0.0, 1.0, 0.0, s, 0.0, c)
        };
        let r3 = |x: f64| {
            let (s, c) = x.sin_cos();
            Matrix3::new(c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0)
        };
        r1(roll) * r2(pitch) * r3(yaw)
    }

    /// Outputs: velocity_air_body (3), airspeed, mach, dynamic_pressure, alpha, beta, alpha_T.
    fn evaluate(
        inst: &StaticInstance,
        v: [f64; 3],
        wind: [f64; 3],
        c_be: [f64; 9],
        c_ne: [f64; 9],
        rho: f64,
        a: f64,
    ) -> Result<[f64; 9], ModelError> {
        let mut inputs = Vec::with_capacity(26);
        inputs.extend_from_slice(&v);
        inputs.extend_from_slice(&wind);
        inputs.extend_from_slice(&c_be);
        inputs.extend_from_slice(&c_ne);
        inputs.extend_from_slice(&[rho, a]);
        let mut outputs = [f64::NAN; 9];
        inst.derivatives(Buffers {
            time: 0.0,
            stage: 0,
            inputs: &inputs,
            states: &mut [],
            outputs: &mut outputs,
            derivatives: &mut [],
        })?;
        Ok(outputs)
    }

    const IDENTITY: [f64; 9] = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];

    /// Air data of a body-axis velocity with no wind (DCMs irrelevant).
    fn still(v: [f64; 3]) -> [f64; 9] {
        evaluate(
            &create(json!({})).unwrap(),
            v,
            [0.0; 3],
            IDENTITY,
            IDENTITY,
            1.225,
            340.0,
        )
        .unwrap()
    }

    #[test]
    fn ports_follow_the_contract() {
        let inst = create(json!({})).unwrap();
        rts_plugin_api::testing::assert_documented(&inst);
        let got = rts_plugin_api::testing::port_table(&inst);
        use PortRole::{Input as I, Output as O};
        assert_eq!(
            got,
            vec![
                ("velocity_rel_body", I, 3, "m/s", "body", 0),
                ("wind_ned", I, 3, "m/s", "ned", 0),
                ("dcm_body_from_ecef", I, 9, "1", "body<-ecef", 0),
                ("dcm_ned_from_ecef", I, 9, "1", "ned<-ecef", 0),
                ("density", I, 1, "kg/m^3", "none", 0),
                ("speed_of_sound", I, 1, "m/s", "none", 0),
                ("velocity_air_body", O, 3, "m/s", "body", 0),
                ("airspeed", O, 1, "m/s", "none", 0),
                ("mach", O, 1, "1", "none", 0),
                ("dynamic_pressure", O, 1, "Pa", "none", 0),
                ("angle_of_attack", O, 1, "rad", "none", 0),
                ("sideslip", O, 1, "rad", "none", 0),
                ("total_angle_of_attack", O, 1, "rad", "none", 0),
            ]
        );
    }

    #[test]
    fn takes_no_parameters() {
        let err = create(json!({"wind": 1.0})).err().unwrap();
        assert_eq!(err.kind, ErrorKind::Parameter);
        assert!(err.message.contains("`wind`"), "{}", err.message);
    }

    /// Zero wind: the rotated wind is a sum of products with +-0, so it is +-0 and
    /// v - (+-0) = v exactly, whatever the attitude; airspeed, Mach and qbar are then the
    /// same expressions of the same values as constant_coefficients computes today.
    #[test]
    fn zero_wind_leaves_the_earth_relative_velocity_exactly() {
        let inst = create(json!({})).unwrap();
        let attitudes = [
            (0.0, 0.0, 0.0, 0.0, 0.0),
            (0.3, -1.2, 0.4, 1.1, -2.9),
            (-1.5, 3.0, -2.0, -0.7, 0.2),
            (1.57, 0.1, 1.0, 1.5, 3.1),
        ];
        for (lat, lon, yaw, pitch, roll) in attitudes {
            let ne = c_ne(lat, lon);
            let be = c_bn(yaw, pitch, roll) * ne;
            for v in [[0.0; 3], [262.0, -12.0, 30.0], [-1.0e-3, 4.5e3, -7.0]] {
                let out = evaluate(
                    &inst,
                    v,
                    [0.0; 3],
                    row_major(&be),
                    row_major(&ne),
                    0.7365,
                    320.5,
                )
                .unwrap();
                assert_eq!(out[0..3], v);
                let speed = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
                assert_eq!(out[3], speed);
                assert_eq!(out[4], speed / 320.5);
                assert_eq!(out[5], 0.5 * 0.7365 * speed * speed);
            }
        }
    }

    /// Hand computation, at 0 N 0 E (NED axes: N = ECEF z, E = ECEF y, D = -ECEF x) with the
    /// nose pointing east (yaw 90 deg): body x = east = ECEF y, body y = south = -ECEF z,
    /// body z = down = -ECEF x. All DCM entries are 0 or +-1, so the result is exact.
    #[test]
    fn known_attitude_and_wind_by_hand() {
        let inst = create(json!({})).unwrap();
        let c_ne = [0.0, 0.0, 1.0, 0.0, 1.0, 0.0, -1.0, 0.0, 0.0];
        let c_be = [0.0, 1.0, 0.0, 0.0, 0.0, -1.0, -1.0, 0.0, 0.0];
        // NESC case 7: 20 ft/s from the west (toward east), vehicle falling at 100 m/s.
        // Wind in body: (6.096, 0, 0), nose into the east; air velocity (-6.096, 0, 100).
        let out = evaluate(
            &inst,
            [0.0, 0.0, 100.0],
            [0.0, 20.0 * FT, 0.0],
            c_be,
            c_ne,
            1.225,
            340.0,
        )
        .unwrap();
        assert_eq!(out[0..3], [-20.0 * FT, 0.0, 100.0]);
        let speed = (100.0f64 * 100.0 + 6.096 * 6.096).sqrt();
        // 6.096 and 20 * 0.3048 may differ in the last bit: 2 ulp of 100.
        assert!((out[3] - speed).abs() <= 2.0 * 100.0 * f64::EPSILON);
        // alpha = 90 deg + atan(6.096/100) = 93.4884 deg; beta = 0; alpha_T = alpha (v = 0).
        let alpha = FRAC_PI_2 + (6.096f64 / 100.0).atan();
        assert!((out[6] - alpha).abs() < 1e-15, "alpha {}", out[6]);
        assert_eq!(out[7], 0.0);
        assert!((out[8] - alpha).abs() < 1e-15, "alpha_T {}", out[8]);

        // At 0 N 90 E (N = ECEF z, E = -ECEF x, D = -ECEF y), nose north, rolled 90 deg
        // right: body x = N = ECEF z, body y = D = -ECEF y, body z = -E = ECEF x. A wind of
        // 10 m/s toward the north with a 2 m/s down component (all three are rotated).
        let c_ne = [0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 0.0, -1.0, 0.0];
        let c_be = [0.0, 0.0, 1.0, 0.0, -1.0, 0.0, 1.0, 0.0, 0.0];
        let out = evaluate(
            &inst,
            [50.0, 1.0, -3.0],
            [10.0, 0.0, 2.0],
            c_be,
            c_ne,
            1.0,
            300.0,
        )
        .unwrap();
        // Wind in body: (10, 2, 0); air velocity (40, -1, -3).
        assert_eq!(out[0..3], [40.0, -1.0, -3.0]);
        assert_eq!(out[3], 1610f64.sqrt());
    }

    /// A general attitude and position: the model goes through ECEF (C_BE C_NE^T); the test
    /// rotates the NED wind straight to body with C_BN (C_BE = C_BN C_NE). The two differ by
    /// the rounding of the products and of C_NE C_NE^T = I (a few ulp each): with |w| = 5 m/s,
    /// 16 ulp of 5 m/s (1.8e-14 m/s) bounds it (measured: 0, bit-equal at this attitude).
    #[test]
    fn wind_is_rotated_from_ned_to_body() {
        let inst = create(json!({})).unwrap();
        let ne = c_ne(45f64.to_radians(), 30f64.to_radians());
        let bn = c_bn(30f64.to_radians(), 20f64.to_radians(), 10f64.to_radians());
        let be = bn * ne;
        let wind = Vector3::new(3.0, -4.0, 0.0);
        let v = Vector3::new(120.0, 5.0, -8.0);
        let out = evaluate(
            &inst,
            [v.x, v.y, v.z],
            [wind.x, wind.y, wind.z],
            row_major(&be),
            row_major(&ne),
            1.0,
            300.0,
        )
        .unwrap();
        let expect = v - bn * wind;
        for k in 0..3 {
            assert!(
                (out[k] - expect[k]).abs() <= 16.0 * 5.0 * f64::EPSILON,
                "component {k}: {} vs {}",
                out[k],
                expect[k]
            );
        }
    }

    /// Angles at known velocities, checked through their defining relations (tan alpha = w/u,
    /// sin beta = v/V, cos alpha_T = u/V = cos alpha cos beta): libm's atan2/asin/acos are
    /// within 1 ulp, the ratios one rounding, so 1e-15 rad (4 ulp of pi/4) bounds them.
    #[test]
    fn angles_at_known_velocities() {
        let tol = 1e-15;
        let close = |x: f64, y: f64| (x - y).abs() <= tol;
        // Along body x: all zero.
        let out = still([100.0, 0.0, 0.0]);
        assert_eq!(out[6..9], [0.0, 0.0, 0.0]);
        // 45 deg in the x-z plane: alpha = alpha_T = pi/4, beta = 0.
        let out = still([10.0, 0.0, 10.0]);
        assert!(close(out[6], FRAC_PI_4) && out[7] == 0.0 && close(out[8], FRAC_PI_4));
        // 45 deg in the x-y plane: alpha = 0, beta = alpha_T = pi/4.
        let out = still([10.0, 10.0, 0.0]);
        assert!(out[6] == 0.0 && close(out[7], FRAC_PI_4) && close(out[8], FRAC_PI_4));
        // (3, 4, 12): V = 13 exactly.
        let out = still([3.0, 4.0, 12.0]);
        assert_eq!(out[3], 13.0);
        assert!(close(out[6], 4f64.atan()), "alpha {}", out[6]);
        assert!(close(out[7].sin(), 4.0 / 13.0), "beta {}", out[7]);
        assert!(close(out[8].cos(), 3.0 / 13.0), "alpha_T {}", out[8]);
        assert!(close(out[8].cos(), out[6].cos() * out[7].cos()));
        // Negative angles: (3, -4, -12).
        let out = still([3.0, -4.0, -12.0]);
        assert!(close(out[6], -(4f64.atan())) && close(out[7].sin(), -4.0 / 13.0));
        assert!(close(out[8].cos(), 3.0 / 13.0));
        // Tail first: alpha = alpha_T = pi.
        let out = still([-10.0, 0.0, 0.0]);
        assert!(out[6] == PI && out[7] == 0.0 && out[8] == PI);
        // Pure sideways: alpha 0 (u = w = 0), beta = alpha_T = pi/2.
        let out = still([0.0, 5.0, 0.0]);
        assert!(out[6] == 0.0 && out[7] == FRAC_PI_2 && out[8] == FRAC_PI_2);
        // Pure climb in body axes (w < 0): alpha = -pi/2, alpha_T = pi/2.
        let out = still([0.0, 0.0, -7.0]);
        assert!(out[6] == -FRAC_PI_2 && out[7] == 0.0 && out[8] == FRAC_PI_2);
        // At rest, including negative zeros (atan2(-0, -0) would be -pi): all 0.
        for v in [[0.0; 3], [-0.0, 0.0, -0.0], [-0.0, -0.0, 0.0]] {
            let out = still(v);
            assert_eq!(out[3..9], [0.0; 6], "{v:?}");
        }
    }

    #[test]
    fn mach_and_dynamic_pressure() {
        let inst = create(json!({})).unwrap();
        // Mach 1 at sea level: V = a = 340.294 m/s; qbar = 0.5 * 1.225 * 340.294^2.
        let out = evaluate(
            &inst,
            [340.294, 0.0, 0.0],
            [0.0; 3],
            IDENTITY,
            IDENTITY,
            1.225,
            340.294,
        )
        .unwrap();
        assert_eq!(out[4], 1.0);
        assert!((out[5] - 70_927.504).abs() < 1e-3, "qbar {}", out[5]);

        // NESC case 8 (shear V_east = 0.003 h - 20 ft/s), SIM 04 rows at t = 0, 15 and 30 s:
        // altitude (ft), Earth-relative NED velocity (ft/s), speed of sound (ft/s), density
        // (slug/ft^3), and the reported Mach and qbar (lbf/ft^2). The vehicle is given an
        // arbitrary attitude and position (airspeed does not depend on them). The CSV prints
        // 12 significant digits: each value carries up to 5e-12 relative error. The wind
        // 0.003 h - 20 amplifies that of h by 0.003 h / (0.003 h - 20) <= 1.7 at these rows,
        // so V is within 8.5e-12; Mach = V/a adds a's and its own print (<= 1.9e-11) and
        // qbar = rho V^2 / 2 adds rho's, twice V's and its own (<= 2.7e-11). Bound 3e-11
        // (measured at most 2.5e-12 on Mach and 1.7e-12 on qbar). A wrong wind sign or frame
        // would be off by O(1): at t = 0 the whole 70 ft/s airspeed is the wind.
        let rows = [
            (
                30_000.0,
                [0.0, 0.0, -0.0],
                994.849_493_459,
                8.906_854_512_11e-4,
                0.070_362_402_011_8,
                2.182_179_355_47,
            ),
            (
                26_441.348_724_6,
                [0.0, 2.751_657_256_25, 469.119_617_221],
                1_010.020_449_4,
                0.001_013_142_040_25,
                0.467_830_540_557,
                113.103_960_875,
            ),
            (
                16_290.997_874_3,
                [0.0, 8.730_999_851_97, 863.694_253_332],
                1_052.118_502_08,
                0.001_434_240_976_83,
                0.821_132_869_398,
                535.239_702_436,
            ),
        ];
        let ne = c_ne(0.2, -0.4);
        let bn = c_bn(1.0, -0.5, 2.0);
        let be = bn * ne;
        for (h_ft, v_ned_ft, a_ft, rho_slug, mach, qbar_psf) in rows {
            let v_ned = Vector3::from(v_ned_ft) * FT;
            let v_body = bn * v_ned;
            let wind = [0.0, (0.003 * h_ft - 20.0) * FT, 0.0];
            let out = evaluate(
                &inst,
                [v_body.x, v_body.y, v_body.z],
                wind,
                row_major(&be),
                row_major(&ne),
                rho_slug * SLUG_FT3,
                a_ft * FT,
            )
            .unwrap();
            let rel_mach = (out[4] - mach).abs() / mach;
            let rel_qbar = (out[5] / LBF_FT2 - qbar_psf).abs() / qbar_psf;
            assert!(rel_mach < 3e-11, "h {h_ft} ft: Mach {} vs {mach}", out[4]);
            assert!(
                rel_qbar < 3e-11,
                "h {h_ft} ft: qbar {} vs {qbar_psf}",
                out[5]
            );
        }
    }

    #[test]
    fn bad_inputs_are_domain_errors() {
        let inst = create(json!({})).unwrap();
        let v = [100.0, 0.0, 0.0];
        let w = [0.0, 5.0, 0.0];
        let mut nan_dcm = IDENTITY;
        nan_dcm[4] = f64::NAN;
        for (v, w, c, rho, a) in [
            (v, w, IDENTITY, f64::NAN, 340.0),
            (v, w, IDENTITY, -1.0, 340.0),
            (v, w, IDENTITY, 1.2, 0.0),
            (v, w, IDENTITY, 1.2, f64::INFINITY),
            ([f64::INFINITY, 0.0, 0.0], w, IDENTITY, 1.2, 340.0),
            (v, [0.0, f64::NAN, 0.0], IDENTITY, 1.2, 340.0),
            (v, w, nan_dcm, 1.2, 340.0),
        ] {
            let err = evaluate(&inst, v, w, c, IDENTITY, rho, a).unwrap_err();
            assert_eq!(err.kind, ErrorKind::Domain, "{v:?} {w:?} {rho} {a}");
        }
        // Zero density is vacuum, not an error: qbar 0.
        let out = evaluate(&inst, v, w, IDENTITY, IDENTITY, 0.0, 340.0).unwrap();
        assert_eq!(out[5], 0.0);
    }
}
