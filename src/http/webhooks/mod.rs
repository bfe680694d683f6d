//! Completion webhooks: a job submitted with a `callback_url` is POSTed, once it has ended,
//! to that URL, signed as the Standard Webhooks specification describes.
//!
//! * [`split_callback`] takes `callback_url` out of the request body before the scenario is
//!   parsed (the library knows nothing of webhooks);
//! * [`Webhooks::prepare`] refuses (422) a URL that is not allowed, or any URL when no secret
//!   is configured, and bounds the pending deliveries;
//! * [`deliver`] runs one delivery per job on the async runtime (never on a solver thread):
//!   the body is the job's final event data, retried with backoff, same `webhook-id`;
//! * [`WebhookStatus`] is the delivery's state, shown as the job's `webhook` field;
//! * every delivery starts in [`Webhooks::deliver`], from the job store that holds the job (its
//!   part is in `JobStore::submit`'s contract): the memory store at acceptance; with a shared
//!   store, the replica that ends the job delivers it and saves each change of the record in a [`Ledger`] under a lease: should it die, another
//!   replica takes the delivery over where it was, with the same `webhook-id`.
pub mod allow;
mod args;
mod callback;
pub mod deliver;
mod hub;
pub mod sign;

pub use crate::http::jobs::webhook::{DeliveryRecord, DeliveryState, Held, Ledger, WebhookStatus};
pub use allow::Allowed;
pub use args::{WebhookConfig, FIELD};
pub use callback::{fingerprint, split_callback};
pub use hub::{CallbackError, Hold, Pending, Webhooks};
pub use sign::SigningKey;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::http::config::WebhookArgs;
    use crate::http::Metrics;
    use axum::body::Bytes;
    use clap::Parser;
    use serde_json::value::RawValue;
    use std::sync::Arc;
    use std::time::Duration;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        hooks: WebhookArgs,
    }

    #[test]
    fn only_a_memory_store_counts_pending_callbacks_here() {
        let mut c = WebhookArgs::default().validate().unwrap();
        c.key = Some(SigningKey::parse("whsec_MfKQ9r8GKYqrTwjUPD8ILPZIo2LaLaSw").unwrap());
        c.allow = vec![Allowed::parse("127.0.0.1").unwrap()];
        let url = || Some(RawValue::from_string(r#""http://127.0.0.1:9/h""#.into()).unwrap());
        let m = Arc::new(Metrics::default());
        let shared = Webhooks::new(c.clone(), true, m.clone());
        let p = shared.prepare(url()).unwrap().unwrap();
        assert_eq!(
            (p.url().as_str(), shared.pending()),
            ("http://127.0.0.1:9/h", 0)
        );
        let memory = Webhooks::new(c, false, m);
        let p = memory.prepare(url()).unwrap().unwrap();
        assert_eq!(memory.pending(), 1);
        drop(p);
        assert_eq!(memory.pending(), 0);
    }

    #[test]
    fn flag_defaults_are_the_documented_ones() {
        let c = Cli::try_parse_from(["uavplan"]).unwrap().hooks;
        let d = WebhookArgs::default();
        assert_eq!(format!("{c:?}"), format!("{d:?}"));
        let v = d.validate().unwrap();
        assert!(v.key.is_none() && v.allow.is_empty());
        assert_eq!(
            (v.max_attempts, v.concurrency, v.max_pending),
            (8, 16, 1024)
        );
        assert_eq!(
            (v.base_delay, v.max_delay, v.timeout),
            (
                Duration::from_secs(1),
                Duration::from_secs(60),
                Duration::from_secs(10)
            )
        );
        let c = Cli::try_parse_from(["uavplan", "--webhook-allow", "a.example,b.example:8080"])
            .unwrap()
            .hooks
            .validate()
            .unwrap();
        assert_eq!(c.allow.len(), 2);
        assert_eq!(c.allow[1].port, Some(8080));
        let e = Cli::try_parse_from(["uavplan", "--webhook-max-attempts", "0"])
            .unwrap()
            .hooks
            .validate()
            .unwrap_err();
        assert_eq!(e.flag, "webhook-max-attempts");
    }

    fn split(s: &str) -> (String, Option<String>) {
        let (b, c) = split_callback(Ok(Bytes::from(s.to_string())));
        (
            String::from_utf8(b.ok().unwrap().to_vec()).unwrap(),
            c.map(|c| c.get().to_string()),
        )
    }

    #[test]
    fn takes_the_member_out_and_keeps_the_rest_as_sent() {
        let (b, c) = split(r#"{"start":[0, 1e-3],"callback_url":"http://h/x","goal":[1,1]}"#);
        assert_eq!(b, r#"{"start":[0, 1e-3],"goal":[1,1]}"#);
        assert_eq!(c.as_deref(), Some(r#""http://h/x""#));
        // Only at the top level; anything else passes through.
        let nested = r#"{"metadata":{"callback_url":"x"}}"#;
        assert_eq!(split(nested), (nested.to_string(), None));
        assert_eq!(split("[1,2]"), ("[1,2]".to_string(), None));
        assert_eq!(split(r#"{"callback_url":"#).1, None);
        let (b, c) = split(r#"{"callback_url":5}"#);
        assert_eq!((b.as_str(), c.as_deref()), ("{}", Some("5")));
    }
}
