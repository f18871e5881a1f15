//! Logging through the importer's callback, with the categories declared in modelDescription.xml.

use crate::fmi2::ffi::{fmi2CallbackLogger, fmi2ComponentEnvironment, fmi2Status};
use crate::fmi3::ffi::{fmi3InstanceEnvironment, fmi3LogMessageCallback};
use std::ffi::{CStr, CString};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Category {
    Warning,
    Error,
    Fatal,
    Info,
}

/// (name, description) in declaration order; `logAll` switches every category.
pub const CATEGORIES: [(&CStr, &str); 5] = [
    (
        c"logStatusWarning",
        "Warnings: questionable parameters, e.g. an unstable gain combination",
    ),
    (
        c"logStatusError",
        "Errors: illegal call sequences, bad arguments, rejected values (always reported)",
    ),
    (
        c"logStatusFatal",
        "Fatal errors: an internal failure; the instance must be freed (always reported)",
    ),
    (
        c"logStatusInfo",
        "Informational messages: initialization, reset",
    ),
    (c"logAll", "All of the above"),
];

impl Category {
    fn index(self) -> usize {
        match self {
            Category::Warning => 0,
            Category::Error => 1,
            Category::Fatal => 2,
            Category::Info => 3,
        }
    }
    fn status(self) -> fmi2Status {
        match self {
            Category::Warning => fmi2Status::fmi2Warning,
            Category::Error => fmi2Status::fmi2Error,
            Category::Fatal => fmi2Status::fmi2Fatal,
            Category::Info => fmi2Status::fmi2OK,
        }
    }
}

/// The importer's logging function: FMI 2.0's variadic logger with the instance name, or FMI
/// 3.0's `logMessage`.
enum Sink {
    Fmi2(fmi2CallbackLogger, fmi2ComponentEnvironment),
    Fmi3(fmi3LogMessageCallback, fmi3InstanceEnvironment),
}

pub struct Logger {
    sink: Sink,
    instance_name: CString,
    enabled: [bool; 4],
}

impl Logger {
    pub fn new(
        callback: fmi2CallbackLogger,
        environment: fmi2ComponentEnvironment,
        instance_name: CString,
        logging_on: bool,
    ) -> Logger {
        Logger {
            sink: Sink::Fmi2(callback, environment),
            instance_name,
            enabled: [logging_on; 4],
        }
    }

    /// A logger writing through FMI 3.0's `logMessage` (which may be NULL: then nothing is logged).
    pub fn fmi3(
        callback: fmi3LogMessageCallback,
        environment: fmi3InstanceEnvironment,
        instance_name: CString,
        logging_on: bool,
    ) -> Logger {
        Logger {
            sink: Sink::Fmi3(callback, environment),
            instance_name,
            enabled: [logging_on; 4],
        }
    }

    pub fn instance_name(&self) -> &str {
        self.instance_name.to_str().unwrap_or("?")
    }

    /// `fmi2SetDebugLogging`: no categories means all of them.
    pub fn configure(&mut self, on: bool, categories: &[&[u8]]) -> Result<(), String> {
        if categories.is_empty() {
            self.enabled = [on; 4];
            return Ok(());
        }
        let mut enabled = self.enabled;
        for name in categories {
            match CATEGORIES.iter().position(|(c, _)| c.to_bytes() == *name) {
                Some(4) => enabled = [on; 4],
                Some(i) => enabled[i] = on,
                None => {
                    return Err(format!(
                        "unknown log category \"{}\" (declared: {})",
                        String::from_utf8_lossy(name),
                        CATEGORIES
                            .iter()
                            .map(|(c, _)| c.to_str().unwrap_or(""))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ));
                }
            }
        }
        self.enabled = enabled;
        Ok(())
    }

    /// Errors and fatal errors are always reported: a caller must be able to learn why a call
    /// failed even with debug logging off.
    pub fn log(&self, category: Category, message: &str) {
        let always = matches!(category, Category::Error | Category::Fatal);
        if !always && !self.enabled[category.index()] {
            return;
        }
        let text = CString::new(message.replace('\0', " ")).unwrap_or_default();
        let category_name = CATEGORIES[category.index()].0.as_ptr();
        match self.sink {
            // SAFETY: the importer promised a valid logger for the instance's lifetime; the
            // message goes in as the argument of a constant "%s" format, never as the format.
            Sink::Fmi2(Some(callback), environment) => unsafe {
                callback(
                    environment,
                    self.instance_name.as_ptr(),
                    category.status(),
                    category_name,
                    c"%s".as_ptr(),
                    text.as_ptr(),
                );
            },
            // SAFETY: as above; FMI 3.0's message is plain text, not a format.
            Sink::Fmi3(Some(callback), environment) => unsafe {
                callback(
                    environment,
                    category.status() as i32,
                    category_name,
                    text.as_ptr(),
                );
            },
            Sink::Fmi2(None, _) | Sink::Fmi3(None, _) => {}
        }
    }
}
