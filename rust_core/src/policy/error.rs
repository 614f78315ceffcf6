//! The error type of the `policy` module: every way a skill file, its metadata or an inference
//! input can be wrong, each variant carrying the offending tensor, field, value or shape.

use thiserror::Error;

/// Everything that can go wrong when reading, validating or evaluating a skill.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PolicyError {
    /// The file could not be read.
    #[error("cannot read skill file `{path}`: {reason}")]
    Io {
        /// The path given.
        path: String,
        /// The operating system's message.
        reason: String,
    },
    /// The file ends before the part it declares.
    #[error("truncated skill file: {part} needs {needed} bytes, only {found} present")]
    Truncated {
        /// Which part is cut off (`header length`, `JSON header`, `data of tensor ...`).
        part: String,
        /// Bytes the part needs (counted from the start of that region).
        needed: usize,
        /// Bytes present.
        found: usize,
    },
    /// The safetensors header is malformed (not JSON, bad offsets, gaps, trailing bytes).
    #[error("malformed safetensors header: {reason}")]
    BadHeader {
        /// What is wrong, quoting the offending entry.
        reason: String,
    },
    /// A tensor is stored in a type other than F32/F64.
    #[error("tensor `{tensor}` has dtype {dtype}; skills store F32 (or F64)")]
    UnsupportedDtype {
        /// The tensor's name.
        tensor: String,
        /// The dtype found.
        dtype: String,
    },
    /// The skill metadata document is not valid JSON.
    #[error("metadata `__metadata__.skillweave` is not valid JSON: {reason}")]
    MetadataJson {
        /// The parser's message.
        reason: String,
    },
    /// A required metadata field is absent.
    #[error("metadata field `{field}` is missing")]
    MissingField {
        /// Dotted path of the field (`observation.params.goal_x`).
        field: String,
    },
    /// A metadata field has the wrong type or an invalid value.
    #[error("metadata field `{field}` = {value} is invalid: expected {expected}")]
    BadField {
        /// Dotted path of the field.
        field: String,
        /// The value found, as JSON.
        value: String,
        /// What was expected.
        expected: String,
    },
    /// The file's format version is not one this loader reads.
    #[error("skill format_version {found} is not supported (this loader reads {supported})")]
    UnsupportedVersion {
        /// The version in the file.
        found: u64,
        /// The version this loader reads.
        supported: u64,
    },
    /// The activation named in the metadata is unknown.
    #[error("unknown activation `{found}` in metadata field `activation` (expected \"relu\" or \"tanh\")")]
    UnknownActivation {
        /// The activation string found.
        found: String,
    },
    /// The observation transform named in the metadata is unknown.
    #[error("unknown observation transform `{found}` in metadata field `observation.id`")]
    UnknownObservation {
        /// The id found.
        found: String,
    },
    /// The action post-processing named in the metadata is unknown.
    #[error("unknown action kind `{found}` in metadata field `action.kind` (expected \"clip\" or \"tanh_squash\")")]
    UnknownActionKind {
        /// The kind found.
        found: String,
    },
    /// A tensor the layer sizes call for is absent.
    #[error("tensor `{tensor}` is missing (metadata declares {layers} layers)")]
    MissingTensor {
        /// The missing tensor's name.
        tensor: String,
        /// Number of layers the metadata declares.
        layers: usize,
    },
    /// A tensor is present that no declared layer uses.
    #[error("unexpected tensor `{tensor}` (metadata declares {layers} layers)")]
    UnexpectedTensor {
        /// The extra tensor's name.
        tensor: String,
        /// Number of layers the metadata declares.
        layers: usize,
    },
    /// A tensor's shape differs from what the metadata declares.
    #[error("tensor `{tensor}` has shape {found:?}, expected {expected:?} ({reason})")]
    TensorShape {
        /// The tensor's name.
        tensor: String,
        /// The expected shape.
        expected: Vec<usize>,
        /// The shape found.
        found: Vec<usize>,
        /// Where the expectation comes from.
        reason: String,
    },
    /// Two consecutive layers do not chain: the first's output size differs from the next's input.
    #[error("layer shapes do not chain: `{previous}` has shape {previous_shape:?} (out {}), `{next}` has shape {next_shape:?} (in {})", previous_shape.first().copied().unwrap_or(0), next_shape.get(1).copied().unwrap_or(0))]
    LayerMismatch {
        /// Name of the earlier tensor.
        previous: String,
        /// Its shape.
        previous_shape: Vec<usize>,
        /// Name of the following weight tensor.
        next: String,
        /// Its shape.
        next_shape: Vec<usize>,
    },
    /// The observation size in the metadata (or the network's input) does not match the transform.
    #[error("observation dimension mismatch: {field} is {found} but transform `{transform}` produces {expected}")]
    ObservationDim {
        /// The transform id.
        transform: String,
        /// The field or tensor that disagrees (`observation.dim`, `layers.0.weight`, ...).
        field: String,
        /// The transform's dimension.
        expected: usize,
        /// The size found.
        found: usize,
    },
    /// The network's output size does not match the action box.
    #[error("action dimension mismatch: {field} is {found}, expected {expected}")]
    ActionDim {
        /// The field or tensor that disagrees.
        field: String,
        /// The expected size.
        expected: usize,
        /// The size found.
        found: usize,
    },
    /// A weight or bias holds NaN or an infinity.
    #[error("tensor `{tensor}` has non-finite value {value} at index {index:?}")]
    NonFinite {
        /// The tensor's name.
        tensor: String,
        /// Multi-index of the first bad value.
        index: Vec<usize>,
        /// The value (NaN or ±inf).
        value: f64,
    },
    /// The skill was trained for a different scenario.
    #[error("skill was trained for another scenario: expected scenario hash {expected}, file has {found}")]
    ScenarioMismatch {
        /// The hash the caller expects.
        expected: String,
        /// The hash in the file.
        found: String,
    },
    /// An inference input has the wrong shape.
    #[error("`{argument}` has shape {found:?}, expected {expected}")]
    InputShape {
        /// The argument's name.
        argument: String,
        /// The expected shape, in words (`(M, 6)`).
        expected: String,
        /// The shape received.
        found: Vec<usize>,
    },
    /// An inference input holds NaN or an infinity.
    #[error("`{argument}` has non-finite value {value} at row {row}, column {col}")]
    NonFiniteInput {
        /// The argument's name.
        argument: String,
        /// Row of the first bad value.
        row: usize,
        /// Column of the first bad value.
        col: usize,
        /// The value.
        value: f64,
    },
    /// A parameter of an inference or bound computation is invalid (non-positive input bound, ...).
    #[error("invalid {argument} = {value}: {expected}")]
    BadArgument {
        /// The argument's name.
        argument: String,
        /// The value, formatted.
        value: String,
        /// What was expected.
        expected: String,
    },
    /// The network kernel was asked to run on an instruction set this CPU lacks.
    #[error("SIMD path `{path}` needs CPU features {features}, which this CPU lacks (it has: {supported})")]
    UnsupportedSimd {
        /// The path asked for (`avx2`, `avx512`).
        path: String,
        /// The features it needs.
        features: String,
        /// The paths this CPU has.
        supported: String,
    },
}

impl PolicyError {
    /// Whether this error is about an inference input's shape or values (mapped to `ShapeError`
    /// in Python) rather than about the skill itself (`SkillError`).
    pub fn is_input_error(&self) -> bool {
        matches!(
            self,
            PolicyError::InputShape { .. }
                | PolicyError::NonFiniteInput { .. }
                | PolicyError::BadArgument { .. }
        )
    }
}

/// Checks that a row-major `(rows, cols)` buffer is finite, naming the first bad entry.
pub(crate) fn check_finite_input(
    argument: &str,
    values: &[f64],
    cols: usize,
) -> Result<(), PolicyError> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(PolicyError::NonFiniteInput {
            argument: argument.to_string(),
            row: i / cols.max(1),
            col: i % cols.max(1),
            value: values[i],
        }),
    }
}
