//! The `callback_url` member of a request: taken out of the body before the scenario is
//! parsed, and mixed into the idempotency fingerprint.
use axum::body::Bytes;
use axum::extract::rejection::BytesRejection;
use serde::Deserialize;
use serde_json::value::RawValue;

use super::args::FIELD;
use super::hub::Pending;

/// Mix the callback URL into a scenario's idempotency fingerprint (the same key with another
/// URL is another request).
pub fn fingerprint(scenario_fp: u64, pending: Option<&Pending>) -> u64 {
    use std::hash::{Hash, Hasher};
    let Some(p) = pending else {
        return scenario_fp;
    };
    let mut h = std::hash::DefaultHasher::new();
    (scenario_fp, p.url.as_str()).hash(&mut h);
    h.finish()
}

/// Take a top-level `callback_url` out of a JSON object body: the body without it (member
/// order and every other byte as sent) and its raw value. A body without the text
/// `"callback_url"`, or that is not a JSON object, is passed through untouched (the scenario
/// parser then reports what is wrong with it).
pub fn split_callback(
    body: Result<Bytes, BytesRejection>,
) -> (Result<Bytes, BytesRejection>, Option<Box<RawValue>>) {
    let Ok(bytes) = &body else {
        return (body, None);
    };
    if !bytes.windows(FIELD.len()).any(|w| w == FIELD.as_bytes()) {
        return (body, None);
    }
    let Ok(text) = std::str::from_utf8(bytes) else {
        return (body, None);
    };
    let Ok(Members(members)) = serde_json::from_str::<Members>(text) else {
        return (body, None);
    };
    let mut callback = None;
    let mut out = String::with_capacity(text.len());
    out.push('{');
    for (k, v) in members {
        if k == FIELD {
            callback = Some(v.to_owned());
            continue;
        }
        if out.len() > 1 {
            out.push(',');
        }
        out.push_str(&serde_json::to_string(&k).unwrap_or_default());
        out.push(':');
        out.push_str(v.get());
    }
    out.push('}');
    match callback {
        Some(c) => (Ok(Bytes::from(out)), Some(c)),
        None => (body, None),
    }
}

/// A JSON object's members in order, values unparsed.
struct Members<'a>(Vec<(String, &'a RawValue)>);

impl<'de> Deserialize<'de> for Members<'de> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = Members<'de>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a JSON object")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut m: A,
            ) -> Result<Self::Value, A::Error> {
                let mut v = Vec::new();
                while let Some(e) = m.next_entry::<String, &'de RawValue>()? {
                    v.push(e);
                }
                Ok(Members(v))
            }
        }
        d.deserialize_map(V)
    }
}
