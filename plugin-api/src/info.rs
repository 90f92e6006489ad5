//! What a plugin library says about itself (`info()`), as the host reads it.

use serde::{Deserialize, Serialize};

use crate::model::Library;

/// A parameter of a model kind.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ParamInfo {
    /// Key in the `params` object.
    pub name: String,
    /// Unit.
    pub unit: String,
    /// What it is, with its default.
    pub doc: String,
}

/// A model kind of a library.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct KindSummary {
    /// Kind name.
    pub name: String,
    /// What it computes.
    pub doc: String,
    /// Its parameters.
    pub params: Vec<ParamInfo>,
    /// A valid `params` object (JSON) to create an example instance.
    pub example_params: String,
}

/// A library's self-description.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LibraryInfo {
    /// Library name.
    pub library: String,
    /// Library version.
    pub library_version: String,
    /// Version of rts-plugin-api the library was built against.
    pub api_version: String,
    /// Whether the library was built with unwinding panics (required).
    pub unwinding: bool,
    /// The model kinds it provides.
    pub kinds: Vec<KindSummary>,
}

impl LibraryInfo {
    /// The description of a library linked into this binary.
    pub fn of(library: &Library, unwinding: bool) -> Self {
        LibraryInfo {
            library: library.name.to_string(),
            library_version: library.version.to_string(),
            api_version: crate::API_VERSION.to_string(),
            unwinding,
            kinds: library
                .kinds
                .iter()
                .map(|k| KindSummary {
                    name: k.name.to_string(),
                    doc: k.doc.to_string(),
                    example_params: k.example_params.to_string(),
                    params: k
                        .params
                        .iter()
                        .map(|p| ParamInfo {
                            name: p.name.to_string(),
                            unit: p.unit.to_string(),
                            doc: p.doc.to_string(),
                        })
                        .collect(),
                })
                .collect(),
        }
    }
}
