//! The US Standard Atmosphere 1976 as a model (kind `us76`), wrapping [`crate::us76::us76`].
//!
//! The standard tabulates against geometric altitude above mean sea level; the model feeds it
//! the geodetic altitude (height above the ellipsoid), as the NESC check-case simulations do.
//! Outside the standard's range (-1 km to 1000 km) it returns a domain error, so that the host
//! rejects the trial step (an impact overshoot below -1 km) and retries with a smaller one.
//! Above 86 km the standard defines no speed of sound or viscosity: both are held at their
//! 86 km values (molecular-scale temperature 186.945908 K, a = 274.096254 m/s), so that Mach
//! stays finite; see [`crate::us76::AtmosphereState`].

use rts_plugin_api::{CreateContext, Declarer, Input, Io, KindInfo, Model, ModelError, Output};

use crate::us76::{prepare, us76, us76_flow};
use rts_plugin_api::params::Params;

/// The kind `us76`.
pub const US76: KindInfo = KindInfo {
    name: "us76",
    doc: "U.S. Standard Atmosphere 1976, -1 km to 1000 km (closed form to 86 km, the \
          standard's species diffusion equations above), at the geodetic altitude taken as \
          geometric altitude above mean sea level: kinetic temperature, pressure, density, \
          speed of sound, dynamic viscosity, mean molecular weight and number density. Speed \
          of sound and viscosity use the molecular-scale temperature, as the standard's \
          tables; above 86 km, where the standard defines neither, they are held at their \
          86 km values (T_M = 186.945908 K, a = 274.096254 m/s) so that Mach stays finite. \
          Outside -1 km..1000 km it returns a domain error (the host rejects the trial step). \
          No parameters.",
    params: &[],
    example_params: "{}",
    create: Us76Model::create,
};

/// An instance of kind `us76`.
pub struct Us76Model {
    altitude: Input,
    temperature: Output,
    pressure: Output,
    density: Output,
    speed_of_sound: Output,
    viscosity: Output,
    molecular_weight: Output,
    number_density: Output,
}

impl Us76Model {
    fn create(ctx: &CreateContext<'_>, d: &mut Declarer) -> Result<Box<dyn Model>, ModelError> {
        Params::new(ctx.params, "us76", &[])?;
        // Build the table above 86 km now, not in the first derivative evaluation.
        prepare();
        let altitude = d.input(
            "geodetic_altitude",
            "m",
            "height above the Earth ellipsoid, used as geometric altitude above MSL, m",
        );
        let temperature = d.output("temperature", "K", "kinetic air temperature, K");
        let pressure = d.output("pressure", "Pa", "static air pressure, Pa");
        let density = d.output("density", "kg/m^3", "air density, kg/m^3");
        let speed_of_sound = d.output(
            "speed_of_sound",
            "m/s",
            "speed of sound sqrt(gamma R* T_M / M0), T_M held at its 86 km value above 86 km, m/s",
        );
        // Diagnostic: a trial call whose readers need none of them skips the three.
        let viscosity = d
            .port(
                "dynamic_viscosity",
                1,
                "Pa*s",
                "none",
                "dynamic viscosity of air (Sutherland's law at T_M, held above 86 km), Pa*s",
            )
            .diagnostic_output();
        let molecular_weight = d
            .port(
                "mean_molecular_weight",
                1,
                "kg/mol",
                "none",
                "mean molecular weight (molar mass) of the air, kg/mol",
            )
            .diagnostic_output();
        let number_density = d
            .port(
                "number_density",
                1,
                "1/m^3",
                "none",
                "number density of all gas particles p/(k T), 1/m^3",
            )
            .diagnostic_output();
        Ok(Box::new(Us76Model {
            altitude,
            temperature,
            pressure,
            density,
            speed_of_sound,
            viscosity,
            molecular_weight,
            number_density,
        }))
    }
}

impl Model for Us76Model {
    fn derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        let altitude = io.scalar(self.altitude);
        if io.trial() {
            let flow = us76_flow(altitude).map_err(|e| ModelError::domain(e.to_string()))?;
            io.set_scalar(self.temperature, flow.temperature_k);
            io.set_scalar(self.pressure, flow.pressure_pa);
            io.set_scalar(self.density, flow.density_kg_m3);
            io.set_scalar(self.speed_of_sound, flow.speed_of_sound_m_s);
            return Ok(());
        }
        let state = us76(altitude).map_err(|e| ModelError::domain(e.to_string()))?;
        io.set_scalar(self.temperature, state.temperature_k);
        io.set_scalar(self.pressure, state.pressure_pa);
        io.set_scalar(self.density, state.density_kg_m3);
        io.set_scalar(self.speed_of_sound, state.speed_of_sound_m_s);
        io.set_scalar(self.viscosity, state.dynamic_viscosity_pa_s);
        io.set_scalar(self.molecular_weight, state.mean_molecular_weight_kg_mol);
        io.set_scalar(self.number_density, state.number_density_per_m3);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::LIBRARY;
    use rts_plugin_api::decl::PortRole;
    use rts_plugin_api::instance::{Instance, StaticInstance};
    use rts_plugin_api::{Buffers, ErrorKind};

    fn create() -> StaticInstance {
        let params = serde_json::json!({});
        rts_plugin_api::testing::create(&LIBRARY, "us76", params.clone()).unwrap()
    }

    fn evaluate(inst: &StaticInstance, h: f64) -> Result<[f64; 7], ModelError> {
        evaluate_at_stage(inst, h, 0)
    }

    fn evaluate_at_stage(
        inst: &StaticInstance,
        h: f64,
        stage: u32,
    ) -> Result<[f64; 7], ModelError> {
        let mut outputs = [f64::NAN; 7];
        inst.derivatives(Buffers {
            time: 0.0,
            stage,
            inputs: &[h],
            states: &mut [],
            outputs: &mut outputs,
            derivatives: &mut [],
        })?;
        Ok(outputs)
    }

    #[test]
    fn ports_follow_the_contract() {
        let inst = create();
        let got: Vec<(&str, PortRole, u32, &str, &str)> = inst
            .declaration()
            .ports
            .iter()
            .map(|p| {
                (
                    p.name.as_str(),
                    p.role,
                    p.size,
                    p.unit.as_str(),
                    p.frame.as_str(),
                )
            })
            .collect();
        use PortRole::{Input as I, Output as O};
        assert_eq!(
            got,
            vec![
                ("geodetic_altitude", I, 1, "m", "none"),
                ("temperature", O, 1, "K", "none"),
                ("pressure", O, 1, "Pa", "none"),
                ("density", O, 1, "kg/m^3", "none"),
                ("speed_of_sound", O, 1, "m/s", "none"),
                ("dynamic_viscosity", O, 1, "Pa*s", "none"),
                ("mean_molecular_weight", O, 1, "kg/mol", "none"),
                ("number_density", O, 1, "1/m^3", "none"),
            ]
        );
    }

    /// Wiring: exactly the values of `us76` (same function, same input: tolerance 0), and
    /// the sea-level standard values to the digits the standard prints.
    #[test]
    fn outputs_are_the_us76_values() {
        let inst = create();
        for h in [
            -1000.0,
            0.0,
            9144.0,
            11_000.0,
            47_350.0,
            86_000.0,
            86_000.5,
            100_000.0,
            150_000.0,
            400_000.0,
            1_000_000.0,
        ] {
            let out = evaluate(&inst, h).unwrap();
            let s = us76(h).unwrap();
            assert_eq!(
                out,
                [
                    s.temperature_k,
                    s.pressure_pa,
                    s.density_kg_m3,
                    s.speed_of_sound_m_s,
                    s.dynamic_viscosity_pa_s,
                    s.mean_molecular_weight_kg_mol,
                    s.number_density_per_m3,
                ],
                "h = {h}"
            );
        }
        let sl = evaluate(&inst, 0.0).unwrap();
        assert_eq!(sl[0], 288.15); // defining constant
        assert_eq!(sl[1], 101_325.0); // defining constant
                                      // Printed to 5 significant digits in the standard: 1.2250 kg/m^3, 340.29 m/s,
                                      // 1.7894e-5 Pa s; half a unit in the last digit.
        assert!((sl[2] - 1.2250).abs() < 5e-5, "rho {}", sl[2]);
        assert!((sl[3] - 340.29).abs() < 5e-3, "a {}", sl[3]);
        assert!((sl[4] - 1.7894e-5).abs() < 5e-10, "mu {}", sl[4]);
    }

    #[test]
    fn outside_the_range_is_a_domain_error() {
        let inst = create();
        for h in [-1000.001, -5000.0, 1_000_000.5, 2.0e6, f64::NAN] {
            let err = evaluate(&inst, h).unwrap_err();
            assert_eq!(err.kind, ErrorKind::Domain, "h = {h}");
            assert!(err.message.contains("altitude"), "{}", err.message);
        }
    }

    #[test]
    fn a_trial_call_writes_the_flow_outputs_only() {
        let inst = create();
        for h in [
            -1000.0, 0.0, 11_000.0, 50_000.0, 85_999.0, 86_001.0, 300_000.0,
        ] {
            let full = evaluate(&inst, h).unwrap();
            let trial = evaluate_at_stage(&inst, h, rts_plugin_api::TRIAL_CALL).unwrap();
            assert_eq!(trial[..4], full[..4], "at {h} m");
            assert!(trial[4..].iter().all(|v| v.is_nan()), "at {h} m: {trial:?}");
        }
        let diagnostic: Vec<_> = inst
            .declaration()
            .ports
            .iter()
            .filter(|p| p.diagnostic)
            .map(|p| p.name.as_str())
            .collect();
        assert_eq!(
            diagnostic,
            [
                "dynamic_viscosity",
                "mean_molecular_weight",
                "number_density"
            ]
        );
        assert!(evaluate_at_stage(&inst, -2000.0, rts_plugin_api::TRIAL_CALL).is_err());
    }
}
