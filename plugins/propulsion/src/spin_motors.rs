//! Model kind `spin_motors`: spin-up (or despin) motors, tangential thrusters fired in pairs,
//! modelled as a pure roll couple L(tau) about body x tabulated against the time since the
//! instance was first enabled (see [`crate::common`]).
//!
//! The couple is contributed to `moment_body` as (L, 0, 0) N*m; a positive L increases the roll
//! rate p (right-handed about +x, towards the nose). A couple has no resultant force, so the
//! kind contributes no `force_body`; the thrusters' propellant (small) is not modelled: give it
//! to the mass model as a fixed mass if it matters. The torque is zero after the last table
//! point; the event `burnout` (s, down) is the remaining time t_end - tau, so a flight model can
//! end a phase at the table end.

use rts_plugin_api::params::Params;
use rts_plugin_api::{
    CreateContext, Declarer, Direction, Input, Io, IoMut, KindInfo, Model, ModelError, Output,
    ParamDoc,
};

use crate::common::{before_start, declare_breakpoint, time_table, Clock};
use crate::table::{AfterEnd, Table};

const KIND: &str = "spin_motors";

const PARAMS: &[ParamDoc] = &[ParamDoc {
    name: "torque",
    unit: "s, N*m",
    doc: "roll torque about body +x: {\"time\": [...], \"torque\": [...]}, time since the \
          instance was first enabled (s, from 0, strictly increasing), torque (N*m, either \
          sign; positive spins up the roll rate p); zero after the last point (required)",
}];

/// The kind `spin_motors`.
pub const SPIN_MOTORS: KindInfo = KindInfo {
    name: KIND,
    doc: "Spin-up motors: a roll couple L(t) about body x tabulated against the time since the \
          instance was first enabled, contributed to moment_body as (L, 0, 0) N*m (no force, no \
          propellant); zero after the table; event burnout (s) = remaining table time.",
    params: PARAMS,
    example_params: r#"{"torque": {"time": [0, 0.05, 0.45, 0.5], "torque": [0, 40, 40, 0]}}"#,
    create: SpinMotors::create,
};

/// An instance of kind `spin_motors`.
pub struct SpinMotors {
    torque: Table,
    clock: Clock,
    time: Input,
    moment_out: Output,
    burnout_out: Output,
    /// Breakpoint: host time of the next torque-table point, s.
    breakpoint_out: Output,
}

impl SpinMotors {
    fn create(ctx: &CreateContext<'_>, d: &mut Declarer) -> Result<Box<dyn Model>, ModelError> {
        let p = Params::new(ctx.params, KIND, PARAMS)?;
        let table: serde_json::Value = p.required("torque")?;
        let torque = time_table("torque", "torque", &table, AfterEnd::Zero, false)?;
        let time = Clock::declare(d);
        let moment_out = d
            .port(
                "moment_body",
                3,
                "N*m",
                "body",
                "roll couple (L, 0, 0) of the spin motors, body axes, N*m",
            )
            .contribution();
        let burnout_out = d
            .port(
                "burnout",
                1,
                "s",
                "none",
                "remaining time of the torque table t_end - (time since first enabled), s: \
                 fires (down) at its end",
            )
            .event(Direction::Down);
        let breakpoint_out = declare_breakpoint(d, "torque table");
        Ok(Box::new(SpinMotors {
            torque,
            clock: Clock::default(),
            time,
            moment_out,
            burnout_out,
            breakpoint_out,
        }))
    }
}

impl Model for SpinMotors {
    fn initialise(&mut self, io: &mut IoMut<'_>) -> Result<(), ModelError> {
        self.clock.start(io.scalar(self.time));
        Ok(())
    }

    fn derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        let tau = self.clock.elapsed(KIND, io.scalar(self.time))?;
        let l = self.torque.eval(tau).map_err(|_| before_start(KIND))?;
        io.set(self.moment_out, &[l, 0.0, 0.0]);
        io.set_scalar(self.burnout_out, self.torque.last_x() - tau);
        if !io.trial() {
            let next = self.clock.next_point(self.torque.x(), io.scalar(self.time));
            io.set_scalar(self.breakpoint_out, next);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::LIBRARY;
    use rts_plugin_api::decl::PortRole;
    use rts_plugin_api::instance::{Instance, StaticInstance};
    use rts_plugin_api::testing::{create, port_signature};
    use rts_plugin_api::{Buffers, ErrorKind};
    use serde_json::json;

    fn spin() -> StaticInstance {
        let mut inst = create(
            &LIBRARY,
            KIND,
            json!({"torque": {"time": [0.0, 0.1, 0.5, 0.6], "torque": [0.0, 20.0, 20.0, -4.0]}}),
        )
        .unwrap();
        inst.initialise(Buffers {
            time: 10.0,
            stage: 0,
            inputs: &[10.0],
            states: &mut [],
            outputs: &mut [0.0; 5],
            derivatives: &mut [],
        })
        .unwrap();
        inst
    }

    fn eval(inst: &StaticInstance, t: f64) -> [f64; 5] {
        let mut out = [f64::NAN; 5];
        inst.derivatives(Buffers {
            time: t,
            stage: 0,
            inputs: &[t],
            states: &mut [],
            outputs: &mut out,
            derivatives: &mut [],
        })
        .unwrap();
        out
    }

    #[test]
    fn ports() {
        use PortRole::*;
        let sig: Vec<_> = port_signature(&spin())
            .into_iter()
            .map(|(n, r, s, u, f, _)| (n, r, s, u, f))
            .collect();
        let s =
            |n: &str, r, k, u: &str, f: &str| (n.to_string(), r, k, u.to_string(), f.to_string());
        assert_eq!(
            sig,
            vec![
                s("time", Input, 1, "s", "none"),
                s("moment_body", Contribution, 3, "N*m", "body"),
                s("burnout", Event, 1, "s", "none"),
                s("next_breakpoint", Breakpoint, 1, "s", "none"),
            ]
        );
        // started at 10 s: the table's points 0, 0.1, 0.5, 0.6 s later, strictly after now
        for (t, want) in [
            (10.0, 10.1),
            (10.1, 10.5),
            (10.55, 10.6),
            (10.6, f64::INFINITY),
        ] {
            assert_eq!(eval(&spin(), t)[4], want, "t = {t}");
        }
    }

    /// The torque table against the time since first enabled (10 s here). Tolerance 1e-12
    /// N*m: interpolation of values of order 10 at times like 10.05 whose subtraction of 10
    /// rounds at 1e-15 s (slope 200 N*m/s -> ~2e-13 N*m).
    #[test]
    fn spin_up_torque_table() {
        let inst = spin();
        let cases = [
            (10.0, 0.0),
            (10.05, 10.0), // half-way up the ramp
            (10.3, 20.0),  // plateau
            (10.55, 8.0),  // 20 + 0.5 (-4 - 20)
            (10.6, -4.0),  // last point (negative: a despin pulse is allowed)
            (10.65, 0.0),  // after the end: zero
        ];
        for (t, want) in cases {
            let out = eval(&inst, t);
            assert!((out[0] - want).abs() < 1e-12, "t = {t}: L = {}", out[0]);
            assert_eq!((out[1], out[2]), (0.0, 0.0));
        }
        // The burnout indicator: 0.6 s of table, zero at 10.6 s (up to the rounding of
        // 10.6 - 10 = 0.6 + 3e-16: 1e-15 s).
        assert!(eval(&inst, 10.6)[3].abs() < 1e-15);
        assert!((eval(&inst, 10.5)[3] - 0.1).abs() < 1e-12);
        assert!(eval(&inst, 10.7)[3] < 0.0);
    }

    #[test]
    fn errors() {
        let e = create(&LIBRARY, KIND, json!({})).err().unwrap();
        assert!(e.message.contains("`torque`"), "{e}");
        let e = create(
            &LIBRARY,
            KIND,
            json!({"torque": {"time": [0.0, 0.0], "torque": [1.0, 2.0]}}),
        )
        .err()
        .unwrap();
        assert!(e.message.contains("strictly increasing"), "{e}");
        let inst = spin();
        let err = inst
            .derivatives(Buffers {
                time: 9.0,
                stage: 0,
                inputs: &[9.0],
                states: &mut [],
                outputs: &mut [0.0; 5],
                derivatives: &mut [],
            })
            .unwrap_err();
        assert_eq!(err.kind, ErrorKind::Domain);
    }
}
