//! The API's timestamps (`created_at`, `started_at`, `finished_at`): UTC RFC 3339 with
//! milliseconds, `YYYY-MM-DDTHH:MM:SS.mmmZ`, written and read back with humantime.
use std::time::{Duration, SystemTime, UNIX_EPOCH};

/// The last millisecond humantime can write (9999-12-31T23:59:59.999Z).
const LAST: Duration = Duration::from_millis(253_402_300_800_000 - 1);

/// A UTC RFC 3339 timestamp with milliseconds; a time before 1970 is written as the epoch,
/// one past 9999 as the last millisecond of 9999.
pub fn rfc3339(t: SystemTime) -> String {
    let t = t.clamp(UNIX_EPOCH, UNIX_EPOCH + LAST);
    humantime::format_rfc3339_millis(t).to_string()
}

/// Parse a timestamp [`rfc3339`] writes (`None` if `s` is not an RFC 3339 UTC time).
pub fn parse_rfc3339(s: &str) -> Option<SystemTime> {
    humantime::parse_rfc3339(s).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_documented_format() {
        let t = UNIX_EPOCH + Duration::from_millis(1_797_727_775_123);
        assert_eq!(rfc3339(t), "2026-12-20T00:49:35.123Z");
        assert_eq!(rfc3339(UNIX_EPOCH), "1970-01-01T00:00:00.000Z");
        assert_eq!(
            rfc3339(UNIX_EPOCH + Duration::from_millis(1_709_251_199_123)),
            "2024-02-29T23:59:59.123Z"
        );
        // Before 1970 (a clock set back): the epoch, as before.
        assert_eq!(
            rfc3339(UNIX_EPOCH - Duration::from_secs(1)),
            "1970-01-01T00:00:00.000Z"
        );
    }

    #[test]
    fn parse_reads_back_what_rfc3339_writes() {
        let now = SystemTime::now().duration_since(UNIX_EPOCH).unwrap();
        let mut ms = vec![0, 1, 1_709_251_199_123, 1_797_727_775_123];
        ms.push(now.as_millis() as u64);
        for ms in ms {
            let t = UNIX_EPOCH + Duration::from_millis(ms);
            assert_eq!(parse_rfc3339(&rfc3339(t)), Some(t), "{ms}");
        }
        for bad in [
            "not a time",
            "",
            "2024-02-29T23:59:59.123",
            "2024-02-30T00:00:00.000Z",
        ] {
            assert_eq!(parse_rfc3339(bad), None, "{bad}");
        }
    }
}
