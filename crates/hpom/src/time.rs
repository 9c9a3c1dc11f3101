//! UTC instants: ISO 8601 text with milliseconds at the edges, `f64` seconds inside.
//!
//! An [`Utc`] is POSIX time (seconds since 1970-01-01T00:00:00Z, leap seconds not counted),
//! which is what ISO 8601 UTC stamps denote. Astronomy needs Terrestrial Time; [`Utc::tt_jd`]
//! adds TAI−UTC from the IERS leap-second table and TT−TAI = 32.184 s. Everything here is pure
//! arithmetic (the civil-calendar conversions follow H. Hinnant, "chrono-compatible low-level
//! date algorithms").

use serde::{Deserialize, Serialize};
use std::fmt;

/// A UTC instant as POSIX seconds.
#[derive(Clone, Copy, Debug, PartialEq, PartialOrd, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct Utc(pub f64);

impl schemars::JsonSchema for Utc {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "UtcTime".into()
    }

    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        schemars::json_schema!({
            "type": "string",
            "description": "A UTC instant in ISO 8601, e.g. 2019-12-23T22:31:50.000Z",
            "pattern": "^\\d{4}-\\d{2}-\\d{2}T\\d{2}:\\d{2}(:\\d{2}(\\.\\d+)?)?(Z|[+-]\\d{2}:?\\d{2})$"
        })
    }
}

/// Why a text is not an ISO 8601 UTC instant.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("'{text}' is not an ISO 8601 UTC time (e.g. 2019-12-23T22:31:50.000Z): {why}")]
pub struct TimeError {
    /// The text given.
    pub text: String,
    /// What is wrong with it.
    pub why: &'static str,
}

/// Days since 1970-01-01 of a proleptic Gregorian date.
fn days_from_civil(y: i64, m: i64, d: i64) -> i64 {
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let mp = (m + 9) % 12;
    let doy = (153 * mp + 2) / 5 + d - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

/// The date of a day count since 1970-01-01.
fn civil_from_days(z: i64) -> (i64, i64, i64) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let y = yoe + era * 400;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    (if m <= 2 { y + 1 } else { y }, m, d)
}

fn days_in_month(y: i64, m: i64) -> i64 {
    match m {
        1 | 3 | 5 | 7 | 8 | 10 | 12 => 31,
        4 | 6 | 9 | 11 => 30,
        _ if (y % 4 == 0 && y % 100 != 0) || y % 400 == 0 => 29,
        _ => 28,
    }
}

/// TAI−UTC (s) from each date on (IERS Bulletin C), as (POSIX day, seconds).
const LEAP_SECONDS: [(i64, f64); 28] = [
    (730, 10.0),   // 1972-01-01
    (912, 11.0),   // 1972-07-01
    (1096, 12.0),  // 1973-01-01
    (1461, 13.0),  // 1974-01-01
    (1826, 14.0),  // 1975-01-01
    (2191, 15.0),  // 1976-01-01
    (2557, 16.0),  // 1977-01-01
    (2922, 17.0),  // 1978-01-01
    (3287, 18.0),  // 1979-01-01
    (3652, 19.0),  // 1980-01-01
    (4199, 20.0),  // 1981-07-01
    (4564, 21.0),  // 1982-07-01
    (4929, 22.0),  // 1983-07-01
    (5660, 23.0),  // 1985-07-01
    (6574, 24.0),  // 1988-01-01
    (7305, 25.0),  // 1990-01-01
    (7670, 26.0),  // 1991-01-01
    (8217, 27.0),  // 1992-07-01
    (8582, 28.0),  // 1993-07-01
    (8947, 29.0),  // 1994-07-01
    (9496, 30.0),  // 1996-01-01
    (10043, 31.0), // 1997-07-01
    (10592, 32.0), // 1999-01-01
    (13149, 33.0), // 2006-01-01
    (14245, 34.0), // 2009-01-01
    (15522, 35.0), // 2012-07-01
    (16617, 36.0), // 2015-07-01
    (17167, 37.0), // 2017-01-01
];

impl Utc {
    /// Parses `YYYY-MM-DDTHH:MM[:SS[.fff]]` followed by `Z` or a `±HH:MM` offset.
    pub fn parse(text: &str) -> Result<Utc, TimeError> {
        let err = |why| TimeError {
            text: text.to_string(),
            why,
        };
        let b = text.trim().as_bytes();
        let num = |s: &[u8]| -> Option<i64> {
            if s.is_empty() || !s.iter().all(u8::is_ascii_digit) {
                return None;
            }
            std::str::from_utf8(s).ok()?.parse().ok()
        };
        if b.len() < 16 || b[4] != b'-' || b[7] != b'-' || !(b[10] == b'T' || b[10] == b' ') {
            return Err(err("expected YYYY-MM-DDTHH:MM"));
        }
        let y = num(&b[0..4]).ok_or_else(|| err("bad year"))?;
        let mo = num(&b[5..7]).ok_or_else(|| err("bad month"))?;
        let d = num(&b[8..10]).ok_or_else(|| err("bad day"))?;
        let h = num(&b[11..13]).ok_or_else(|| err("bad hour"))?;
        if b[13] != b':' {
            return Err(err("expected ':' after the hour"));
        }
        let mi = num(&b[14..16]).ok_or_else(|| err("bad minute"))?;
        let mut i = 16;
        let mut sec = 0.0;
        if i < b.len() && b[i] == b':' {
            let start = i + 1;
            i = start;
            while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'.') {
                i += 1;
            }
            let s = std::str::from_utf8(&b[start..i]).map_err(|_| err("bad seconds"))?;
            if s.len() < 2 || s.starts_with('.') {
                return Err(err("bad seconds"));
            }
            sec = s.parse::<f64>().map_err(|_| err("bad seconds"))?;
        }
        let rest = &b[i..];
        let offset = match rest {
            b"Z" | b"z" => 0,
            [sign @ (b'+' | b'-'), hh @ ..] => {
                let digits: Vec<u8> = hh.iter().copied().filter(|c| *c != b':').collect();
                if digits.len() != 4 {
                    return Err(err("bad offset"));
                }
                let oh = num(&digits[0..2]).ok_or_else(|| err("bad offset"))?;
                let om = num(&digits[2..4]).ok_or_else(|| err("bad offset"))?;
                let o = oh * 3600 + om * 60;
                if *sign == b'-' { -o } else { o }
            }
            [] => return Err(err("missing time zone: end with Z")),
            _ => return Err(err("unexpected text after the time")),
        };
        if !(1..=12).contains(&mo) || d < 1 || d > days_in_month(y, mo) {
            return Err(err("no such date"));
        }
        if h > 23 || mi > 59 || !(0.0..61.0).contains(&sec) {
            return Err(err("no such time of day"));
        }
        let days = days_from_civil(y, mo, d);
        let t = (days * 86_400 + h * 3600 + mi * 60 - offset) as f64 + sec;
        Ok(Utc(t))
    }

    /// `YYYY-MM-DDTHH:MM:SS.fffZ`, rounded to the millisecond.
    pub fn to_iso(self) -> String {
        if !self.0.is_finite() {
            return "invalid-time".into();
        }
        let ms = (self.0 * 1000.0).round() as i64;
        let days = ms.div_euclid(86_400_000);
        let rem = ms.rem_euclid(86_400_000);
        let (y, m, d) = civil_from_days(days);
        let (h, rem) = (rem / 3_600_000, rem % 3_600_000);
        let (mi, rem) = (rem / 60_000, rem % 60_000);
        let (s, ms) = (rem / 1000, rem % 1000);
        format!("{y:04}-{m:02}-{d:02}T{h:02}:{mi:02}:{s:02}.{ms:03}Z")
    }

    /// `YYYY-DDDTHH:MM:SS.fff` (day of year, UTC, no zone letter), rounded to the
    /// millisecond: the absolute time tags of AMMOS sequences (SeqJSON, SEQGEN).
    pub fn to_doy(self) -> String {
        if !self.0.is_finite() {
            return "invalid-time".into();
        }
        let ms = (self.0 * 1000.0).round() as i64;
        let days = ms.div_euclid(86_400_000);
        let rem = ms.rem_euclid(86_400_000);
        let (y, _, _) = civil_from_days(days);
        let doy = days - days_from_civil(y, 1, 1) + 1;
        let (h, rem) = (rem / 3_600_000, rem % 3_600_000);
        let (mi, rem) = (rem / 60_000, rem % 60_000);
        let (s, ms) = (rem / 1000, rem % 1000);
        format!("{y:04}-{doy:03}T{h:02}:{mi:02}:{s:02}.{ms:03}")
    }

    /// This instant plus `seconds`.
    pub fn plus(self, seconds: f64) -> Utc {
        Utc(self.0 + seconds)
    }

    /// Seconds from `earlier` to this instant.
    pub fn since(self, earlier: Utc) -> f64 {
        self.0 - earlier.0
    }

    /// Whether the instant falls on a whole second (to the millisecond).
    pub fn is_whole_second(self) -> bool {
        ((self.0 * 1000.0).round() as i64).rem_euclid(1000) == 0
    }

    /// TAI−UTC at this instant (10 s before 1972, when UTC was not yet in whole seconds).
    pub fn tai_minus_utc(self) -> f64 {
        let day = (self.0 / 86_400.0).floor() as i64;
        LEAP_SECONDS
            .iter()
            .rev()
            .find(|(from, _)| day >= *from)
            .map_or(10.0, |(_, s)| *s)
    }

    /// The Julian date in Terrestrial Time (TT = UTC + (TAI−UTC) + 32.184 s).
    pub fn tt_jd(self) -> f64 {
        2_440_587.5 + (self.0 + self.tai_minus_utc() + 32.184) / 86_400.0
    }
}

impl fmt::Display for Utc {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.to_iso())
    }
}

impl TryFrom<String> for Utc {
    type Error = TimeError;
    fn try_from(s: String) -> Result<Self, Self::Error> {
        Utc::parse(&s)
    }
}

impl From<Utc> for String {
    fn from(t: Utc) -> String {
        t.to_iso()
    }
}

/// A duration in seconds as `1h02m03.500s` style text for operators.
pub fn human_duration(seconds: f64) -> String {
    if !seconds.is_finite() {
        return "∞".into();
    }
    let neg = seconds < 0.0;
    let ms = (seconds.abs() * 1000.0).round() as i64;
    let sign = if neg { "-" } else { "" };
    if ms < 60_000 {
        return format!("{sign}{:.3}s", ms as f64 / 1000.0);
    }
    // Whole seconds above a minute, rounded before splitting (59.6 s is 1m00s, not 0m60s).
    let secs = (ms + 500) / 1000;
    let (h, m, s) = (secs / 3600, (secs / 60) % 60, secs % 60);
    if h > 0 {
        format!("{sign}{h}h{m:02}m{s:02}s")
    } else {
        format!("{sign}{m}m{s:02}s")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn durations_for_operators_carry_no_sixty() {
        assert_eq!(human_duration(7199.999), "2h00m00s");
        assert_eq!(human_duration(119.6), "2m00s");
        assert_eq!(human_duration(3725.0), "1h02m05s");
        assert_eq!(human_duration(59.9996), "1m00s");
        assert_eq!(human_duration(1.5), "1.500s");
        assert_eq!(human_duration(-90.0), "-1m30s");
    }

    #[test]
    fn round_trips_with_milliseconds() {
        let t = Utc::parse("2019-12-23T22:31:50Z").unwrap();
        assert_eq!(t.0, 1_577_140_310.0);
        assert_eq!(t.to_iso(), "2019-12-23T22:31:50.000Z");
        let u = Utc::parse("2019-12-24T09:30:00.001Z").unwrap();
        assert_eq!(u.to_iso(), "2019-12-24T09:30:00.001Z");
        assert_eq!(
            Utc::parse("2019-12-24T01:30:00+08:00").unwrap().to_iso(),
            "2019-12-23T17:30:00.000Z"
        );
        assert_eq!(Utc(-1.5).to_iso(), "1969-12-31T23:59:58.500Z");
    }

    #[test]
    fn rejects_bad_text() {
        for bad in [
            "2019-13-01T00:00Z",
            "2019-02-29T00:00Z",
            "2019-12-23",
            "2019-12-23T22:31:50",
            "2019-12-23T25:00Z",
            "yesterday",
            "2019-12-23T22:31:50Zjunk",
        ] {
            assert!(Utc::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn terrestrial_time_has_the_leap_seconds() {
        let t = Utc::parse("2019-12-24T00:00:00Z").unwrap();
        assert_eq!(t.tai_minus_utc(), 37.0);
        // JD of 2019-12-24T00:00 UTC is 2458841.5; TT is 69.184 s later.
        assert!((t.tt_jd() - (2_458_841.5 + 69.184 / 86_400.0)).abs() < 1e-9);
        assert_eq!(
            Utc::parse("2016-12-31T12:00Z").unwrap().tai_minus_utc(),
            36.0
        );
    }

    #[test]
    fn durations_read_like_an_operator_writes_them() {
        assert_eq!(human_duration(12_000.0), "3h20m00s");
        assert_eq!(human_duration(310.0), "5m10s");
        assert_eq!(human_duration(0.001), "0.001s");
    }
}
