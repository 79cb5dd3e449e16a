//! The `.ldx` beside a `.ld`: XML that MoTeC i2 keeps laps in. Read: the beacon markers
//! (`<Marker ... Time="83.5e+06"/>`, microseconds on the log's clock) and the details
//! (`<String Id="Fastest Lap" Value="2"/>`). A hand scan of those two elements, not an
//! XML crate: nothing else in the file is read, attribute values are the only text, and
//! the scan is bounded by the file (itself capped at [`MAX_LDX_BYTES`]).

use crate::frame::MAX_TIMESTAMP_NS;

/// Largest `.ldx` read; real ones are a few kilobytes.
pub const MAX_LDX_BYTES: u64 = 16 << 20;
/// Most beacons kept (a lap a second for four hours is far fewer).
pub const MAX_BEACONS: usize = 100_000;
/// Most detail entries kept.
pub const MAX_DETAILS: usize = 64;

/// What an `.ldx` says.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Ldx {
    /// Beacon times, ns on the log's clock, in file order.
    pub beacons_ns: Vec<i64>,
    /// The details, `(Id, Value)` in file order (`Fastest Lap`, `Fastest Time`, ...).
    pub details: Vec<(String, String)>,
    /// Markers skipped, with why (the first few).
    pub skipped: Vec<String>,
}

/// Reads an `.ldx`'s text; `Err` says why it is not one.
pub fn parse(text: &str) -> Result<Ldx, String> {
    if !text.contains("<LDXFile") {
        return Err("it has no `<LDXFile>` element".into());
    }
    let mut ldx = Ldx::default();
    let mut rest = text;
    while let Some(open) = rest.find('<') {
        rest = &rest[open + 1..];
        let end = rest
            .find('>')
            .ok_or("an element is not closed (`>` missing)")?;
        let element = &rest[..end];
        rest = &rest[end + 1..];
        let name_end = element
            .find(|c: char| c.is_ascii_whitespace() || c == '/')
            .unwrap_or(element.len());
        match &element[..name_end] {
            "Marker" => match attribute(element, "Time").map(|t| marker_ns(&t)) {
                Some(Ok(ns)) if ldx.beacons_ns.len() < MAX_BEACONS => ldx.beacons_ns.push(ns),
                Some(Ok(_)) => {}
                Some(Err(why)) if ldx.skipped.len() < 10 => ldx.skipped.push(why),
                None if ldx.skipped.len() < 10 => {
                    ldx.skipped.push("a marker without a `Time`".into())
                }
                _ => {}
            },
            "String" | "Numeric" if ldx.details.len() < MAX_DETAILS => {
                if let (Some(id), Some(value)) =
                    (attribute(element, "Id"), attribute(element, "Value"))
                {
                    let unit = attribute(element, "Unit").unwrap_or_default();
                    let value = if unit.is_empty() {
                        value
                    } else {
                        format!("{value} {unit}")
                    };
                    ldx.details.push((id, value));
                }
            }
            _ => {}
        }
    }
    Ok(ldx)
}

/// A marker's `Time` (microseconds, often `1.10018e+09`) in ns.
fn marker_ns(time: &str) -> Result<i64, String> {
    let us: f64 = time
        .trim()
        .parse()
        .map_err(|_| format!("marker time `{time}` is not a number"))?;
    // Within every reader's bound on times, so no later difference of two overflows.
    let ns = (us * 1000.0).round();
    if !ns.is_finite() || ns.abs() > MAX_TIMESTAMP_NS as f64 {
        return Err(format!(
            "marker time `{time}` us is out of range (at most {} us either way)",
            MAX_TIMESTAMP_NS / 1000
        ));
    }
    Ok(ns as i64)
}

/// The value of attribute `name` in an element's text (`Marker Name="1" Time="5e6"`),
/// entities decoded.
fn attribute(element: &str, name: &str) -> Option<String> {
    let mut rest = element;
    loop {
        let at = rest.find(name)?;
        let before_ok = at == 0 || rest[..at].ends_with(|c: char| c.is_ascii_whitespace());
        let after = rest[at + name.len()..].trim_start();
        rest = &rest[at + name.len()..];
        if !before_ok {
            continue;
        }
        let Some(after) = after.strip_prefix('=') else {
            continue;
        };
        let after = after.trim_start();
        let quote = after.chars().next().filter(|&q| q == '"' || q == '\'')?;
        let body = &after[1..];
        let close = body.find(quote)?;
        return Some(unescape(&body[..close]));
    }
}

fn unescape(text: &str) -> String {
    text.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&apos;", "'")
        .replace("&amp;", "&")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn beacons_and_the_fastest_lap_are_read() {
        let text = r#"<?xml version="1.0"?>
<LDXFile Locale="English_Australia.1252" DefaultLocale="C" Version="1.6">
 <Layers>
  <Layer>
   <MarkerBlock>
    <MarkerGroup Name="Beacons" Index="3">
     <Marker Version="100" ClassName="BCN" Name="Manual.1" Flags="77" Time="8.35e+07"/>
     <Marker Version="100" ClassName="BCN" Name="Manual.2" Flags="77" Time="1.70123e+08"/>
     <Marker Version="100" ClassName="BCN" Name="Manual.3" Flags="77" Time="soon"/>
    </MarkerGroup>
   </MarkerBlock>
  </Layer>
  <Details>
   <String Id="Total Laps" Value="3"/>
   <String Id="Fastest Time" Value="1:26.623"/>
   <String Id="Fastest Lap" Value="2"/>
   <Numeric Id="Track Length" Value="1.2" Unit="km"/>
   <String Id="Note" Value="A &amp; B"/>
  </Details>
 </Layers>
</LDXFile>"#;
        let ldx = parse(text).unwrap();
        assert_eq!(ldx.beacons_ns, vec![83_500_000_000, 170_123_000_000]);
        assert_eq!(ldx.skipped, vec!["marker time `soon` is not a number"]);
        assert_eq!(
            ldx.details,
            vec![
                ("Total Laps".into(), "3".into()),
                ("Fastest Time".into(), "1:26.623".into()),
                ("Fastest Lap".into(), "2".into()),
                ("Track Length".into(), "1.2 km".into()),
                ("Note".into(), "A & B".into()),
            ]
        );
    }

    #[test]
    fn regression_marker_times_past_the_timestamp_bound_are_skipped() {
        // 5e15 us = 5e18 ns: under the old 9e18 bound, over MAX_TIMESTAMP_NS (~4.3e18).
        let ldx = parse(
            "<LDXFile><Marker Time=\"5e15\"/><Marker Time=\"-5e15\"/><Marker Time=\"4e15\"/></LDXFile>",
        )
        .unwrap();
        assert_eq!(ldx.beacons_ns, vec![4_000_000_000_000_000_000]);
        assert_eq!(ldx.skipped.len(), 2);
        assert!(ldx.skipped[0].contains("out of range"), "{:?}", ldx.skipped);
    }

    #[test]
    fn what_is_not_an_ldx_is_refused_without_a_panic() {
        assert!(parse("hello").unwrap_err().contains("LDXFile"));
        assert!(parse("<LDXFile <Marker Time=\"1").is_err());
        for cut in 0..40 {
            let text = &"<LDXFile><Marker Time=\"5\"/><String Id=\"a\" Value=\"b\"/>"[..cut];
            let _ = parse(text);
        }
        let ldx = parse("<LDXFile><Marker Times=\"1\" Time = '2e3'/></LDXFile>").unwrap();
        assert_eq!(ldx.beacons_ns, vec![2_000_000]);
    }
}
