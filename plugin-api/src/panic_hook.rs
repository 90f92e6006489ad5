//! A panic hook that records where a model panicked instead of printing a trace.
//!
//! Each plugin library carries its own copy of std and therefore of this hook; the location is
//! attached to the `Panicked` error the host reports. Panics outside model calls keep the
//! previous hook's behaviour.

use std::cell::Cell;
use std::cell::RefCell;
use std::sync::Once;

thread_local! {
    static LOCATION: RefCell<Option<String>> = const { RefCell::new(None) };
    static IN_MODEL: Cell<bool> = const { Cell::new(false) };
}

static INSTALL: Once = Once::new();

/// Install the hook once for this copy of std.
pub(crate) fn install() {
    INSTALL.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if IN_MODEL.with(Cell::get) {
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
pub(crate) fn in_model<R>(f: impl FnOnce() -> R) -> R {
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
