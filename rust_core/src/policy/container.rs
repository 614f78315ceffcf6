//! The safetensors container: reading and writing the raw file (named tensors plus the
//! `__metadata__` string map), with every truncation and header defect reported as a typed error.
//!
//! The layout (<https://github.com/huggingface/safetensors>, "Format"): 8 bytes little-endian `u64`
//! `N`, then `N` bytes of UTF-8 JSON mapping each tensor name to `{dtype, shape, data_offsets:
//! [begin, end]}` (offsets relative to the byte buffer that follows the header) plus an optional
//! `"__metadata__"` object of string values, then the byte buffer, which the tensors must cover
//! exactly. Values are little-endian. Only `F32` and `F64` tensors are accepted here: skills store
//! `F32` (what torch trains in) and every value is widened to `f64` on load.

use std::collections::BTreeMap;

use serde_json::{Map, Value};

use super::error::PolicyError;

/// Largest JSON header accepted (the reference implementation's limit).
pub const MAX_HEADER_BYTES: u64 = 100_000_000;

/// The element type of a stored tensor.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dtype {
    /// IEEE-754 binary32, little-endian (`"F32"`).
    F32,
    /// IEEE-754 binary64, little-endian (`"F64"`).
    F64,
}

impl Dtype {
    /// The name used in the safetensors header.
    pub fn name(self) -> &'static str {
        match self {
            Dtype::F32 => "F32",
            Dtype::F64 => "F64",
        }
    }

    /// Bytes per element.
    pub fn size(self) -> usize {
        match self {
            Dtype::F32 => 4,
            Dtype::F64 => 8,
        }
    }
}

/// One tensor read from (or to be written to) a container, values widened to `f64`, row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct RawTensor {
    /// Element type in the file.
    pub dtype: Dtype,
    /// Shape (row-major; `[out, in]` for a weight matrix).
    pub shape: Vec<usize>,
    /// The values in row-major order (`shape.iter().product()` of them).
    pub values: Vec<f64>,
}

/// A parsed container: tensors by name and the `__metadata__` string map (empty when absent).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Container {
    /// Tensors by name.
    pub tensors: BTreeMap<String, RawTensor>,
    /// The `__metadata__` map (string to string).
    pub metadata: BTreeMap<String, String>,
}

fn bad_header(reason: impl Into<String>) -> PolicyError {
    PolicyError::BadHeader {
        reason: reason.into(),
    }
}

fn parse_usize(v: &Value, what: &str, tensor: &str) -> Result<usize, PolicyError> {
    v.as_u64()
        .and_then(|x| usize::try_from(x).ok())
        .ok_or_else(|| bad_header(format!("tensor `{tensor}`: {what} entry {v} is not a size")))
}

/// Parses a whole safetensors file held in memory. Never panics, whatever the bytes.
pub fn parse(bytes: &[u8]) -> Result<Container, PolicyError> {
    let Some(len_bytes) = bytes.get(..8) else {
        return Err(PolicyError::Truncated {
            part: "header length".into(),
            needed: 8,
            found: bytes.len(),
        });
    };
    let mut len_arr = [0u8; 8];
    len_arr.copy_from_slice(len_bytes);
    let header_len = u64::from_le_bytes(len_arr);
    if header_len > MAX_HEADER_BYTES {
        return Err(bad_header(format!(
            "declared header length {header_len} exceeds the limit of {MAX_HEADER_BYTES} bytes"
        )));
    }
    // Fits in usize: bounded by MAX_HEADER_BYTES.
    let header_end = 8 + header_len as usize;
    let Some(header_bytes) = bytes.get(8..header_end) else {
        return Err(PolicyError::Truncated {
            part: "JSON header".into(),
            needed: header_end,
            found: bytes.len(),
        });
    };
    let header_text = std::str::from_utf8(header_bytes)
        .map_err(|e| bad_header(format!("header is not UTF-8: {e}")))?;
    let header: Value = serde_json::from_str(header_text)
        .map_err(|e| bad_header(format!("header is not JSON: {e}")))?;
    let Value::Object(entries) = header else {
        return Err(bad_header(format!(
            "header is not a JSON object: {}",
            short(header_text)
        )));
    };
    let data = &bytes[header_end..];

    let mut container = Container::default();
    let mut spans: Vec<(usize, usize, String)> = Vec::new();
    for (name, entry) in &entries {
        if name == "__metadata__" {
            container.metadata = parse_metadata(entry)?;
            continue;
        }
        let (tensor, span) = parse_tensor(name, entry, data)?;
        spans.push((span.0, span.1, name.clone()));
        container.tensors.insert(name.clone(), tensor);
    }
    // The tensors must tile the buffer: no overlap, no gap, nothing after the last one.
    spans.sort();
    let mut cursor = 0usize;
    for (begin, end, name) in &spans {
        if *begin != cursor {
            return Err(bad_header(format!(
                "tensor `{name}` starts at byte {begin} of the data buffer, expected {cursor} \
                 (tensors must cover the buffer without gaps or overlaps)"
            )));
        }
        cursor = *end;
    }
    if cursor != data.len() {
        return Err(bad_header(format!(
            "{} bytes after the last tensor (data buffer has {}, tensors cover {cursor})",
            data.len() - cursor,
            data.len()
        )));
    }
    Ok(container)
}

fn short(text: &str) -> String {
    let mut s: String = text.chars().take(60).collect();
    if text.chars().count() > 60 {
        s.push_str("...");
    }
    s
}

fn parse_metadata(entry: &Value) -> Result<BTreeMap<String, String>, PolicyError> {
    let Value::Object(map) = entry else {
        return Err(bad_header(format!(
            "`__metadata__` is not an object: {}",
            short(&entry.to_string())
        )));
    };
    map.iter()
        .map(|(k, v)| match v {
            Value::String(s) => Ok((k.clone(), s.clone())),
            other => Err(bad_header(format!(
                "`__metadata__.{k}` is not a string: {}",
                short(&other.to_string())
            ))),
        })
        .collect()
}

fn parse_tensor(
    name: &str,
    entry: &Value,
    data: &[u8],
) -> Result<(RawTensor, (usize, usize)), PolicyError> {
    let Value::Object(info) = entry else {
        return Err(bad_header(format!(
            "tensor `{name}` entry is not an object"
        )));
    };
    let dtype = match info.get("dtype").and_then(Value::as_str) {
        Some("F32") => Dtype::F32,
        Some("F64") => Dtype::F64,
        Some(other) => {
            return Err(PolicyError::UnsupportedDtype {
                tensor: name.to_string(),
                dtype: other.to_string(),
            })
        }
        None => return Err(bad_header(format!("tensor `{name}` has no string `dtype`"))),
    };
    let shape = match info.get("shape") {
        Some(Value::Array(dims)) => dims
            .iter()
            .map(|d| parse_usize(d, "shape", name))
            .collect::<Result<Vec<_>, _>>()?,
        _ => return Err(bad_header(format!("tensor `{name}` has no `shape` array"))),
    };
    let (begin, end) = match info.get("data_offsets") {
        Some(Value::Array(o)) if o.len() == 2 => (
            parse_usize(&o[0], "data_offsets", name)?,
            parse_usize(&o[1], "data_offsets", name)?,
        ),
        _ => {
            return Err(bad_header(format!(
                "tensor `{name}` has no `data_offsets` pair"
            )))
        }
    };
    let count = shape
        .iter()
        .try_fold(1usize, |acc, &d| acc.checked_mul(d))
        .ok_or_else(|| bad_header(format!("tensor `{name}` shape {shape:?} overflows")))?;
    let nbytes = count
        .checked_mul(dtype.size())
        .ok_or_else(|| bad_header(format!("tensor `{name}` shape {shape:?} overflows")))?;
    if end < begin || end - begin != nbytes {
        return Err(bad_header(format!(
            "tensor `{name}`: data_offsets [{begin}, {end}] hold {} bytes but shape {shape:?} \
             of {} needs {nbytes}",
            end.saturating_sub(begin),
            dtype.name()
        )));
    }
    let Some(raw) = data.get(begin..end) else {
        return Err(PolicyError::Truncated {
            part: format!("data of tensor `{name}`"),
            needed: end,
            found: data.len(),
        });
    };
    let values = match dtype {
        Dtype::F32 => raw
            .chunks_exact(4)
            .map(|c| f64::from(f32::from_le_bytes([c[0], c[1], c[2], c[3]])))
            .collect(),
        Dtype::F64 => raw
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]))
            .collect(),
    };
    Ok((
        RawTensor {
            dtype,
            shape,
            values,
        },
        (begin, end),
    ))
}

/// Serialises a container to the safetensors layout (tensors in name order, header padded with
/// spaces to a multiple of 8 bytes, as the reference writer does). `F32` tensors are rounded to
/// binary32.
pub fn write(container: &Container) -> Vec<u8> {
    let mut header = Map::new();
    if !container.metadata.is_empty() {
        let meta: Map<String, Value> = container
            .metadata
            .iter()
            .map(|(k, v)| (k.clone(), Value::String(v.clone())))
            .collect();
        header.insert("__metadata__".into(), Value::Object(meta));
    }
    let mut buffer: Vec<u8> = Vec::new();
    for (name, t) in &container.tensors {
        let begin = buffer.len();
        for &v in &t.values {
            match t.dtype {
                Dtype::F32 => buffer.extend_from_slice(&(v as f32).to_le_bytes()),
                Dtype::F64 => buffer.extend_from_slice(&v.to_le_bytes()),
            }
        }
        let mut info = Map::new();
        info.insert("dtype".into(), Value::String(t.dtype.name().into()));
        info.insert(
            "shape".into(),
            Value::Array(t.shape.iter().map(|&d| Value::from(d)).collect()),
        );
        info.insert(
            "data_offsets".into(),
            Value::Array(vec![Value::from(begin), Value::from(buffer.len())]),
        );
        header.insert(name.clone(), Value::Object(info));
    }
    let mut text = Value::Object(header).to_string();
    while !text.len().is_multiple_of(8) {
        text.push(' ');
    }
    let mut out = Vec::with_capacity(8 + text.len() + buffer.len());
    out.extend_from_slice(&(text.len() as u64).to_le_bytes());
    out.extend_from_slice(text.as_bytes());
    out.extend_from_slice(&buffer);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Container {
        let mut c = Container::default();
        c.tensors.insert(
            "a".into(),
            RawTensor {
                dtype: Dtype::F32,
                shape: vec![2, 3],
                values: vec![1.0, -2.5, 3.0, 0.125, 5.0, -6.0],
            },
        );
        c.tensors.insert(
            "b".into(),
            RawTensor {
                dtype: Dtype::F64,
                shape: vec![2],
                values: vec![0.1, 1e-300],
            },
        );
        c.metadata.insert("k".into(), "{\"x\": 1}".into());
        c
    }

    #[test]
    fn round_trip_preserves_tensors_and_metadata() {
        let c = sample();
        let bytes = write(&c);
        assert_eq!((bytes.len() - 8) % 8, 0, "header padded to 8 bytes");
        assert_eq!(parse(&bytes).unwrap(), c);
    }

    #[test]
    fn every_truncation_is_a_typed_error() {
        let bytes = write(&sample());
        for cut in 0..bytes.len() {
            let err = parse(&bytes[..cut]).unwrap_err();
            assert!(
                matches!(
                    err,
                    PolicyError::Truncated { .. } | PolicyError::BadHeader { .. }
                ),
                "cut at {cut}: {err}"
            );
        }
        // Cutting inside the data buffer names the missing part.
        let err = parse(&bytes[..bytes.len() - 1]).unwrap_err();
        assert!(err.to_string().contains("data of tensor"), "{err}");
    }

    #[test]
    fn trailing_bytes_and_bad_offsets_are_rejected() {
        let mut bytes = write(&sample());
        bytes.push(0);
        assert!(matches!(parse(&bytes), Err(PolicyError::BadHeader { .. })));
        let text = "{\"a\":{\"dtype\":\"F32\",\"shape\":[2],\"data_offsets\":[0,4]}}";
        let mut b = (text.len() as u64).to_le_bytes().to_vec();
        b.extend_from_slice(text.as_bytes());
        b.extend_from_slice(&[0; 4]);
        let err = parse(&b).unwrap_err();
        assert!(err.to_string().contains("needs 8"), "{err}");
    }

    #[test]
    fn unsupported_dtype_names_the_tensor() {
        let text = "{\"w\":{\"dtype\":\"I64\",\"shape\":[1],\"data_offsets\":[0,8]}}";
        let mut b = (text.len() as u64).to_le_bytes().to_vec();
        b.extend_from_slice(text.as_bytes());
        b.extend_from_slice(&[0; 8]);
        match parse(&b) {
            Err(PolicyError::UnsupportedDtype { tensor, dtype }) => {
                assert_eq!((tensor.as_str(), dtype.as_str()), ("w", "I64"))
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn huge_declared_header_is_rejected_without_allocating() {
        let b = u64::MAX.to_le_bytes();
        assert!(matches!(parse(&b), Err(PolicyError::BadHeader { .. })));
    }
}
