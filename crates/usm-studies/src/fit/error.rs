//! Why a fit cannot be made, and the exit status it gives.

/// Why a fit could not be made, with the exit status it gives.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FitError {
    /// 2 for bad input, 1 for a file that cannot be read or a numeric failure.
    pub code: u8,
    /// What is wrong, where, and what would be right.
    pub message: String,
}

impl FitError {
    pub(super) fn usage(message: String) -> Self {
        Self { code: 2, message }
    }

    pub(super) fn failed(message: &str) -> Self {
        Self {
            code: 1,
            message: message.to_owned(),
        }
    }
}

impl std::fmt::Display for FitError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for FitError {}
