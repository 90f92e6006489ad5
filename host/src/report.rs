//! Human-readable descriptions of a wired flight model: `rts validate`, `rts graph`,
//! `rts plugins`.

use std::fmt::Write;

use rts_plugin_api::PortRole;

use crate::loader::LoadedLibrary;
use crate::run::Prepared;
use crate::wiring::{Body, Node, Producer};

fn node_label(body: &Body, n: Node) -> String {
    match n {
        Node::Sum(a) => body.accumulators[a].name.clone(),
        Node::Call(i, s) if body.layouts[i].stages > 1 => {
            format!("{}[stage {s}]", body.layouts[i].name)
        }
        Node::Call(i, _) => body.layouts[i].name.clone(),
    }
}

/// The libraries loaded, one line each.
pub fn libraries(p: &Prepared) -> String {
    let mut s = String::new();
    for l in p.registry.libraries() {
        let i = l.info();
        let _ = writeln!(
            s,
            "library {} {} (plugin-api {}) from {}",
            i.library,
            i.library_version,
            i.api_version,
            l.path()
                .map(|p| p.display().to_string())
                .unwrap_or_else(|| "(linked statically)".to_string())
        );
    }
    s
}

/// What `rts validate` prints: call order per phase and every default connection.
pub fn validation(p: &Prepared) -> String {
    let mut s = libraries(p);
    for (body, _) in &p.bodies {
        let _ = writeln!(s, "body {}: {} states", body.name, body.n_states);
        for l in &body.layouts {
            let _ = writeln!(
                s,
                "  model {} (kind {}): {} inputs, {} outputs, {} states, {} stage(s)",
                l.name,
                l.kind,
                l.inputs.len(),
                l.decl
                    .ports
                    .iter()
                    .filter(|p| matches!(
                        p.role,
                        PortRole::Output
                            | PortRole::Contribution
                            | PortRole::Event
                            | PortRole::Breakpoint
                    ))
                    .count(),
                l.decl
                    .ports
                    .iter()
                    .filter(|p| p.role == PortRole::State)
                    .count(),
                l.stages
            );
        }
        for a in &body.accumulators {
            let contributors: Vec<&str> = a
                .contributors
                .iter()
                .map(|(i, _)| body.layouts[*i].name.as_str())
                .collect();
            let _ = writeln!(
                s,
                "  {} = sum of [{}]{}",
                a.name,
                contributors.join(", "),
                if contributors.is_empty() {
                    " (no contributors: zero)"
                } else {
                    ""
                }
            );
        }
        for ph in &body.phases {
            let order: Vec<String> = ph.order.iter().map(|&n| node_label(body, n)).collect();
            let _ = writeln!(s, "  phase {}: call order {}", ph.name, order.join(" -> "));
        }
        for c in &body.default_connections {
            let _ = writeln!(
                s,
                "  default connection [{}] {} <- {}",
                c.phase, c.input, c.source
            );
        }
    }
    s
}

/// What `rts graph` prints: slots of every variable and the order of every phase.
pub fn graph_text(p: &Prepared) -> String {
    let mut s = String::new();
    for (body, _) in &p.bodies {
        let _ = writeln!(s, "body {} (store of {} values)", body.name, body.store_len);
        for v in &body.variables {
            let writer = match v.producer {
                Producer::Host => "host".to_string(),
                Producer::Output(i) => format!("output of {}", body.layouts[i].name),
                Producer::State(i) => format!("state of {}", body.layouts[i].name),
                Producer::Sum(_) => "accumulator".to_string(),
                Producer::Inherited(_) => "copied at the separation".to_string(),
            };
            let _ = writeln!(
                s,
                "  slot {:>4}..{:<4} {} [{}] ({}, {}): {}",
                v.slot,
                v.slot + v.size,
                v.name,
                v.unit,
                v.frame,
                writer,
                v.doc
            );
        }
        for ph in &body.phases {
            let order: Vec<String> = ph.order.iter().map(|&n| node_label(body, n)).collect();
            let _ = writeln!(s, "  phase {}: {}", ph.name, order.join(" -> "));
        }
    }
    s
}

/// The dependency graph in Graphviz DOT: one node per model call stage and accumulator, one
/// edge per variable read (first phase's connections; state reads draw dashed).
pub fn graph_dot(p: &Prepared) -> String {
    let mut s = String::from("digraph rts {\n  rankdir=LR;\n");
    for (body, _) in &p.bodies {
        let Some(ph) = body.phases.first() else {
            continue;
        };
        let _ = writeln!(
            s,
            "  subgraph \"cluster_{}\" {{\n    label=\"{}\";",
            body.name, body.name
        );
        for &n in &ph.order {
            let _ = writeln!(s, "    \"{}/{}\";", body.name, node_label(body, n));
        }
        for (i, l) in body.layouts.iter().enumerate() {
            if !ph.enabled[i] {
                continue;
            }
            for ip in &l.inputs {
                let Some(&slot) = ph.gather[i].get(ip.offset) else {
                    continue;
                };
                let Some(v) = body.variables.iter().find(|v| v.slot == slot as usize) else {
                    continue;
                };
                let (from, style) = match v.producer {
                    Producer::Output(j) => (
                        node_label(body, Node::Call(j, v.stage.min(body.layouts[j].stages - 1))),
                        "solid",
                    ),
                    Producer::State(j) => (node_label(body, Node::Call(j, 0)), "dashed"),
                    Producer::Sum(a) => (body.accumulators[a].name.clone(), "solid"),
                    Producer::Host => continue,
                    Producer::Inherited(_) => {
                        // `<body>.<instance>.<port>`: an edge from the other body's model.
                        let mut parts = v.name.splitn(3, '.');
                        let (Some(other), Some(model)) = (parts.next(), parts.next()) else {
                            continue;
                        };
                        let to = node_label(body, Node::Call(i, ip.stage.min(l.stages - 1)));
                        let _ = writeln!(
                            s,
                            "    \"{other}/{model}\" -> \"{}/{to}\" [label=\"{}\", style=dotted];",
                            body.name, v.port
                        );
                        continue;
                    }
                };
                let to = node_label(body, Node::Call(i, ip.stage.min(l.stages - 1)));
                let _ = writeln!(
                    s,
                    "    \"{b}/{from}\" -> \"{b}/{to}\" [label=\"{}\", style={style}];",
                    v.port,
                    b = body.name
                );
            }
        }
        for (a, acc) in body.accumulators.iter().enumerate() {
            for (j, _) in &acc.contributors {
                let _ = writeln!(
                    s,
                    "    \"{b}/{}\" -> \"{b}/{}\";",
                    body.layouts[*j].name,
                    node_label(body, Node::Sum(a)),
                    b = body.name
                );
            }
        }
        s.push_str("  }\n");
    }
    s.push_str("}\n");
    s
}

/// What `rts plugins` prints for one library: kinds, parameters and the ports of an example
/// instance.
pub fn library_description(l: &LoadedLibrary) -> String {
    let i = l.info();
    let mut s = format!(
        "{} {} (plugin-api {}){}\n",
        i.library,
        i.library_version,
        i.api_version,
        l.path()
            .map(|p| format!(" at {}", p.display()))
            .unwrap_or_default()
    );
    for k in &i.kinds {
        let _ = writeln!(s, "  kind {}: {}", k.name, k.doc);
        for p in &k.params {
            let _ = writeln!(s, "    param {} [{}]: {}", p.name, p.unit, p.doc);
        }
        let params: serde_json::Value =
            serde_json::from_str(&k.example_params).unwrap_or(serde_json::Value::Null);
        match l.create(
            &k.name,
            "example",
            "vehicle",
            &params,
            std::path::Path::new("."),
            std::sync::Arc::new(|_, _, _| {}),
        ) {
            Ok(inst) => {
                for p in &inst.declaration().ports {
                    let _ = writeln!(
                        s,
                        "    {:?} {} ({} x [{}], frame {}{}): {}",
                        p.role,
                        p.name,
                        p.size,
                        p.unit,
                        p.frame,
                        if p.stage > 0 {
                            format!(", stage {}", p.stage)
                        } else {
                            String::new()
                        },
                        p.doc
                    )
                    .map(|_| ());
                }
            }
            Err(e) => {
                let _ = writeln!(
                    s,
                    "    (ports not listed: example parameters rejected: {e})"
                );
            }
        }
    }
    s
}
