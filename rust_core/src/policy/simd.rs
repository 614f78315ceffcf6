//! The instruction set the network kernel (`tile.rs`) runs on: [`SimdPath`], which paths the
//! CPU has, the path in use (the widest the CPU has, or the one the environment variable
//! [`SIMD_ENV`] names, read once per process), and the typed error for a path the CPU lacks.
//! Every path computes the same fused sums in the same order, so they agree bit for bit; the
//! setting exists to test and time each one on one machine.

use std::sync::OnceLock;

use super::error::PolicyError;

/// The environment variable that forces a path: `scalar`, `avx2` or `avx512` (unset or empty:
/// the widest the CPU has). Read once, at the first network evaluation.
pub const SIMD_ENV: &str = "SKILLWEAVE_SIMD";

/// A path of the network kernel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SimdPath {
    /// One lane at a time with `mul_add` (portable).
    Scalar,
    /// AVX2 + FMA (x86-64).
    Avx2,
    /// AVX-512F (x86-64).
    Avx512,
}

/// A path checked to be supported by this CPU (only [`SimdPath::supported_kernel`] makes one).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Kernel(SimdPath);

impl Kernel {
    /// The path.
    pub(crate) fn path(self) -> SimdPath {
        self.0
    }
}

/// Proof that the CPU has AVX2 + FMA: only [`Avx2Token::of`] makes one, from a [`Kernel`] for
/// that path, which [`SimdPath::supported_kernel`] only makes where the CPU has it. The SIMD
/// register types of the network kernel (`tile.rs`) and of `sincos` (`crate::math`) can only
/// be built from a token, so holding a register proves the features.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
pub(crate) struct Avx2Token(());

#[cfg(target_arch = "x86_64")]
impl Avx2Token {
    /// The token of an AVX2 kernel.
    pub(crate) fn of(k: Kernel) -> Option<Self> {
        matches!(k.path(), SimdPath::Avx2).then_some(Avx2Token(()))
    }
}

/// Proof that the CPU has AVX-512F (as [`Avx2Token`]).
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
pub(crate) struct Avx512Token(());

#[cfg(target_arch = "x86_64")]
impl Avx512Token {
    /// The token of an AVX-512 kernel.
    pub(crate) fn of(k: Kernel) -> Option<Self> {
        matches!(k.path(), SimdPath::Avx512).then_some(Avx512Token(()))
    }
}

impl SimdPath {
    /// Every path, narrowest first.
    pub const ALL: [SimdPath; 3] = [SimdPath::Scalar, SimdPath::Avx2, SimdPath::Avx512];

    /// Parses `"scalar"`, `"avx2"` or `"avx512"`; `source` names where the name came from (the
    /// argument or [`SIMD_ENV`]) in the error.
    pub fn parse(name: &str, source: &str) -> Result<Self, PolicyError> {
        Self::ALL
            .into_iter()
            .find(|p| p.as_str() == name)
            .ok_or_else(|| PolicyError::BadArgument {
                argument: source.to_string(),
                value: format!("{name:?}"),
                expected: "must be one of \"scalar\", \"avx2\", \"avx512\"".into(),
            })
    }

    /// The name (`"scalar"`, `"avx2"`, `"avx512"`).
    pub fn as_str(self) -> &'static str {
        match self {
            SimdPath::Scalar => "scalar",
            SimdPath::Avx2 => "avx2",
            SimdPath::Avx512 => "avx512",
        }
    }

    /// The CPU features the path needs, as the CPU reports them.
    pub fn features(self) -> &'static str {
        match self {
            SimdPath::Scalar => "none",
            SimdPath::Avx2 => "avx2, fma",
            SimdPath::Avx512 => "avx512f",
        }
    }

    /// Whether this CPU has the path's features.
    pub fn is_supported(self) -> bool {
        match self {
            SimdPath::Scalar => true,
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx2 => {
                std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma")
            }
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx512 => std::arch::is_x86_feature_detected!("avx512f"),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The paths this CPU has, narrowest first.
    pub fn supported() -> Vec<SimdPath> {
        Self::ALL.into_iter().filter(|p| p.is_supported()).collect()
    }

    /// The widest path this CPU has.
    pub fn widest() -> SimdPath {
        Self::ALL
            .into_iter()
            .rev()
            .find(|p| p.is_supported())
            .unwrap_or(SimdPath::Scalar)
    }

    /// `Ok` if this CPU has the path; [`PolicyError::UnsupportedSimd`] naming it otherwise.
    pub fn check(self) -> Result<(), PolicyError> {
        self.supported_kernel().map(|_| ())
    }

    pub(crate) fn supported_kernel(self) -> Result<Kernel, PolicyError> {
        if self.is_supported() {
            Ok(Kernel(self))
        } else {
            Err(PolicyError::UnsupportedSimd {
                path: self.as_str().to_string(),
                features: self.features().to_string(),
                supported: Self::supported()
                    .iter()
                    .map(|p| p.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            })
        }
    }

    /// The path network evaluations use: the one [`SIMD_ENV`] names (an error if it is not a
    /// path name or the CPU lacks it), else the widest the CPU has. Read once per process.
    pub fn active() -> Result<SimdPath, PolicyError> {
        active_kernel().map(Kernel::path)
    }
}

impl std::fmt::Display for SimdPath {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The configured kernel (see [`SimdPath::active`]).
pub(crate) fn active_kernel() -> Result<Kernel, PolicyError> {
    static ACTIVE: OnceLock<Result<Kernel, PolicyError>> = OnceLock::new();
    ACTIVE
        .get_or_init(|| match std::env::var(SIMD_ENV) {
            Ok(v) if !v.is_empty() => SimdPath::parse(&v, SIMD_ENV)?.supported_kernel(),
            _ => SimdPath::widest().supported_kernel(),
        })
        .clone()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_bad_names_are_typed() {
        for p in SimdPath::ALL {
            assert_eq!(SimdPath::parse(p.as_str(), "simd").unwrap(), p);
        }
        let e = SimdPath::parse("sse2", SIMD_ENV).unwrap_err().to_string();
        assert!(e.contains(SIMD_ENV) && e.contains("\"sse2\""), "{e}");
        assert!(SimdPath::supported().contains(&SimdPath::widest()));
        assert!(SimdPath::Scalar.check().is_ok());
    }
}
