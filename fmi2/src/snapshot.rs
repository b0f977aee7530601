//! A model's own state bytes as "format tag + bincode": what `Model::serialize` returns and
//! `Model::deserialize` reads for models whose state is serde data. bincode 1 writes fixed-size
//! little-endian integers and IEEE doubles, so the bytes are the same on every machine; the
//! layer wraps them in its own header and checksum.

use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::model::ModelError;

/// Encodes `value` behind the model's format tag.
pub fn encode<T: Serialize>(format: u32, value: &T) -> Vec<u8> {
    let mut bytes = format.to_le_bytes().to_vec();
    bytes.extend(bincode::serialize(value).expect("plain data serialises"));
    bytes
}

/// Decodes what [`encode`] wrote; `model` names the FMU in the messages. The caller still
/// validates the decoded values (bytes that decode may still describe nonsense).
pub fn decode<T: DeserializeOwned>(
    format: u32,
    bytes: &[u8],
    model: &str,
) -> Result<T, ModelError> {
    let (tag, body) = bytes
        .split_first_chunk::<4>()
        .ok_or_else(|| ModelError::error("serialized state too short for its format tag"))?;
    let tag = u32::from_le_bytes(*tag);
    if tag != format {
        return Err(ModelError::error(format!(
            "serialized state has format {tag}, this {model} reads format {format}"
        )));
    }
    bincode::deserialize(body)
        .map_err(|e| ModelError::error(format!("corrupt serialized state: {e}")))
}
