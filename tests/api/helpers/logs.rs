//! The WARN and ERROR lines of the in-process services, captured for the tests to read: one
//! subscriber for the whole test process (tests run at once: filter the lines by job id).
#![allow(dead_code)]
use std::sync::{Mutex, OnceLock};

use serde_json::{Map, Value};
use tracing::field::{Field, Visit};
use tracing_subscriber::layer::{Context, SubscriberExt};
use tracing_subscriber::util::SubscriberInitExt;
use tracing_subscriber::Layer;

/// One captured line: its level and its fields (`message` among them).
#[derive(Clone, Debug)]
pub struct Line {
    pub level: tracing::Level,
    pub fields: Map<String, Value>,
}

impl Line {
    /// The message.
    pub fn message(&self) -> &str {
        self.fields
            .get("message")
            .and_then(Value::as_str)
            .unwrap_or("")
    }

    /// A field as a string (a number as its digits).
    pub fn field(&self, name: &str) -> Option<String> {
        match self.fields.get(name)? {
            Value::String(s) => Some(s.clone()),
            v => Some(v.to_string()),
        }
    }
}

static LINES: OnceLock<Mutex<Vec<Line>>> = OnceLock::new();

/// Start capturing (once per process; later calls do nothing).
pub fn capture() {
    LINES.get_or_init(|| {
        let _ = tracing_subscriber::registry()
            .with(Capture.with_filter(tracing_subscriber::filter::LevelFilter::WARN))
            .try_init();
        Mutex::new(Vec::new())
    });
}

/// The lines captured so far whose message starts with `prefix`.
pub fn lines_starting(prefix: &str) -> Vec<Line> {
    let Some(lines) = LINES.get() else {
        return Vec::new();
    };
    let lines = lines.lock().unwrap_or_else(|e| e.into_inner());
    lines
        .iter()
        .filter(|l| l.message().starts_with(prefix))
        .cloned()
        .collect()
}

struct Capture;

impl<S: tracing::Subscriber> Layer<S> for Capture {
    fn on_event(&self, event: &tracing::Event<'_>, _: Context<'_, S>) {
        let mut fields = Fields(Map::new());
        event.record(&mut fields);
        let line = Line {
            level: *event.metadata().level(),
            fields: fields.0,
        };
        if let Some(lines) = LINES.get() {
            lines.lock().unwrap_or_else(|e| e.into_inner()).push(line);
        }
    }
}

struct Fields(Map<String, Value>);

impl Visit for Fields {
    fn record_str(&mut self, field: &Field, value: &str) {
        self.0.insert(field.name().into(), value.into());
    }
    fn record_u64(&mut self, field: &Field, value: u64) {
        self.0.insert(field.name().into(), value.into());
    }
    fn record_i64(&mut self, field: &Field, value: i64) {
        self.0.insert(field.name().into(), value.into());
    }
    fn record_debug(&mut self, field: &Field, value: &dyn std::fmt::Debug) {
        self.0
            .insert(field.name().into(), format!("{value:?}").into());
    }
}
