//! The stable-ABI boundary: the only module that names `abi_stable`.
//!
//! A plugin library exports, through [`export_library!`](crate::export_library), a root module
//! with `info()` (a JSON [`LibraryInfo`]) and `create(&CreateRequest)`, plus a plain C symbol
//! `rts_plugin_api_version` that the host reads with `libloading` before abi_stable's layout
//! check, so that a version mismatch is reported in one line instead of a layout dump.
//!
//! The per-call data ([`FfiIo`]) is a handful of slices; the declaration and the library info
//! cross the boundary once, as JSON. The hot call, `derivatives`, is a bare `extern "C"`
//! function of the library and its model object ([`FfiHotEntry`], taken once per instance):
//! the host calls it directly with a frame it lays out on its stack ([`FfiFrame`], which
//! the model gets as its `Io`), the status returned in a register ([`HotCall`]).

#![allow(non_local_definitions)]

use std::ffi::{c_char, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use abi_stable::library::{lib_header_from_path, LibraryError, RootModule};
use abi_stable::sabi_types::VersionStrings;
use abi_stable::std_types::{RBox, RResult, RSlice, RSliceMut, RStr, RString};
use abi_stable::{declare_root_module_statics, package_version_strings, sabi_trait, StableAbi};

use crate::decl::Declaration;
use crate::error::{ErrorKind, ModelError};
use crate::info::LibraryInfo;
use crate::instance::{
    buffer_lengths, create_guarded, panic_message, CallResult, Guarded, Instance, StaticInstance,
};
use crate::io::{Buffers, Io};
use crate::model::{CreateContext, Library, LogLevel, LogSink, Logger};

#[doc(hidden)]
pub use abi_stable as __abi_stable;

/// Version of the [`CreateRequest`] layout (never changes: new data goes in the JSON fields).
pub const CREATE_REQUEST_VERSION: u32 = 1;

/// The slices of one call.
#[repr(C)]
#[derive(StableAbi)]
pub struct FfiIo<'a> {
    time: f64,
    stage: u32,
    inputs: RSlice<'a, f64>,
    states: RSliceMut<'a, f64>,
    outputs: RSliceMut<'a, f64>,
    derivatives: RSliceMut<'a, f64>,
}

impl<'a> FfiIo<'a> {
    fn from_buffers(b: Buffers<'a>) -> Self {
        FfiIo {
            time: b.time,
            stage: b.stage,
            inputs: RSlice::from_slice(b.inputs),
            states: RSliceMut::from_mut_slice(b.states),
            outputs: RSliceMut::from_mut_slice(b.outputs),
            derivatives: RSliceMut::from_mut_slice(b.derivatives),
        }
    }

    fn into_buffers(self) -> Buffers<'a> {
        Buffers {
            time: self.time,
            stage: self.stage,
            inputs: self.inputs.as_slice(),
            states: self.states.into_mut_slice(),
            outputs: self.outputs.into_mut_slice(),
            derivatives: self.derivatives.into_mut_slice(),
        }
    }
}

/// A [`ModelError`] on the wire.
#[repr(C)]
#[derive(StableAbi)]
pub struct FfiError {
    code: u32,
    message: RString,
}

impl From<ModelError> for FfiError {
    fn from(e: ModelError) -> Self {
        FfiError {
            code: e.kind.code(),
            message: e.message.into(),
        }
    }
}

impl From<FfiError> for ModelError {
    fn from(e: FfiError) -> Self {
        ModelError::new(ErrorKind::from_code(e.code), e.message.into_string())
    }
}

fn to_result(r: RResult<(), FfiError>) -> Result<(), ModelError> {
    r.into_result().map_err(ModelError::from)
}

fn to_ffi(r: Result<(), ModelError>) -> RResult<(), FfiError> {
    r.map_err(FfiError::from).into()
}

/// The buffers of one hot `derivatives` call as the caller (the host) lays them out: the
/// model's [`Io`](crate::io::Io) is this frame, which the library's entry hands on as it is.
/// Every pointer is non-null and aligned (dangling for an empty buffer). Each call has a
/// frame of its own, made anew by [`HotCall::call`] and never read back: whatever a model
/// does to its `Io` ends with the call.
#[repr(C)]
#[derive(StableAbi)]
pub struct FfiFrame {
    /// Simulation time, s.
    pub(crate) time: f64,
    /// The call stage, with [`TRIAL_CALL`](crate::io::TRIAL_CALL) set on a trial call.
    pub(crate) stage: u32,
    /// Gathered input values.
    pub(crate) inputs: *const f64,
    pub(crate) n_inputs: usize,
    /// The model's continuous states.
    pub(crate) states: *const f64,
    pub(crate) n_states: usize,
    /// Its outputs, contributions and event indicators.
    pub(crate) outputs: *mut f64,
    pub(crate) n_outputs: usize,
    /// Time derivatives of its states.
    pub(crate) derivatives: *mut f64,
    pub(crate) n_derivatives: usize,
}

/// The bare `derivatives` entry of an instance ([`FfiHotEntry`]): `object` the instance,
/// `frame` the call's buffers ([`HotCall::call`]); returns 0, or 1 after writing the error
/// into `error` (uninitialised until then).
pub type FfiHotFn =
    unsafe extern "C" fn(object: *const (), frame: *mut FfiFrame, error: *mut FfiError) -> u32;

/// A model's `derivatives` as a bare function of the library and the object it is called on,
/// so that the host's hot call is one indirect call into the library, the frame's address and
/// the status in registers (a trait-object method would be three: the host's, abi_stable's
/// shim and the implementation, with an `RResult` returned through memory between them).
#[repr(C)]
#[derive(StableAbi, Clone, Copy)]
pub struct FfiHotEntry {
    /// The entry: an [`FfiHotFn`], written out for the layout check.
    call: unsafe extern "C" fn(*const (), *mut FfiFrame, *mut FfiError) -> u32,
    /// The object `call` takes first: the library's model object, valid while the trait
    /// object that gave it lives.
    object: *const (),
}

/// An instance's hot `derivatives` call ([`Instance::hot_call`]): a bare function, the
/// object it is called on and the instance's declared buffer lengths, the same for statically
/// and dynamically linked models.
#[derive(Clone, Copy)]
pub struct HotCall {
    call: FfiHotFn,
    object: *const (),
    /// The declared lengths `[inputs, states, outputs]` ([`Instance::buffer_lengths`]).
    lengths: [usize; 3],
}

// SAFETY: `object` is the instance's own model object, which is `Send` (the instance, the
// only one that hands out its hot call, is); the call takes it by shared reference, as
// `Instance::derivatives` takes `&self`.
unsafe impl Send for HotCall {}

impl std::fmt::Debug for HotCall {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("HotCall")
            .field("object", &self.object)
            .field("lengths", &self.lengths)
            .finish()
    }
}

impl HotCall {
    /// The declared lengths `[inputs, states, outputs]` the call hands the model.
    pub fn lengths(&self) -> [usize; 3] {
        self.lengths
    }

    /// [`Instance::derivatives`] of the instance this came from, on bare buffers of its
    /// declared lengths ([`Instance::buffer_lengths`], checked once by the caller), without
    /// the per-call length check.
    ///
    /// # Safety
    ///
    /// Each pointer is non-null and aligned and addresses a buffer of at least its declared
    /// length (inputs, states, outputs, and the states' length for the derivatives), valid
    /// for the call; the writable ones do not overlap each other or the inputs; and the
    /// instance is alive and has not moved since [`Instance::hot_call`] gave this.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub unsafe fn call(
        &self,
        time: f64,
        stage: u32,
        inputs: *const f64,
        states: *mut f64,
        outputs: *mut f64,
        derivatives: *mut f64,
    ) -> CallResult {
        let [n_inputs, n_states, n_outputs] = self.lengths;
        let mut frame = FfiFrame {
            time,
            stage,
            inputs,
            n_inputs,
            states,
            n_states,
            outputs,
            n_outputs,
            derivatives,
            n_derivatives: n_states,
        };
        let mut error = std::mem::MaybeUninit::<FfiError>::uninit();
        // SAFETY: the frame is the caller's buffers at their declared lengths (the caller's
        // contract), the entry the instance's.
        let status = unsafe { (self.call)(self.object, &mut frame, error.as_mut_ptr()) };
        if status == 0 {
            return Ok(());
        }
        // SAFETY: the entry writes `error` before it returns status 1.
        Err(unsafe { status_error(status, &error) })
    }

    /// The hot call of a statically linked instance (valid while it does not move).
    pub(crate) fn of_static(instance: &StaticInstance) -> HotCall {
        HotCall {
            call: hot_call_of::<StaticInstance>,
            object: instance as *const StaticInstance as *const (),
            lengths: instance.buffer_lengths(),
        }
    }
}

/// The error of a hot entry's nonzero `status`: the entry's own (`error`) for 1.
///
/// # Safety
///
/// With status 1, `error` was written by the entry.
#[cold]
#[inline(never)]
unsafe fn status_error(status: u32, error: &std::mem::MaybeUninit<FfiError>) -> Box<ModelError> {
    if status == 1 {
        // SAFETY: the caller's contract; the entry's error is moved out once, never dropped
        // in place (`MaybeUninit` does not drop it).
        return Box::new(ModelError::from(unsafe { error.assume_init_read() }));
    }
    Box::new(ModelError::model(format!(
        "the plugin's derivatives entry returned status {status} (0 or 1 expected)"
    )))
}

/// Write `r`'s error, if any, into `error`: the status of an [`FfiHotFn`].
///
/// # Safety
///
/// `error` is valid for a write.
#[inline(always)]
unsafe fn hot_status(r: CallResult, error: *mut FfiError) -> u32 {
    match r {
        Ok(()) => 0,
        // SAFETY: the caller's contract.
        Err(e) => unsafe { write_error(e, error) },
    }
}

/// Write `e` into `error` and return status 1 (out of the hot entry's line).
///
/// # Safety
///
/// `error` is valid for a write.
#[cold]
#[inline(never)]
// Boxed as the hot path holds it: one word in a register, unboxed here off that path.
#[allow(clippy::boxed_local)]
unsafe fn write_error(e: Box<ModelError>, error: *mut FfiError) -> u32 {
    // SAFETY: the caller's contract.
    unsafe { error.write(FfiError::from(*e)) };
    1
}

/// An object a hot entry is made of: a guarded model.
pub(crate) trait HotTarget {
    /// Whether the object lives in a plugin library, where every panic is a guarded call's
    /// ([`crate::panic_hook`]): its calls need not be marked as model code.
    const IN_LIBRARY: bool;
    /// The model behind its guard.
    fn guarded(&self) -> &Guarded;
}

impl HotTarget for PluginModel {
    // Made only by `__create`, which installs the library's panic hook first.
    const IN_LIBRARY: bool = true;
    fn guarded(&self) -> &Guarded {
        &self.guarded
    }
}

/// The [`FfiHotFn`] of a `T` (a plugin library's model object, or a statically linked
/// instance).
unsafe extern "C" fn hot_call_of<T: HotTarget>(
    object: *const (),
    frame: *mut FfiFrame,
    error: *mut FfiError,
) -> u32 {
    // SAFETY: `object` is the `T` the entry was made of, alive and not moved since, and
    // `frame` the call's buffers, valid for it and accessed through nothing else during it
    // (the host's contract, `HotCall::call`).
    unsafe {
        let target = &*(object as *const T);
        let r = target
            .guarded()
            .derivatives_io(T::IN_LIBRARY, Io::from_frame(&mut *frame));
        hot_status(r, error)
    }
}

/// What the host asks a library to create. A plain struct passed by reference: never add
/// fields; put new data in `parameters_json` or `extension_json`.
#[repr(C)]
#[derive(StableAbi)]
pub struct CreateRequest<'a> {
    /// [`CREATE_REQUEST_VERSION`] of the host.
    pub request_version: u32,
    /// rts-plugin-api version of the host.
    pub host_api_version: RStr<'a>,
    /// Model kind.
    pub kind: RStr<'a>,
    /// Instance name.
    pub instance: RStr<'a>,
    /// Body name.
    pub body: RStr<'a>,
    /// The instance's parameters as a JSON object.
    pub parameters_json: RStr<'a>,
    /// The host's log function: `(log_context, level, instance, message)`.
    pub log: extern "C" fn(usize, u32, RStr<'_>, RStr<'_>),
    /// Opaque context passed back to `log`; valid while the created instance lives.
    pub log_context: usize,
    /// Further data as a JSON object: `base_dir`, the flight-model file's folder (a host
    /// that does not send it makes relative paths resolve against the current folder).
    pub extension_json: RStr<'a>,
}

/// A created instance and its declaration (JSON).
#[repr(C)]
#[derive(StableAbi)]
pub struct FfiCreated {
    model: FfiModelBox,
    declaration_json: RString,
}

/// The stable-ABI model object.
#[sabi_trait]
pub trait FfiModel: Send {
    /// See `Model::initialise`.
    fn initialise(&mut self, io: FfiIo<'_>) -> RResult<(), FfiError>;
    /// `Model::derivatives`, the hot call of every evaluation, as a bare function
    /// ([`FfiHotEntry`]; its buffers go as the host's [`FfiFrame`]).
    fn hot_entry(&self) -> FfiHotEntry;
    /// See `Model::discrete_update`.
    fn discrete_update(&mut self, io: FfiIo<'_>) -> RResult<(), FfiError>;
    /// See `Model::step_accepted`.
    fn step_accepted(&mut self, io: FfiIo<'_>) -> RResult<(), FfiError>;
    /// See `Model::on_event`.
    #[sabi(last_prefix_field)]
    fn on_event(&mut self, event: RStr<'_>, io: FfiIo<'_>) -> RResult<(), FfiError>;
}

type FfiModelBox = FfiModel_TO<'static, RBox<()>>;

struct PluginModel {
    guarded: Guarded,
}

impl FfiModel for PluginModel {
    fn initialise(&mut self, io: FfiIo<'_>) -> RResult<(), FfiError> {
        to_ffi(self.guarded.initialise(io.into_buffers()))
    }
    fn discrete_update(&mut self, io: FfiIo<'_>) -> RResult<(), FfiError> {
        to_ffi(self.guarded.discrete_update(io.into_buffers()))
    }
    fn step_accepted(&mut self, io: FfiIo<'_>) -> RResult<(), FfiError> {
        to_ffi(self.guarded.step_accepted(io.into_buffers()))
    }
    fn on_event(&mut self, event: RStr<'_>, io: FfiIo<'_>) -> RResult<(), FfiError> {
        to_ffi(self.guarded.on_event(event.as_str(), io.into_buffers()))
    }
    fn hot_entry(&self) -> FfiHotEntry {
        FfiHotEntry {
            call: hot_call_of::<PluginModel>,
            object: self as *const PluginModel as *const (),
        }
    }
}

/// The root module every plugin library exports.
#[repr(C)]
#[derive(StableAbi)]
#[sabi(kind(Prefix(prefix_ref = PluginRootRef)))]
#[sabi(missing_field(option))]
pub struct PluginRoot {
    /// The library's [`LibraryInfo`] as JSON.
    pub info: extern "C" fn() -> RString,
    /// Create a model instance.
    #[sabi(last_prefix_field)]
    pub create: extern "C" fn(&CreateRequest<'_>) -> RResult<FfiCreated, FfiError>,
}

impl RootModule for PluginRootRef {
    declare_root_module_statics! {PluginRootRef}
    const BASE_NAME: &'static str = "rts_plugin";
    const NAME: &'static str = "rts_plugin";
    const VERSION_STRINGS: VersionStrings = package_version_strings!();
}

/// Plugin side of `info()`; called by the code [`export_library!`](crate::export_library)
/// generates.
#[doc(hidden)]
pub fn __info(library: &Library, unwinding: bool) -> RString {
    crate::panic_hook::install_for_library();
    let info = catch_unwind(AssertUnwindSafe(|| {
        serde_json::to_string(&LibraryInfo::of(library, unwinding))
            .unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
    }));
    info.unwrap_or_else(|payload| {
        serde_json::json!({
            "error": format!(
                "panicked while describing the library: {}",
                panic_message(payload.as_ref())
            )
        })
        .to_string()
    })
    .into()
}

/// Plugin side of `create()`; called by the code [`export_library!`](crate::export_library)
/// generates. Never panics: a panic in the model's constructor becomes an error.
#[doc(hidden)]
pub fn __create(library: &Library, req: &CreateRequest<'_>) -> RResult<FfiCreated, FfiError> {
    crate::panic_hook::install_for_library();
    catch_unwind(AssertUnwindSafe(|| create_plugin_model(library, req)))
        .unwrap_or_else(|payload| {
            Err(ModelError::new(
                ErrorKind::Panicked,
                format!(
                    "panicked while creating the instance: {}",
                    panic_message(payload.as_ref())
                ),
            ))
        })
        .map_err(FfiError::from)
        .into()
}

fn create_plugin_model(
    library: &Library,
    req: &CreateRequest<'_>,
) -> Result<FfiCreated, ModelError> {
    if req.request_version != CREATE_REQUEST_VERSION {
        return Err(ModelError::model(format!(
            "create request version {} not understood (this library reads version {})",
            req.request_version, CREATE_REQUEST_VERSION
        )));
    }
    let params: serde_json::Value = serde_json::from_str(req.parameters_json.as_str())
        .map_err(|e| ModelError::parameter(format!("parameters are not JSON: {e}")))?;
    let log = req.log;
    let context = req.log_context;
    let sink: LogSink = Arc::new(move |level: LogLevel, instance: &str, message: &str| {
        log(
            context,
            level as u32,
            RStr::from(instance),
            RStr::from(message),
        );
    });
    let extension: serde_json::Value = serde_json::from_str(req.extension_json.as_str())
        .map_err(|e| ModelError::model(format!("extension data is not JSON: {e}")))?;
    let base_dir = PathBuf::from(
        extension
            .get("base_dir")
            .and_then(serde_json::Value::as_str)
            .unwrap_or("."),
    );
    let ctx = CreateContext {
        kind: req.kind.as_str(),
        instance: req.instance.as_str(),
        body: req.body.as_str(),
        params: &params,
        base_dir: &base_dir,
        logger: Logger::new(req.instance.as_str(), sink),
    };
    let (guarded, decl) = create_guarded(library, &ctx)?;
    let declaration_json = serde_json::to_string(&decl)
        .map_err(|e| ModelError::model(format!("declaration not serialisable: {e}")))?;
    Ok(FfiCreated {
        model: FfiModel_TO::from_value(PluginModel { guarded }, abi_stable::sabi_trait::TD_Opaque),
        declaration_json: declaration_json.into(),
    })
}

/// Generate the exports of a plugin library (cdylib) from a [`Library`] static.
///
/// ```ignore
/// rts_plugin_api::export_library!(my_models::LIBRARY);
/// ```
///
/// The cdylib crate must depend on `abi_stable` (the root-module attribute names it).
#[macro_export]
macro_rules! export_library {
    ($library:path) => {
        /// The rts-plugin-api version this library was built against, NUL-terminated.
        #[no_mangle]
        pub extern "C" fn rts_plugin_api_version() -> *const ::std::ffi::c_char {
            $crate::API_VERSION_C.as_ptr() as *const ::std::ffi::c_char
        }

        extern "C" fn __rts_info() -> $crate::ffi::__abi_stable::std_types::RString {
            $crate::ffi::__info(&$library, cfg!(panic = "unwind"))
        }

        extern "C" fn __rts_create(
            req: &$crate::ffi::CreateRequest<'_>,
        ) -> $crate::ffi::__abi_stable::std_types::RResult<
            $crate::ffi::FfiCreated,
            $crate::ffi::FfiError,
        > {
            $crate::ffi::__create(&$library, req)
        }

        /// Heap allocations of the calling thread inside this library, `u64::MAX` unless it
        /// was built with rts-plugin-api's `count-allocations` feature.
        #[no_mangle]
        pub extern "C" fn rts_plugin_allocations() -> u64 {
            $crate::alloc_count::plugin_allocations()
        }

        /// The abi_stable root module of this library.
        #[$crate::ffi::__abi_stable::export_root_module]
        pub fn __rts_root_module() -> $crate::ffi::PluginRootRef {
            use $crate::ffi::__abi_stable::prefix_type::PrefixTypeTrait;
            $crate::ffi::PluginRoot {
                info: __rts_info,
                create: __rts_create,
            }
            .leak_into_prefix()
        }
    };
}

/// Why a plugin library could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The file could not be opened as a dynamic library.
    #[error("cannot open plugin library {path}: {message}")]
    Open {
        /// The library file.
        path: PathBuf,
        /// The loader's message.
        message: String,
    },
    /// The file is a dynamic library but not an rts plugin.
    #[error("{path} is not an rts plugin library (no `rts_plugin_api_version` symbol)")]
    NotAPlugin {
        /// The library file.
        path: PathBuf,
    },
    /// Built against an incompatible plugin-api.
    #[error(
        "plugin library {path} was built against rts-plugin-api {plugin}, but this host uses \
         {host}: rebuild the plugin against rts-plugin-api {host}"
    )]
    VersionMismatch {
        /// The library file.
        path: PathBuf,
        /// The plugin's plugin-api version.
        plugin: String,
        /// The host's plugin-api version.
        host: String,
    },
    /// abi_stable's checks failed (the full report is in `report`).
    #[error("plugin library {path} failed the ABI check: {summary} (full report: {})", report.display())]
    Abi {
        /// The library file.
        path: PathBuf,
        /// First line of abi_stable's message.
        summary: String,
        /// File holding abi_stable's full report.
        report: PathBuf,
    },
    /// Built with `panic = "abort"`: a panic would end the host and lose buffered output.
    #[error(
        "plugin library {path} was built with panic = \"abort\"; rebuild it with panic = \"unwind\""
    )]
    AbortingPanics {
        /// The library file.
        path: PathBuf,
    },
    /// `info()` did not return a valid description.
    #[error("plugin library {path} returned an invalid info(): {message}")]
    Info {
        /// The library file.
        path: PathBuf,
        /// What was wrong.
        message: String,
    },
}

/// Whether two plugin-api versions are compatible: same major, and same minor while the
/// major is 0 (semver).
pub fn api_versions_compatible(a: &str, b: &str) -> bool {
    let parse = |v: &str| -> Option<(u64, u64)> {
        let mut it = v.split('.');
        Some((it.next()?.parse().ok()?, it.next()?.parse().ok()?))
    };
    match (parse(a), parse(b)) {
        (Some((ma, na)), Some((mb, nb))) => ma == mb && (ma > 0 || na == nb),
        _ => a == b,
    }
}

/// The calling thread's heap allocations inside the plugin library at `path` so far (see
/// [`crate::alloc_count`]): `None` when the library does not count (built without the
/// `count-allocations` feature, or before the export existed).
pub fn read_plugin_allocations(path: &Path) -> Result<Option<u64>, LoadError> {
    // SAFETY: as in `read_api_version`; a library already loaded is not opened again.
    let lib = unsafe { libloading::Library::new(path) }.map_err(|e| LoadError::Open {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    // SAFETY: the symbol, when present, is the `extern "C" fn() -> u64` that
    // `export_library!` generates.
    let count = unsafe {
        lib.get::<extern "C" fn() -> u64>(b"rts_plugin_allocations\0")
            .ok()
            .map(|f| f())
    };
    std::mem::forget(lib);
    Ok(count.filter(|&n| n != u64::MAX))
}

/// Read the plugin-api version a library was built against, without abi_stable.
pub fn read_api_version(path: &Path) -> Result<String, LoadError> {
    // SAFETY: opening a library runs its initialisers; a file on the plugin path is trusted
    // code by definition.
    let lib = unsafe { libloading::Library::new(path) }.map_err(|e| LoadError::Open {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    // SAFETY: the symbol, when present, is the `extern "C" fn() -> *const c_char` that
    // `export_library!` generates, returning a static NUL-terminated string.
    let version = unsafe {
        let f = lib
            .get::<extern "C" fn() -> *const c_char>(b"rts_plugin_api_version\0")
            .map_err(|_| LoadError::NotAPlugin {
                path: path.to_path_buf(),
            })?;
        CStr::from_ptr(f()).to_string_lossy().into_owned()
    };
    // Libraries are never unloaded (abi_stable cannot unload them either).
    std::mem::forget(lib);
    Ok(version)
}

/// A loaded plugin library.
pub struct DynLibrary {
    path: PathBuf,
    info: LibraryInfo,
    root: PluginRootRef,
}

impl DynLibrary {
    /// Load the library at `path`: check its plugin-api version, then abi_stable's version
    /// and layout checks, then its `info()`.
    pub fn load(path: &Path) -> Result<Self, LoadError> {
        let plugin_version = read_api_version(path)?;
        if !api_versions_compatible(&plugin_version, crate::API_VERSION) {
            return Err(LoadError::VersionMismatch {
                path: path.to_path_buf(),
                plugin: plugin_version,
                host: crate::API_VERSION.to_string(),
            });
        }
        let root = lib_header_from_path(path)
            .and_then(|h| h.init_root_module::<PluginRootRef>())
            .map_err(|e| abi_error(path, e))?;
        let json = (root.info())().into_string();
        let info: LibraryInfo = serde_json::from_str(&json).map_err(|e| LoadError::Info {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        if !info.unwinding {
            return Err(LoadError::AbortingPanics {
                path: path.to_path_buf(),
            });
        }
        Ok(DynLibrary {
            path: path.to_path_buf(),
            info,
            root,
        })
    }

    /// The file it was loaded from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Its self-description.
    pub fn info(&self) -> &LibraryInfo {
        &self.info
    }

    /// Create an instance of `kind`; relative data-file paths in its parameters resolve
    /// against `base_dir`.
    pub fn create(
        &self,
        kind: &str,
        instance: &str,
        body: &str,
        parameters: &serde_json::Value,
        base_dir: &Path,
        log: LogSink,
    ) -> Result<DynInstance, ModelError> {
        let params = parameters.to_string();
        let extension = serde_json::json!({ "base_dir": base_dir.to_string_lossy() }).to_string();
        let log_box: Box<LogSink> = Box::new(log);
        let req = CreateRequest {
            request_version: CREATE_REQUEST_VERSION,
            host_api_version: RStr::from(crate::API_VERSION),
            kind: RStr::from(kind),
            instance: RStr::from(instance),
            body: RStr::from(body),
            parameters_json: RStr::from(params.as_str()),
            log: host_log,
            log_context: &*log_box as *const LogSink as usize,
            extension_json: RStr::from(extension.as_str()),
        };
        let created = (self.root.create())(&req)
            .into_result()
            .map_err(ModelError::from)?;
        let declaration: Declaration = serde_json::from_str(created.declaration_json.as_str())
            .map_err(|e| ModelError::model(format!("invalid declaration from plugin: {e}")))?;
        let entry = created.model.hot_entry();
        let hot = HotCall {
            call: entry.call,
            object: entry.object,
            lengths: buffer_lengths(&declaration),
        };
        Ok(DynInstance {
            model: created.model,
            hot,
            declaration,
            _log: log_box,
        })
    }
}

extern "C" fn host_log(context: usize, level: u32, instance: RStr<'_>, message: RStr<'_>) {
    // SAFETY: `context` is the address of the `LogSink` boxed in the `DynInstance` that owns
    // the model calling us; the box outlives the model (field order in `DynInstance`).
    let sink = unsafe { &*(context as *const LogSink) };
    sink(
        LogLevel::from_code(level),
        instance.as_str(),
        message.as_str(),
    );
}

fn abi_error(path: &Path, e: LibraryError) -> LoadError {
    let full = e.to_string();
    let summary = full.lines().next().unwrap_or("").trim().to_string();
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let report = std::env::temp_dir().join(format!("rts-abi-report-{stem}.txt"));
    let _ = std::fs::write(&report, &full);
    LoadError::Abi {
        path: path.to_path_buf(),
        summary,
        report,
    }
}

/// A model instance living in a plugin library.
pub struct DynInstance {
    // Dropped before `_log`, which it may call.
    model: FfiModelBox,
    /// The model's bare `derivatives` entry, with the declared buffer lengths; its object
    /// lives in `model`.
    hot: HotCall,
    declaration: Declaration,
    _log: Box<LogSink>,
}

impl Instance for DynInstance {
    fn declaration(&self) -> &Declaration {
        &self.declaration
    }
    fn initialise(&mut self, b: Buffers<'_>) -> Result<(), ModelError> {
        to_result(self.model.initialise(FfiIo::from_buffers(b)))
    }
    fn buffer_lengths(&self) -> [usize; 3] {
        self.hot.lengths()
    }
    fn hot_call(&self) -> HotCall {
        self.hot
    }
    fn discrete_update(&mut self, b: Buffers<'_>) -> Result<(), ModelError> {
        to_result(self.model.discrete_update(FfiIo::from_buffers(b)))
    }
    fn step_accepted(&mut self, b: Buffers<'_>) -> Result<(), ModelError> {
        to_result(self.model.step_accepted(FfiIo::from_buffers(b)))
    }
    fn on_event(&mut self, event: &str, b: Buffers<'_>) -> Result<(), ModelError> {
        to_result(
            self.model
                .on_event(RStr::from(event), FfiIo::from_buffers(b)),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn version_compatibility_follows_semver() {
        assert!(api_versions_compatible("0.1.0", "0.1.7"));
        assert!(!api_versions_compatible("0.1.0", "0.2.0"));
        assert!(api_versions_compatible("1.2.0", "1.5.3"));
        assert!(!api_versions_compatible("1.2.0", "2.0.0"));
        assert!(!api_versions_compatible("junk", "0.1.0"));
    }

    /// A hot entry that returns the status in `object` (an address of a `u32`), writing an
    /// error first when it is 1.
    unsafe extern "C" fn entry_of_status(
        object: *const (),
        _frame: *mut FfiFrame,
        error: *mut FfiError,
    ) -> u32 {
        // SAFETY: the tests' `object` is a `u32`, `error` valid for a write.
        unsafe {
            let status = *(object as *const u32);
            if status == 1 {
                error.write(ModelError::domain("below the floor").into());
            }
            status
        }
    }

    fn hot_call_with_status(status: u32) -> CallResult {
        let call = HotCall {
            call: entry_of_status,
            object: &status as *const u32 as *const (),
            lengths: [0; 3],
        };
        let mut none = [0.0; 0];
        let p = none.as_mut_ptr();
        // SAFETY: the entry reads only `object`, alive for the call.
        unsafe { call.call(0.0, 0, p, p, p, p) }
    }

    /// A hot entry that sums what its model sees into its outputs: time, stage, trial flag,
    /// the lengths of its four buffers and the sum of its inputs and states.
    unsafe extern "C" fn entry_reporting_its_view(
        _object: *const (),
        frame: *mut FfiFrame,
        _error: *mut FfiError,
    ) -> u32 {
        // SAFETY: the test's frame, made by `HotCall::call` from live buffers.
        let io = unsafe { Io::from_frame(&mut *frame) };
        let seen = [
            io.time(),
            io.stage() as f64,
            io.trial() as u8 as f64,
            io.inputs().len() as f64,
            io.states().len() as f64,
            io.outputs().len() as f64,
            io.derivatives_mut().len() as f64,
            io.inputs().iter().chain(io.states()).sum(),
        ];
        io.outputs_mut().copy_from_slice(&seen);
        io.derivatives_mut().fill(-1.0);
        0
    }

    #[test]
    fn a_hot_call_hands_its_buffers_to_the_model_at_the_declared_lengths() {
        let call = HotCall {
            call: entry_reporting_its_view,
            object: std::ptr::null(),
            lengths: [3, 2, 8],
        };
        // Longer buffers than declared: the model sees the declared lengths only.
        let inputs = [1.0, 2.0, 4.0, 1e3];
        let (mut states, mut outputs, mut derivatives) = ([8.0, 16.0, 1e3], [0.0; 9], [0.0; 3]);
        // SAFETY: every buffer at least its declared length, live and disjoint.
        let r = unsafe {
            call.call(
                2.5,
                1 | crate::io::TRIAL_CALL,
                inputs.as_ptr(),
                states.as_mut_ptr(),
                outputs.as_mut_ptr(),
                derivatives.as_mut_ptr(),
            )
        };
        assert!(r.is_ok());
        assert_eq!(outputs, [2.5, 1.0, 1.0, 3.0, 2.0, 8.0, 2.0, 31.0, 0.0]);
        assert_eq!(derivatives, [-1.0, -1.0, 0.0]);
    }

    #[test]
    fn a_hot_call_returns_its_entrys_status_as_a_result() {
        assert!(hot_call_with_status(0).is_ok());
        let e = hot_call_with_status(1).unwrap_err();
        assert_eq!(
            (e.kind, e.message.as_str()),
            (ErrorKind::Domain, "below the floor")
        );
        let e = hot_call_with_status(7).unwrap_err();
        assert_eq!(
            (e.kind, e.message.as_str()),
            (
                ErrorKind::Model,
                "the plugin's derivatives entry returned status 7 (0 or 1 expected)"
            )
        );
    }
}
