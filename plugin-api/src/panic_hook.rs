//! A panic hook that records where a model panicked instead of printing a trace.
//!
//! Each plugin library carries its own copy of std and therefore of this hook; the location is
//! attached to the `Panicked` error the host reports. Panics outside model calls keep the
//! previous hook's behaviour. In a plugin library every call from the host runs under a
//! panic guard (the model calls, `create` and `info`), so there every panic is a model's and
//! no per-call flag is needed ([`install_for_library`]). Not guarded there, and so recorded
//! instead of printed: a panic on a thread a model spawns itself, and one in a model's `Drop`
//! (which aborts the process at the library boundary). Models linked into the host binary
//! mark their calls with a thread-local flag.

use std::cell::Cell;
use std::cell::RefCell;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Once;

thread_local! {
    static LOCATION: RefCell<Option<String>> = const { RefCell::new(None) };
    static IN_MODEL: Cell<bool> = const { Cell::new(false) };
}

static INSTALL: Once = Once::new();

/// This copy of std is a plugin library's: every panic in it is in code the host called
/// under a guard.
static LIBRARY: AtomicBool = AtomicBool::new(false);

/// Install the hook once for this copy of std, in a plugin library: called by the library's
/// `create` and `info` (the code [`export_library!`](crate::export_library) generates), which
/// the host calls before any model call.
pub(crate) fn install_for_library() {
    LIBRARY.store(true, Ordering::Relaxed);
    install();
}

/// Install the hook once for this copy of std.
pub(crate) fn install() {
    INSTALL.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if LIBRARY.load(Ordering::Relaxed) || IN_MODEL.with(Cell::get) {
                let loc = info
                    .location()
                    .map(|l| format!("{}:{}", l.file(), l.line()));
                LOCATION.with(|cell| *cell.borrow_mut() = loc);
            } else {
                previous(info);
            }
        }));
    });
}

/// Run `f` as model code: a panic inside it is recorded, not printed.
#[inline]
pub(crate) fn in_model<R>(f: impl FnOnce() -> R) -> R {
    if LIBRARY.load(Ordering::Relaxed) {
        return f();
    }
    IN_MODEL.with(|m| {
        let outer = m.replace(true);
        let r = f();
        m.set(outer);
        r
    })
}

/// The location of the last panic on this thread, if the hook saw one.
pub(crate) fn take_location() -> Option<String> {
    LOCATION.with(|cell| cell.borrow_mut().take())
}
