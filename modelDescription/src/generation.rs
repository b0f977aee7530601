//! The `generationDateAndTime` of a build, reproducible: the time of the commit being built,
//! not the time of the build, so two builds of one commit give byte-identical FMUs.
//!
//! `SOURCE_DATE_EPOCH` (the reproducible-builds convention, seconds since 1970 UTC) wins when
//! set; otherwise the committer time of `HEAD` (`git log -1 --format=%ct`); with neither (a
//! source tarball without git), no date is written rather than a wrong one.

use std::path::Path;
use std::process::Command;

/// Seconds since 1970-01-01 UTC as xs:dateTime in UTC ("2026-01-02T03:04:05Z").
pub fn utc_date_time(epoch_s: i64) -> String {
    let days = epoch_s.div_euclid(86_400);
    let secs = epoch_s.rem_euclid(86_400);
    // Civil date from days since 1970-01-01 (proleptic Gregorian; H. Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        secs / 3600,
        secs / 60 % 60,
        secs % 60
    )
}

/// The build's source date for the repository at `root`, as xs:dateTime (see the module doc).
pub fn source_date(root: &Path) -> Option<String> {
    let epoch = match std::env::var("SOURCE_DATE_EPOCH") {
        Ok(text) => text.trim().parse::<i64>().ok()?,
        Err(_) => {
            let out = Command::new("git")
                .current_dir(root)
                .args(["log", "-1", "--format=%ct"])
                .output()
                .ok()?;
            if !out.status.success() {
                return None;
            }
            String::from_utf8(out.stdout)
                .ok()?
                .trim()
                .parse::<i64>()
                .ok()?
        }
    };
    Some(utc_date_time(epoch))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn epoch_seconds_to_utc() {
        assert_eq!(utc_date_time(0), "1970-01-01T00:00:00Z");
        // `date -u -d @951782400`: 2000-02-29 00:00:00 (a leap day of a century leap year).
        assert_eq!(utc_date_time(951_782_400), "2000-02-29T00:00:00Z");
        // `date -u -d @1798761599`: 2026-12-31 23:59:59.
        assert_eq!(utc_date_time(1_798_761_599), "2026-12-31T23:59:59Z");
        assert_eq!(utc_date_time(-1), "1969-12-31T23:59:59Z");
    }
}
