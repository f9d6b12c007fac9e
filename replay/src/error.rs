//! The errors that end a run: a source's and a sink's. Each names the file,
//! topic or stream involved and keeps its cause ([`Error::source`], and
//! `cause()` for a downcast), so a caller can tell a full disk from a lost
//! viewer without parsing text, and a one-line report never says a cause twice.

use std::error::Error;
use std::fmt;

type Cause = Box<dyn Error + Send + Sync + 'static>;

macro_rules! stage_error {
    ($(#[$doc:meta])* $name:ident) => {
        $(#[$doc])*
        #[derive(Debug)]
        pub struct $name {
            /// What failed, naming the file; `None`: the cause says it all.
            context: Option<String>,
            cause: Option<Cause>,
        }

        impl $name {
            /// An error with a message and no cause.
            pub fn msg(message: impl Into<String>) -> Self {
                Self { context: Some(message.into()), cause: None }
            }

            /// `context` (naming the file) caused by `cause`.
            pub fn context(context: impl Into<String>, cause: impl Into<Cause>) -> Self {
                Self { context: Some(context.into()), cause: Some(cause.into()) }
            }

            /// A typed error that already names its file: shown as it is,
            /// and kept as the cause.
            pub fn wrap(cause: impl Error + Send + Sync + 'static) -> Self {
                Self { context: None, cause: Some(Box::new(cause)) }
            }

            /// The cause, for a downcast (`io::Error`, `RerunError`, …).
            pub fn cause(&self) -> Option<&(dyn Error + Send + Sync + 'static)> {
                self.cause.as_deref()
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                match (&self.context, &self.cause) {
                    (Some(context), _) => f.write_str(context),
                    (None, Some(cause)) => cause.fmt(f),
                    (None, None) => f.write_str(stringify!($name)),
                }
            }
        }

        impl Error for $name {
            fn source(&self) -> Option<&(dyn Error + 'static)> {
                match (&self.context, &self.cause) {
                    (Some(_), Some(cause)) => Some(cause.as_ref()),
                    // Wrapped: the cause is shown as this error, so its own cause comes next.
                    (None, Some(cause)) => cause.source(),
                    (_, None) => None,
                }
            }
        }
    };
}

stage_error!(
    /// Why a sink failed.
    SinkError
);

stage_error!(
    /// Why a source could not go on.
    SourceError
);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_error_keeps_its_cause() {
        let io = std::io::Error::new(std::io::ErrorKind::StorageFull, "no space left on device");
        let e = SinkError::context("out.parquet: write failed", io);
        assert_eq!(e.to_string(), "out.parquet: write failed");
        assert_eq!(e.source().unwrap().to_string(), "no space left on device");
        let kind = e.cause().and_then(|c| c.downcast_ref::<std::io::Error>()).map(|io| io.kind());
        assert_eq!(kind, Some(std::io::ErrorKind::StorageFull));
        let wrapped = SourceError::wrap(std::io::Error::other("x.mcap: truncated"));
        assert_eq!(wrapped.to_string(), "x.mcap: truncated");
        assert!(wrapped.source().is_none(), "a wrapped error is not shown twice");
        assert!(wrapped.cause().is_some_and(|c| c.is::<std::io::Error>()));
    }
}
