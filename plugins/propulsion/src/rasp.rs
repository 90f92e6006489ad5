//! Parser of RASP `.eng` thrust curves (the motor-data interchange format of RASP, wRASP,
//! OpenRocket, RockSim and thrustcurve.org), from text.
//!
//! # Accepted format
//! * Blank lines are skipped; a `;` starts a comment that runs to the end of the line (whole
//!   comment lines, and comments after the values).
//! * The first other line is the **header**: at least seven whitespace-separated fields
//!   `name diameter_mm length_mm delays propellant_kg total_kg manufacturer` (the delays are a
//!   dash-separated list, `0` or `P`, kept as text; fields after the seventh are taken as part
//!   of a manufacturer name that contains spaces). Diameter and length are in mm, the masses in
//!   kg: the propellant (all consumables) and the loaded motor; 0 <= propellant <= total.
//! * Every following line is one **data point** `time thrust` (s, N): exactly two numbers,
//!   time >= 0 and strictly increasing, thrust >= 0 and finite. One motor per text: a second
//!   header is an error.
//!
//! # Normalisation (reported in [`EngCurve::notes`])
//! * A curve whose first point is after t = 0 gets **(0, 0) prepended** (the format's implicit
//!   first point). A first point at t = 0 is kept as given (a thrust step at ignition if its
//!   thrust is not zero).
//! * The format requires the last point to have zero thrust (it marks the burn time). If it
//!   does not, **a zero-thrust point is appended one last-sample-interval later**
//!   (t_last + (t_last - t_previous)): the thrust ramps down over one more interval, as if the
//!   sampling had continued, which adds F_last (t_last - t_previous) / 2 of impulse.
//!
//! Errors ([`RaspError`]) name the 1-based line number of the text.

use std::fmt;

/// A parse error at a line of the text (1-based).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RaspError {
    /// Line number, 1-based (the last line + 1 for "missing" errors at the end of the text).
    pub line: usize,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for RaspError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "line {}: {}", self.line, self.message)
    }
}

impl std::error::Error for RaspError {}

/// A parsed RASP motor.
#[derive(Clone, Debug, PartialEq)]
pub struct EngCurve {
    /// Motor name (designation), e.g. `C6-5`.
    pub name: String,
    /// Casing diameter, mm.
    pub diameter_mm: f64,
    /// Casing length, mm.
    pub length_mm: f64,
    /// Available delays, as written (`3-5-7`, `0`, `P`).
    pub delays: String,
    /// Mass of the consumables (propellant), kg.
    pub propellant_mass: f64,
    /// Mass of the loaded motor, kg.
    pub total_mass: f64,
    /// Manufacturer code.
    pub manufacturer: String,
    /// Times of the normalised curve, s, from 0, strictly increasing.
    pub time: Vec<f64>,
    /// Thrusts of the normalised curve, N, >= 0, the last one 0.
    pub thrust: Vec<f64>,
    /// What normalisation changed (prepended or appended points), one sentence each.
    pub notes: Vec<String>,
}

impl EngCurve {
    /// Total impulse of the normalised piecewise-linear curve, N*s.
    pub fn total_impulse(&self) -> f64 {
        self.time
            .windows(2)
            .zip(self.thrust.windows(2))
            .map(|(t, f)| 0.5 * (f[0] + f[1]) * (t[1] - t[0]))
            .sum()
    }

    /// Burn time (the time of the last point), s.
    pub fn burn_time(&self) -> f64 {
        self.time.last().copied().unwrap_or(0.0)
    }
}

fn err(line: usize, message: impl Into<String>) -> RaspError {
    RaspError {
        line,
        message: message.into(),
    }
}

fn number(line: usize, what: &str, token: &str) -> Result<f64, RaspError> {
    match token.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(err(
            line,
            format!("{what} must be a finite number, got `{token}`"),
        )),
    }
}

/// Parse one motor from RASP `.eng` text (see the module documentation).
pub fn parse(text: &str) -> Result<EngCurve, RaspError> {
    let mut header: Option<EngCurve> = None;
    let mut points: Vec<(f64, f64, usize)> = Vec::new();
    let mut last_line = 0;
    for (index, raw) in text.lines().enumerate() {
        let line = index + 1;
        last_line = line;
        let content = match raw.find(';') {
            Some(k) => &raw[..k],
            None => raw,
        };
        let fields: Vec<&str> = content.split_whitespace().collect();
        if fields.is_empty() {
            continue;
        }
        let Some(curve) = header.as_ref() else {
            header = Some(parse_header(line, &fields)?);
            continue;
        };
        if fields.len() != 2 {
            let second_header = fields.len() >= 7 && fields[0].parse::<f64>().is_err();
            return Err(err(
                line,
                if second_header {
                    format!(
                        "a second motor header after the data of `{}`: give one motor per text",
                        curve.name
                    )
                } else {
                    format!(
                        "expected a data point `time thrust` (two numbers, s and N), got {} \
                         fields",
                        fields.len()
                    )
                },
            ));
        }
        let t = number(line, "the time", fields[0])?;
        let f = number(line, "the thrust", fields[1])?;
        if t < 0.0 {
            return Err(err(line, format!("the time must be >= 0 s, got {t}")));
        }
        if f < 0.0 {
            return Err(err(line, format!("the thrust must be >= 0 N, got {f}")));
        }
        if let Some(&(t_prev, _, line_prev)) = points.last() {
            if t <= t_prev {
                return Err(err(
                    line,
                    format!(
                        "the times must be strictly increasing: {t} s is not after {t_prev} s \
                         (line {line_prev})"
                    ),
                ));
            }
        }
        points.push((t, f, line));
    }
    let end = last_line + 1;
    let Some(mut curve) = header else {
        return Err(err(
            end,
            "no header line (the text has only comments or is empty)",
        ));
    };
    if points.is_empty() {
        return Err(err(end, "no data points after the header"));
    }
    if points[0].0 > 0.0 {
        points.insert(0, (0.0, 0.0, 0));
        curve
            .notes
            .push("the curve started after t = 0: the point (0 s, 0 N) was prepended".into());
    }
    let n = points.len();
    let (t_last, f_last, line_last) = points[n - 1];
    if f_last != 0.0 {
        if n < 2 {
            return Err(err(
                line_last,
                "a single data point at t = 0 with non-zero thrust is not a thrust curve",
            ));
        }
        let t_new = t_last + (t_last - points[n - 2].0);
        points.push((t_new, 0.0, 0));
        curve.notes.push(format!(
            "the last point (line {line_last}, {t_last} s) has non-zero thrust {f_last} N: the \
             point ({t_new} s, 0 N) was appended one sample interval later"
        ));
    }
    if points.iter().all(|p| p.1 == 0.0) {
        return Err(err(end, "the curve has no positive thrust"));
    }
    curve.time = points.iter().map(|p| p.0).collect();
    curve.thrust = points.iter().map(|p| p.1).collect();
    Ok(curve)
}

fn parse_header(line: usize, fields: &[&str]) -> Result<EngCurve, RaspError> {
    if fields.len() < 7 {
        return Err(err(
            line,
            format!(
                "the header needs 7 fields `name diameter_mm length_mm delays propellant_kg \
                 total_kg manufacturer`, got {}",
                fields.len()
            ),
        ));
    }
    let diameter_mm = number(line, "the diameter (header field 2, mm)", fields[1])?;
    let length_mm = number(line, "the length (header field 3, mm)", fields[2])?;
    let propellant_mass = number(line, "the propellant mass (header field 5, kg)", fields[4])?;
    let total_mass = number(line, "the total mass (header field 6, kg)", fields[5])?;
    if diameter_mm < 0.0 || length_mm < 0.0 {
        return Err(err(line, "the diameter and length must be >= 0 mm"));
    }
    if propellant_mass < 0.0 {
        return Err(err(
            line,
            format!("the propellant mass must be >= 0 kg, got {propellant_mass}"),
        ));
    }
    if total_mass < propellant_mass {
        return Err(err(
            line,
            format!(
                "the total mass {total_mass} kg is less than the propellant mass \
                 {propellant_mass} kg"
            ),
        ));
    }
    Ok(EngCurve {
        name: fields[0].to_string(),
        diameter_mm,
        length_mm,
        delays: fields[3].to_string(),
        propellant_mass,
        total_mass,
        manufacturer: fields[6..].join(" "),
        time: Vec::new(),
        thrust: Vec::new(),
        notes: Vec::new(),
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A small 18 mm motor in the real-world layout (comment lines, header, indented columns,
    /// implicit (0, 0), final zero point, trailing comment). The curve is made up for this test,
    /// not a manufacturer's data.
    pub(crate) const SMALL_MOTOR: &str = "\
; RTS test motor T8: 18 mm, hand-made curve (not a real product)
; impulse 9.2175 N*s, burn 1.7 s
T8-4 18 70 0-4-6 0.0110 0.0230 RTS
   0.040   2.000
   0.100  10.500
   0.180  14.000
   0.250   8.000
   0.400   5.500
   1.000   5.000
   1.500   4.800
   1.600   2.000
   1.700   0.000
;
";

    #[test]
    fn parses_a_real_world_format_curve() {
        let c = parse(SMALL_MOTOR).unwrap();
        assert_eq!(c.name, "T8-4");
        assert_eq!((c.diameter_mm, c.length_mm), (18.0, 70.0));
        assert_eq!(c.delays, "0-4-6");
        assert_eq!((c.propellant_mass, c.total_mass), (0.011, 0.023));
        assert_eq!(c.manufacturer, "RTS");
        // (0, 0) prepended: 9 data lines + 1.
        assert_eq!(c.time.len(), 10);
        assert_eq!((c.time[0], c.thrust[0]), (0.0, 0.0));
        assert_eq!((c.time[1], c.thrust[1]), (0.04, 2.0));
        assert_eq!((c.burn_time(), c.thrust[9]), (1.7, 0.0));
        assert_eq!(c.notes.len(), 1, "{:?}", c.notes);
        // Hand trapezoid sum: 0.04 + 0.375 + 0.98 + 0.77 + 1.0125 + 3.15 + 2.45 + 0.34 + 0.1.
        // The decimal times are not exact in binary: allow 1e-13 relative (a few ulps of the
        // products and sums).
        let i = c.total_impulse();
        assert!((i - 9.2175).abs() < 1e-13 * 9.2175, "impulse {i}");
    }

    #[test]
    fn keeps_a_first_point_at_zero_and_appends_a_final_zero() {
        let c = parse("M 10 20 P 0.1 0.2 X Y\n0 5\n1 5\n1.5 4\n").unwrap();
        assert_eq!(c.manufacturer, "X Y");
        assert_eq!(c.time, vec![0.0, 1.0, 1.5, 2.0]);
        assert_eq!(c.thrust, vec![5.0, 5.0, 4.0, 0.0]);
        assert_eq!(c.notes.len(), 1);
        assert!(c.notes[0].contains("appended"), "{:?}", c.notes);
        // 5 + 2.25 + 1 (the appended ramp).
        assert_eq!(c.total_impulse(), 8.25);
    }

    #[test]
    fn inline_comments_and_blank_lines() {
        let c = parse("\n\n;c\nM 10 20 0 0.1 0.2 X ; header\n\n0.5 2 ; peak\n1 0\n").unwrap();
        assert_eq!(c.time, vec![0.0, 0.5, 1.0]);
        assert_eq!(c.thrust, vec![0.0, 2.0, 0.0]);
    }

    fn error_at(text: &str, line: usize, needle: &str) {
        let e = parse(text).unwrap_err();
        assert_eq!(e.line, line, "{e}");
        assert!(e.message.contains(needle), "{e}");
    }

    #[test]
    fn errors_name_the_line() {
        error_at(";only\n\n", 3, "no header");
        error_at("M 10 20 0 0.1\n", 1, "7 fields");
        error_at("M 10 20 0 heavy 0.2 X\n0.1 1\n", 1, "propellant mass");
        error_at("M 10 20 0 0.3 0.2 X\n", 1, "less than the propellant");
        error_at("M 10 20 0 0.1 0.2 X\n", 2, "no data points");
        error_at(
            "M 10 20 0 0.1 0.2 X\n0.1 1\n0.1 2\n",
            3,
            "strictly increasing",
        );
        error_at(
            "M 10 20 0 0.1 0.2 X\n0.1 1\n0.2 -1\n",
            3,
            "thrust must be >= 0",
        );
        error_at("M 10 20 0 0.1 0.2 X\n-0.1 1\n", 2, "time must be >= 0");
        error_at("M 10 20 0 0.1 0.2 X\n0.1 1 2\n", 2, "two numbers");
        error_at("M 10 20 0 0.1 0.2 X\n0.1 abc\n", 2, "`abc`");
        error_at("M 10 20 0 0.1 0.2 X\n0.1 nan\n", 2, "finite");
        error_at(
            "M 10 20 0 0.1 0.2 X\n0.1 1\n0.2 0\nN 10 20 0 0.1 0.2 X\n",
            4,
            "second motor",
        );
        error_at("M 10 20 0 0.1 0.2 X\n0 3\n", 2, "single data point");
        error_at("M 10 20 0 0.1 0.2 X\n0.5 0\n1 0\n", 4, "no positive thrust");
    }
}
