//! Model kind `force_moment_table`: a force and a moment in body axes tabulated against the
//! time since the instance was first enabled (see [`crate::common`]), for thrust histories,
//! separation impulses, test loads and the like.
//!
//! The force is contributed to `force_body` and the moment to `moment_body` **as given**: the
//! moment is taken to be about the current centre of mass already (the kind knows no point of
//! application and does not transfer moments; give r x F in the table if the force acts away
//! from the CM). Either table may be absent (then that contribution is zero); at least one is
//! required. Both are interpolated component by component; after their last point they are zero
//! (`after_end: "zero"`, default) or hold the last value (`"hold"`). The event `end` (s, down) is
//! t_end - tau with t_end the later of the two tables' last times.

use rts_plugin_api::params::Params;
use rts_plugin_api::{
    CreateContext, Declarer, Direction, Input, Io, IoMut, KindInfo, Model, ModelError, Output,
    ParamDoc,
};

use crate::common::{
    before_start, corners, declare_breakpoint, vector_time_table, AfterEndParam, Clock,
};
use crate::table::{AfterEnd, VectorTable};

const KIND: &str = "force_moment_table";

const PARAMS: &[ParamDoc] = &[
    ParamDoc {
        name: "force",
        unit: "s, N",
        doc: "force in body axes: {\"time\": [...], \"force\": [[Fx, Fy, Fz], ...]}, time since \
              the instance was first enabled (s, from 0, strictly increasing), N (default: no \
              force); at least one of force and moment is required",
    },
    ParamDoc {
        name: "moment",
        unit: "s, N*m",
        doc: "moment about the current centre of mass in body axes, as given (no transfer): \
              {\"time\": [...], \"moment\": [[L, M, N], ...]}, s and N*m (default: no moment)",
    },
    ParamDoc {
        name: "after_end",
        unit: "1",
        doc: "value after a table's last point: \"zero\" (default) or \"hold\" (the last value)",
    },
];

/// The kind `force_moment_table`.
pub const FORCE_MOMENT_TABLE: KindInfo = KindInfo {
    name: KIND,
    doc: "Tabulated force and moment in body axes vs the time since the instance was first \
          enabled, contributed to force_body (N) and moment_body (N*m, about the current CM as \
          given, not transferred); zero (or held) after the tables; event end (s) = remaining \
          table time.",
    params: PARAMS,
    example_params: r#"{
        "force": {"time": [0, 1, 2], "force": [[100, 0, 0], [100, 0, 0], [0, 0, 0]]},
        "moment": {"time": [0, 2], "moment": [[0.5, 0, 0], [0.5, 0, 0]]}}"#,
    create: ForceMomentTable::create,
};

/// An instance of kind `force_moment_table`.
pub struct ForceMomentTable {
    force: Option<VectorTable>,
    moment: Option<VectorTable>,
    end: f64,
    clock: Clock,
    time: Input,
    force_out: Output,
    moment_out: Output,
    end_out: Output,
    /// Breakpoint: host time of the next point of either table, s.
    breakpoint_out: Output,
    /// The points of both tables, sorted, s since the first enable.
    corners: Vec<f64>,
}

impl ForceMomentTable {
    fn create(ctx: &CreateContext<'_>, d: &mut Declarer) -> Result<Box<dyn Model>, ModelError> {
        let p = Params::new(ctx.params, KIND, PARAMS)?;
        let after_end: AfterEnd = p
            .optional::<AfterEndParam>("after_end")?
            .unwrap_or(AfterEndParam::Zero)
            .into();
        let read = |name: &str| -> Result<Option<VectorTable>, ModelError> {
            p.optional::<serde_json::Value>(name)?
                .map(|v| vector_time_table(name, name, &v, after_end))
                .transpose()
        };
        let force = read("force")?;
        let moment = read("moment")?;
        let end = match (&force, &moment) {
            (None, None) => {
                return Err(ModelError::parameter(
                    "give at least one of the parameters `force` and `moment`",
                ))
            }
            (Some(f), None) => f.last_x(),
            (None, Some(m)) => m.last_x(),
            (Some(f), Some(m)) => f.last_x().max(m.last_x()),
        };
        let time = Clock::declare(d);
        let force_out = d
            .port(
                "force_body",
                3,
                "N",
                "body",
                "tabulated force, body axes, N",
            )
            .contribution();
        let moment_out = d
            .port(
                "moment_body",
                3,
                "N*m",
                "body",
                "tabulated moment about the current centre of mass (as given), body axes, N*m",
            )
            .contribution();
        let end_out = d
            .port(
                "end",
                1,
                "s",
                "none",
                "remaining table time t_end - (time since first enabled), s: fires (down) at \
                 the end of the later table",
            )
            .event(Direction::Down);
        let breakpoint_out = declare_breakpoint(d, "force and moment tables");
        let corners = corners(force.iter().chain(&moment).map(VectorTable::x));
        Ok(Box::new(ForceMomentTable {
            force,
            moment,
            end,
            clock: Clock::default(),
            time,
            force_out,
            moment_out,
            end_out,
            breakpoint_out,
            corners,
        }))
    }
}

fn eval(table: &Option<VectorTable>, tau: f64) -> Result<[f64; 3], ModelError> {
    match table {
        Some(t) => t.eval(tau).map_err(|_| before_start(KIND)),
        None => Ok([0.0; 3]),
    }
}

impl Model for ForceMomentTable {
    fn initialise(&mut self, io: &mut IoMut<'_>) -> Result<(), ModelError> {
        self.clock.start(io.scalar(self.time));
        Ok(())
    }

    fn derivatives(&self, io: &mut Io<'_>) -> Result<(), ModelError> {
        let tau = self.clock.elapsed(KIND, io.scalar(self.time))?;
        let f = eval(&self.force, tau)?;
        let m = eval(&self.moment, tau)?;
        io.set(self.force_out, &f);
        io.set(self.moment_out, &m);
        io.set_scalar(self.end_out, self.end - tau);
        if !io.trial() {
            let next = self.clock.next_point(&self.corners, io.scalar(self.time));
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
    use rts_plugin_api::Buffers;
    use serde_json::{json, Value};

    fn started(params: Value) -> StaticInstance {
        let mut inst = create(&LIBRARY, KIND, params).unwrap();
        inst.initialise(Buffers {
            time: 2.0,
            stage: 0,
            inputs: &[2.0],
            states: &mut [],
            outputs: &mut [0.0; 8],
            derivatives: &mut [],
        })
        .unwrap();
        inst
    }

    fn eval_at(inst: &StaticInstance, t: f64) -> [f64; 8] {
        let mut out = [f64::NAN; 8];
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

    fn tables() -> Value {
        json!({
            "force": {"time": [0.0, 1.0, 2.0],
                      "force": [[100.0, 0.0, -8.0], [100.0, 4.0, 0.0], [0.0, 0.0, 0.0]]},
            "moment": {"time": [0.0, 4.0], "moment": [[0.5, -1.0, 2.0], [1.5, 1.0, 2.0]]}
        })
    }

    #[test]
    fn ports() {
        use PortRole::*;
        let sig: Vec<_> = port_signature(&started(tables()))
            .into_iter()
            .map(|(n, r, s, u, f, _)| (n, r, s, u, f))
            .collect();
        let s =
            |n: &str, r, k, u: &str, f: &str| (n.to_string(), r, k, u.to_string(), f.to_string());
        assert_eq!(
            sig,
            vec![
                s("time", Input, 1, "s", "none"),
                s("force_body", Contribution, 3, "N", "body"),
                s("moment_body", Contribution, 3, "N*m", "body"),
                s("end", Event, 1, "s", "none"),
                s("next_breakpoint", Breakpoint, 1, "s", "none"),
            ]
        );
        // started at 2 s: the points 0, 1, 2 (force) and 0, 4 (moment) s later
        let inst = started(tables());
        for (t, want) in [
            (2.0, 3.0),
            (2.5, 3.0),
            (3.0, 4.0),
            (4.0, 6.0),
            (6.0, f64::INFINITY),
        ] {
            assert_eq!(eval_at(&inst, t)[7], want, "t = {t}");
        }
    }

    /// Interpolation against hand values (binary-exact times and values: exact results).
    #[test]
    fn tables_vs_time_since_enabled() {
        let inst = started(tables());
        // tau = 0.5: force between points 0 and 1; moment at 1/8 of its ramp.
        let out = eval_at(&inst, 2.5);
        assert_eq!(out[..3], [100.0, 2.0, -4.0]);
        assert_eq!(out[3..6], [0.625, -0.75, 2.0]);
        assert_eq!(out[6], 3.5); // end = 4 s (the later table) - 0.5
                                 // tau = 3: the force table has ended (zero), the moment has not.
        let out = eval_at(&inst, 5.0);
        assert_eq!(out[..3], [0.0; 3]);
        assert_eq!(out[3..6], [1.25, 0.5, 2.0]);
        // tau = 5: both ended.
        let out = eval_at(&inst, 7.0);
        assert_eq!(out[..6], [0.0; 6]);
        assert_eq!(out[6], -1.0);
        // Hold policy: the last values stay.
        let mut held = tables();
        held["after_end"] = json!("hold");
        let out = eval_at(&started(held), 7.0);
        assert_eq!(out[..6], [0.0, 0.0, 0.0, 1.5, 1.0, 2.0]);
        // Only a moment: zero force.
        let out = eval_at(&started(json!({"moment": tables()["moment"].clone()})), 2.0);
        assert_eq!(out[..6], [0.0, 0.0, 0.0, 0.5, -1.0, 2.0]);
    }

    #[test]
    fn errors() {
        let msg = |p: Value| create(&LIBRARY, KIND, p).err().unwrap().message;
        assert!(msg(json!({})).contains("at least one"));
        assert!(
            msg(json!({"force": {"time": [0, 1], "force": [[1, 2], [3, 4]]}}))
                .contains("parameter `force.force`")
        );
        assert!(
            msg(json!({"after_end": "extrapolate", "force": tables()["force"].clone()}))
                .contains("`after_end`")
        );
        assert!(
            msg(json!({"moment": {"time": [1, 2], "moment": [[0, 0, 0], [0, 0, 0]]}}))
                .contains("must start at 0")
        );
    }
}
