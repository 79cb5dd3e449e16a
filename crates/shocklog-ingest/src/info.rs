//! What a log says about its session, beyond its signals: when and where it was
//! recorded, by whom, on what. Each reader fills what its format carries (MCAP metadata
//! records, CSV preambles, MoTeC headers); the analysis passes it to summary.json and
//! the report. Every string is the log's own and is escaped where it lands.

use serde::Serialize;

/// The session's description, as the log gives it. Empty fields are not known.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct SessionInfo {
    /// Start of the recording, ISO 8601 (`2026-06-14T10:32:05+02:00` where the log gives
    /// an offset, no offset where it gives local time only, `Z` for UTC).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub start_time: Option<String>,
    /// Track or venue.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub venue: Option<String>,
    /// Driver.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub driver: Option<String>,
    /// Vehicle as the log names it (not the vehicle file).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub vehicle: Option<String>,
    /// Event (race weekend, test day).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub event: Option<String>,
    /// Session within the event.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub session: Option<String>,
    /// Free comment.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub comment: Option<String>,
    /// Logging device (type, serial).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub device: Option<String>,
    /// Beacon (lap marker) times on the log's clock, ns, in the log's order: a MoTeC
    /// `.ldx`'s markers.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub beacons_ns: Vec<i64>,
    /// Further key/value pairs the log carries, in its order.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub extra: Vec<(String, String)>,
}

impl SessionInfo {
    /// Whether nothing is known.
    pub fn is_empty(&self) -> bool {
        *self == SessionInfo::default()
    }

    /// Sets the field a key names (`venue`, `track`, `driver`, `vehicle`, `car`, `event`,
    /// `session`, `comment`, `device`, `logger`, `start_time`, `date`; any case, `-`, `_`
    /// or space between words), or keeps the pair in `extra`. An empty value is ignored.
    pub fn set(&mut self, key: &str, value: &str) {
        let value = value.trim();
        if value.is_empty() {
            return;
        }
        let normal: String = key
            .trim()
            .chars()
            .filter(|c| !matches!(c, '-' | '_' | ' '))
            .flat_map(char::to_lowercase)
            .collect();
        let slot = match normal.as_str() {
            "starttime" | "start" | "datetime" | "date" => &mut self.start_time,
            "venue" | "track" | "circuit" => &mut self.venue,
            "driver" => &mut self.driver,
            "vehicle" | "car" => &mut self.vehicle,
            "event" => &mut self.event,
            "session" => &mut self.session,
            "comment" | "comments" | "notes" => &mut self.comment,
            "device" | "logger" => &mut self.device,
            _ => {
                self.extra.push((key.trim().to_string(), value.to_string()));
                return;
            }
        };
        if slot.is_none() {
            *slot = Some(value.to_string());
        } else {
            self.extra.push((key.trim().to_string(), value.to_string()));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_name_fields_in_any_spelling_and_the_rest_is_kept() {
        let mut info = SessionInfo::default();
        info.set("Venue", " Hockenheim ");
        info.set("start_time", "2026-06-14T10:32:05+02:00");
        info.set("Driver", "A. Driver");
        info.set("track", "second venue");
        info.set("Ambient Temp", "21 C");
        info.set("event", "");
        assert_eq!(info.venue.as_deref(), Some("Hockenheim"));
        assert_eq!(
            info.start_time.as_deref(),
            Some("2026-06-14T10:32:05+02:00")
        );
        assert_eq!(info.driver.as_deref(), Some("A. Driver"));
        assert_eq!(info.event, None);
        assert_eq!(
            info.extra,
            vec![
                ("track".to_string(), "second venue".to_string()),
                ("Ambient Temp".to_string(), "21 C".to_string()),
            ]
        );
        assert!(!info.is_empty());
        assert!(SessionInfo::default().is_empty());
    }
}
