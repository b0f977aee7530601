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

/// Checks that every floating-point number in `value` (every field, however deep, private
/// ones included) is finite; the error names the first one that is not by its field path
/// (`run.sim.state[3]`). A model whose state is serde data calls this on a restored state, so
/// that no NaN or infinity hidden in a run-time field (a filter state, a limit, a metric)
/// survives a restore. `Option::None` and enum variants without numbers pass.
pub fn check_finite<T: Serialize>(value: &T) -> Result<(), String> {
    let mut scan = finite::Scan { path: Vec::new() };
    value.serialize(&mut scan).map_err(|e| e.0)
}

mod finite {
    use serde::ser::{self, Serialize};
    use std::fmt;

    pub(super) struct Scan {
        pub path: Vec<String>,
    }

    #[derive(Debug)]
    pub(super) struct Found(pub String);

    impl fmt::Display for Found {
        fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            f.write_str(&self.0)
        }
    }
    impl std::error::Error for Found {}
    impl ser::Error for Found {
        fn custom<T: fmt::Display>(msg: T) -> Self {
            Found(msg.to_string())
        }
    }

    impl Scan {
        fn float(&self, x: f64) -> Result<(), Found> {
            if x.is_finite() {
                return Ok(());
            }
            let mut p = String::new();
            for part in &self.path {
                if !part.starts_with('[') && !p.is_empty() {
                    p.push('.');
                }
                p.push_str(part);
            }
            Err(Found(format!(
                "{} = {x} is not finite",
                if p.is_empty() { "value" } else { &p }
            )))
        }
        fn nested<T: ?Sized + Serialize>(&mut self, part: String, v: &T) -> Result<(), Found> {
            self.path.push(part);
            let r = v.serialize(&mut *self);
            self.path.pop();
            r
        }
    }

    type R = Result<(), Found>;

    impl<'a> ser::Serializer for &'a mut Scan {
        type Ok = ();
        type Error = Found;
        type SerializeSeq = Seq<'a>;
        type SerializeTuple = Seq<'a>;
        type SerializeTupleStruct = Seq<'a>;
        type SerializeTupleVariant = Seq<'a>;
        type SerializeMap = Seq<'a>;
        type SerializeStruct = Seq<'a>;
        type SerializeStructVariant = Seq<'a>;

        fn serialize_bool(self, _: bool) -> R {
            Ok(())
        }
        fn serialize_i8(self, _: i8) -> R {
            Ok(())
        }
        fn serialize_i16(self, _: i16) -> R {
            Ok(())
        }
        fn serialize_i32(self, _: i32) -> R {
            Ok(())
        }
        fn serialize_i64(self, _: i64) -> R {
            Ok(())
        }
        fn serialize_u8(self, _: u8) -> R {
            Ok(())
        }
        fn serialize_u16(self, _: u16) -> R {
            Ok(())
        }
        fn serialize_u32(self, _: u32) -> R {
            Ok(())
        }
        fn serialize_u64(self, _: u64) -> R {
            Ok(())
        }
        fn serialize_i128(self, _: i128) -> R {
            Ok(())
        }
        fn serialize_u128(self, _: u128) -> R {
            Ok(())
        }
        fn serialize_f32(self, v: f32) -> R {
            self.float(f64::from(v))
        }
        fn serialize_f64(self, v: f64) -> R {
            self.float(v)
        }
        fn serialize_char(self, _: char) -> R {
            Ok(())
        }
        fn serialize_str(self, _: &str) -> R {
            Ok(())
        }
        fn serialize_bytes(self, _: &[u8]) -> R {
            Ok(())
        }
        fn serialize_none(self) -> R {
            Ok(())
        }
        fn serialize_some<T: ?Sized + Serialize>(self, v: &T) -> R {
            v.serialize(self)
        }
        fn serialize_unit(self) -> R {
            Ok(())
        }
        fn serialize_unit_struct(self, _: &'static str) -> R {
            Ok(())
        }
        fn serialize_unit_variant(self, _: &'static str, _: u32, _: &'static str) -> R {
            Ok(())
        }
        fn serialize_newtype_struct<T: ?Sized + Serialize>(self, _: &'static str, v: &T) -> R {
            v.serialize(self)
        }
        fn serialize_newtype_variant<T: ?Sized + Serialize>(
            self,
            _: &'static str,
            _: u32,
            variant: &'static str,
            v: &T,
        ) -> R {
            self.nested(variant.to_string(), v)
        }
        fn serialize_seq(self, _: Option<usize>) -> Result<Seq<'a>, Found> {
            Ok(Seq { scan: self, i: 0 })
        }
        fn serialize_tuple(self, _: usize) -> Result<Seq<'a>, Found> {
            Ok(Seq { scan: self, i: 0 })
        }
        fn serialize_tuple_struct(self, _: &'static str, _: usize) -> Result<Seq<'a>, Found> {
            Ok(Seq { scan: self, i: 0 })
        }
        fn serialize_tuple_variant(
            self,
            _: &'static str,
            _: u32,
            _: &'static str,
            _: usize,
        ) -> Result<Seq<'a>, Found> {
            Ok(Seq { scan: self, i: 0 })
        }
        fn serialize_map(self, _: Option<usize>) -> Result<Seq<'a>, Found> {
            Ok(Seq { scan: self, i: 0 })
        }
        fn serialize_struct(self, _: &'static str, _: usize) -> Result<Seq<'a>, Found> {
            Ok(Seq { scan: self, i: 0 })
        }
        fn serialize_struct_variant(
            self,
            _: &'static str,
            _: u32,
            _: &'static str,
            _: usize,
        ) -> Result<Seq<'a>, Found> {
            Ok(Seq { scan: self, i: 0 })
        }
    }

    /// Every compound: elements are visited with their index or field name on the path.
    pub(super) struct Seq<'a> {
        scan: &'a mut Scan,
        i: usize,
    }

    impl Seq<'_> {
        fn element<T: ?Sized + Serialize>(&mut self, v: &T) -> R {
            let part = format!("[{}]", self.i);
            self.i += 1;
            self.scan.nested(part, v)
        }
    }

    impl ser::SerializeSeq for Seq<'_> {
        type Ok = ();
        type Error = Found;
        fn serialize_element<T: ?Sized + Serialize>(&mut self, v: &T) -> R {
            self.element(v)
        }
        fn end(self) -> R {
            Ok(())
        }
    }
    impl ser::SerializeTuple for Seq<'_> {
        type Ok = ();
        type Error = Found;
        fn serialize_element<T: ?Sized + Serialize>(&mut self, v: &T) -> R {
            self.element(v)
        }
        fn end(self) -> R {
            Ok(())
        }
    }
    impl ser::SerializeTupleStruct for Seq<'_> {
        type Ok = ();
        type Error = Found;
        fn serialize_field<T: ?Sized + Serialize>(&mut self, v: &T) -> R {
            self.element(v)
        }
        fn end(self) -> R {
            Ok(())
        }
    }
    impl ser::SerializeTupleVariant for Seq<'_> {
        type Ok = ();
        type Error = Found;
        fn serialize_field<T: ?Sized + Serialize>(&mut self, v: &T) -> R {
            self.element(v)
        }
        fn end(self) -> R {
            Ok(())
        }
    }
    impl ser::SerializeMap for Seq<'_> {
        type Ok = ();
        type Error = Found;
        fn serialize_key<T: ?Sized + Serialize>(&mut self, k: &T) -> R {
            k.serialize(&mut *self.scan)
        }
        fn serialize_value<T: ?Sized + Serialize>(&mut self, v: &T) -> R {
            self.element(v)
        }
        fn end(self) -> R {
            Ok(())
        }
    }
    impl ser::SerializeStruct for Seq<'_> {
        type Ok = ();
        type Error = Found;
        fn serialize_field<T: ?Sized + Serialize>(&mut self, name: &'static str, v: &T) -> R {
            self.scan.nested(name.to_string(), v)
        }
        fn end(self) -> R {
            Ok(())
        }
    }
    impl ser::SerializeStructVariant for Seq<'_> {
        type Ok = ();
        type Error = Found;
        fn serialize_field<T: ?Sized + Serialize>(&mut self, name: &'static str, v: &T) -> R {
            self.scan.nested(name.to_string(), v)
        }
        fn end(self) -> R {
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use serde::Serialize;

    #[derive(Serialize)]
    struct Inner {
        xs: Vec<f64>,
        y: Option<f64>,
    }
    #[derive(Serialize)]
    struct Outer {
        rng_state: u128,
        a: f64,
        inner: Inner,
        r: Result<f64, String>,
    }

    #[test]
    fn check_finite_names_the_first_non_finite_field() {
        let mut v = Outer {
            rng_state: 7,
            a: 1.0,
            inner: Inner {
                xs: vec![1.0, 2.0],
                y: None,
            },
            r: Err("no trim".into()),
        };
        assert_eq!(super::check_finite(&v), Ok(()));
        v.inner.xs[1] = f64::NAN;
        assert_eq!(
            super::check_finite(&v),
            Err("inner.xs[1] = NaN is not finite".into())
        );
        v.inner.xs[1] = 0.0;
        v.r = Ok(f64::INFINITY);
        assert_eq!(
            super::check_finite(&v),
            Err("r.Ok = inf is not finite".into())
        );
    }
}
