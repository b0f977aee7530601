//! Logging through the master's `fmi2CallbackLogger`.

use std::cell::Cell;
use std::ffi::{c_char, CString};

use crate::types::{fmi2CallbackLogger, fmi2ComponentEnvironment, fmi2Status};

/// The four log categories every auv-fmu FMU declares
/// (`model_description::STANDARD_LOG_CATEGORIES`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum LogCategory {
    /// `logStatusWarning`: messages with status fmi2Warning (and fmi2Discard).
    StatusWarning,
    /// `logStatusError`: messages with status fmi2Error or fmi2Fatal.
    StatusError,
    /// `logEvents`: initialisation, steps, state changes.
    Events,
    /// `logAll`: everything else (debug chatter).
    All,
}

impl LogCategory {
    pub const ALL: [LogCategory; 4] = [
        LogCategory::StatusWarning,
        LogCategory::StatusError,
        LogCategory::Events,
        LogCategory::All,
    ];

    /// The category name passed to the logger.
    pub fn name(self) -> &'static str {
        match self {
            LogCategory::StatusWarning => "logStatusWarning",
            LogCategory::StatusError => "logStatusError",
            LogCategory::Events => "logEvents",
            LogCategory::All => "logAll",
        }
    }

    fn c_name(self) -> &'static std::ffi::CStr {
        match self {
            LogCategory::StatusWarning => c"logStatusWarning",
            LogCategory::StatusError => c"logStatusError",
            LogCategory::Events => c"logEvents",
            LogCategory::All => c"logAll",
        }
    }

    /// The category of that name.
    pub fn from_name(name: &str) -> Option<LogCategory> {
        LogCategory::ALL.into_iter().find(|c| c.name() == name)
    }

    fn bit(self) -> u8 {
        match self {
            LogCategory::StatusWarning => 1,
            LogCategory::StatusError => 2,
            LogCategory::Events => 4,
            LogCategory::All => 8,
        }
    }
}

const ALL_CATEGORIES: u8 = 0b1111;

/// The instance's connection to the master's logger plus the debug-logging settings.
///
/// Filtering: messages with status fmi2Error or fmi2Fatal are **always** passed on (an error
/// status without its reason is useless to the master). All other messages are passed only if
/// `loggingOn` (from `fmi2Instantiate` / `fmi2SetDebugLogging`) is true and their category, or
/// `logAll`, is enabled. After `fmi2Instantiate` all categories are enabled;
/// `fmi2SetDebugLogging(c, on, 0, NULL)` sets `loggingOn` for all categories;
/// `fmi2SetDebugLogging(c, fmi2True, n, cats)` enables exactly the listed categories;
/// `fmi2SetDebugLogging(c, fmi2False, n, cats)` disables the listed ones.
#[derive(Debug)]
pub(crate) struct LogSink {
    logger: fmi2CallbackLogger,
    env: fmi2ComponentEnvironment,
    name: CString,
    logging_on: bool,
    categories: u8,
    /// Number of warnings and errors passed to (or filtered from) the logger; the layer uses
    /// these to add a generic message when a model returned Warning silently.
    warnings: Cell<u32>,
}

// SAFETY: `env` is an opaque pointer owned by the master that is only passed back to the
// master's logger; FMI allows an instance to be used from another thread as long as calls
// are not concurrent, which `&mut` access through the component pointer guarantees.
unsafe impl Send for LogSink {}

impl LogSink {
    pub(crate) fn new(
        logger: fmi2CallbackLogger,
        env: fmi2ComponentEnvironment,
        name: &str,
        logging_on: bool,
    ) -> LogSink {
        LogSink {
            logger,
            env,
            name: to_cstring(name),
            logging_on,
            categories: ALL_CATEGORIES,
            warnings: Cell::new(0),
        }
    }

    pub(crate) fn enabled(&self, status: fmi2Status, category: LogCategory) -> bool {
        if status >= fmi2Status::fmi2Error {
            return true;
        }
        self.logging_on && (self.categories & (category.bit() | LogCategory::All.bit())) != 0
    }

    pub(crate) fn log(&self, status: fmi2Status, category: LogCategory, msg: &str) {
        if matches!(status, fmi2Status::fmi2Warning | fmi2Status::fmi2Discard) {
            self.warnings.set(self.warnings.get().wrapping_add(1));
        }
        if !self.enabled(status, category) {
            return;
        }
        let Some(logger) = self.logger else { return };
        let text = to_cstring(msg);
        // SAFETY: the master gave us this logger in fmi2Instantiate; all strings are valid
        // NUL-terminated buffers that live until the call returns, and the format "%s" has
        // exactly one argument, a `char*`.
        unsafe {
            logger(
                self.env,
                self.name.as_ptr(),
                status,
                category.c_name().as_ptr(),
                c"%s".as_ptr(),
                text.as_ptr() as *const c_char,
            );
        }
    }

    pub(crate) fn warnings(&self) -> u32 {
        self.warnings.get()
    }

    pub(crate) fn set_debug_logging(&mut self, on: bool, cats: &[LogCategory]) {
        if cats.is_empty() {
            self.logging_on = on;
            self.categories = ALL_CATEGORIES;
        } else if on {
            self.logging_on = true;
            self.categories = cats.iter().fold(0, |m, c| m | c.bit());
        } else {
            for c in cats {
                self.categories &= !c.bit();
            }
        }
    }
}

/// A `CString` from any text: interior NULs become U+FFFD.
pub(crate) fn to_cstring(s: &str) -> CString {
    CString::new(s)
        .unwrap_or_else(|_| CString::new(s.replace('\0', "\u{fffd}")).unwrap_or_default())
}

/// The model's handle on the master's logger, valid for one call.
///
/// ```ignore
/// fn do_step(&mut self, t: f64, h: f64, log: &Logger) -> ModelResult {
///     if self.depth > 300.0 {
///         log.warn(&format!("depth {} m beyond the rated 300 m", self.depth));
///         return Ok(Status::Warning);
///     }
///     if log.enabled(LogCategory::Events) { log.event(&format!("step {t} + {h}")); }
///     Ok(Status::Ok)
/// }
/// ```
pub struct Logger<'a> {
    sink: &'a LogSink,
}

impl<'a> Logger<'a> {
    pub(crate) fn new(sink: &'a LogSink) -> Logger<'a> {
        Logger { sink }
    }

    /// Whether an fmi2OK/fmi2Warning message of this category would reach the master (skip
    /// expensive formatting otherwise). Errors always do.
    pub fn enabled(&self, category: LogCategory) -> bool {
        self.sink.enabled(fmi2Status::fmi2OK, category)
    }

    /// Any message.
    pub fn log(&self, status: fmi2Status, category: LogCategory, msg: &str) {
        self.sink.log(status, category, msg);
    }

    /// A warning (status fmi2Warning, category `logStatusWarning`). Return
    /// `Ok(Status::Warning)` from the call as well.
    pub fn warn(&self, msg: &str) {
        self.sink
            .log(fmi2Status::fmi2Warning, LogCategory::StatusWarning, msg);
    }

    /// A warning in a chosen category (status fmi2Warning).
    pub fn warn_in(&self, category: LogCategory, msg: &str) {
        self.sink.log(fmi2Status::fmi2Warning, category, msg);
    }

    /// An event/progress message (status fmi2OK, category `logEvents`).
    pub fn event(&self, msg: &str) {
        self.sink.log(fmi2Status::fmi2OK, LogCategory::Events, msg);
    }

    /// Debug chatter (status fmi2OK, category `logAll`).
    pub fn debug(&self, msg: &str) {
        self.sink.log(fmi2Status::fmi2OK, LogCategory::All, msg);
    }
}
