//! `--clicks`: damper setpoints that replace the vehicle file's for a session (the car
//! as fitted when it was logged, or as a simulation should run it), per axle.
//!
//! The spec is comma separated `key=value` pairs:
//! - `front.corner=C/R`, `rear.corner=C/R`: the two corner dampers of that axle;
//! - `front.heave=C/R`, `rear.heave=C/R`: that axle's heave damper, or `=none` to remove
//!   it (the heave spring stays);
//! - `corner=C/R`, `heave=C/R|none`: both axles at once (the older form). An axle key
//!   wins over these for its axle wherever it stands: `corner=3/4,rear.corner=5/6` and
//!   `rear.corner=5/6,corner=3/4` both give front 3/4, rear 5/6.
//!
//! A key given twice is refused, naming it. [`ClicksOverride`]'s `Display` writes the
//! canonical per-axle form, which parses back to the same value.

use crate::file::shown;
use crate::limits::MAX_CLICKS_SPEC_BYTES;
use crate::{AxleId, Clicks, DamperModel, Direction, PerAxle, Vehicle};
use std::fmt;

/// The keys a spec accepts, in the words of the error messages.
const ACCEPTED_KEYS: &str =
    "`corner`, `heave`, `front.corner`, `front.heave`, `rear.corner`, `rear.heave`";

/// A `--clicks` spec that does not parse or names setpoints the dampers lack.
#[derive(Debug, thiserror::Error)]
#[error("--clicks `{spec}`: {message}")]
pub struct ClicksError {
    /// The spec, or the part of it refused.
    pub spec: String,
    /// What is wrong and what would be accepted.
    pub message: String,
}

/// Heave damper setting of one axle from `--clicks`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum HeaveOverride {
    /// As in the vehicle file.
    #[default]
    Keep,
    /// Remove the axle's heave damper (the heave spring stays): the paper's no-heave
    /// layout.
    Remove,
    /// These clicks on the axle's heave damper.
    Set(Clicks),
}

/// Clicks that replace the vehicle's on one axle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct AxleClicksOverride {
    /// Compression/rebound setpoints for the axle's two corner dampers; `None` keeps the
    /// file's.
    pub corner: Option<Clicks>,
    /// What happens to the axle's heave damper.
    pub heave: HeaveOverride,
}

/// Clicks that replace the vehicle's, per axle:
/// `front.corner=3/4,front.heave=5/6,rear.corner=4/3,rear.heave=none`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct ClicksOverride {
    /// The override of each axle.
    pub axles: PerAxle<AxleClicksOverride>,
}

/// Which axles a key sets: one, or both (the older `corner=`/`heave=` keys).
#[derive(Clone, Copy, PartialEq, Eq)]
enum Scope {
    Both,
    Axle(AxleId),
}

/// The two dampers a key can name.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Damper {
    Corner,
    Heave,
}

impl ClicksOverride {
    /// A full per-axle setting: each axle's corner clicks and its heave damper's clicks,
    /// `None` for an axle without a heave damper (written `AXLE.heave=none`, so that the
    /// spec reruns the same car even on a vehicle file that has one).
    pub fn per_axle(setting: PerAxle<(Clicks, Option<Clicks>)>) -> ClicksOverride {
        ClicksOverride {
            axles: PerAxle::from_fn(|id| {
                let (corner, heave) = setting[id];
                AxleClicksOverride {
                    corner: Some(corner),
                    heave: heave.map_or(HeaveOverride::Remove, HeaveOverride::Set),
                }
            }),
        }
    }

    /// The clicks `vehicle` is fitted with, as a full per-axle setting (see
    /// [`ClicksOverride::per_axle`]): applied to the same vehicle it changes nothing.
    pub fn fitted(vehicle: &Vehicle) -> ClicksOverride {
        ClicksOverride::per_axle(PerAxle::from_fn(|id| {
            let axle = vehicle.axle(id);
            (
                axle.corner.clicks,
                axle.heave_damper.as_ref().map(|h| h.clicks),
            )
        }))
    }

    /// Parses a spec (the module docs list the keys); a spec over
    /// [`MAX_CLICKS_SPEC_BYTES`] is refused (messages quote at most 40 characters of it).
    pub fn parse(spec: &str) -> Result<ClicksOverride, ClicksError> {
        let fail = |message: String| ClicksError {
            spec: shown(spec),
            message,
        };
        if spec.len() > MAX_CLICKS_SPEC_BYTES {
            return Err(fail(format!(
                "{} bytes: a clicks spec has at most {MAX_CLICKS_SPEC_BYTES} bytes",
                spec.len()
            )));
        }
        // What each key said, `None` where it is absent: the axle keys are merged over
        // the both-axle ones at the end, so their order does not matter.
        let mut both = Given::default();
        let mut per_axle = PerAxle::<Given>::default();
        for part in spec.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            let Some((key, value)) = part.split_once('=') else {
                return Err(fail(format!(
                    "`{}` is not `key=value`; expected e.g. `front.corner=3/4,rear.heave=none`",
                    shown(part)
                )));
            };
            let key = key.trim();
            let (scope, damper) = parse_key(key).ok_or_else(|| {
                fail(format!(
                    "unknown damper `{}`; expected {ACCEPTED_KEYS}",
                    shown(key)
                ))
            })?;
            let given = match scope {
                Scope::Both => &mut both,
                Scope::Axle(id) => &mut per_axle[id],
            };
            given.set(key, damper, value.trim()).map_err(fail)?;
        }
        let result = ClicksOverride {
            axles: PerAxle::from_fn(|id| per_axle[id].over(both)),
        };
        if result == ClicksOverride::default() {
            return Err(fail(
                "nothing to set; expected e.g. `corner=5/6,heave=none` or \
                 `front.corner=3/4,front.heave=5/6,rear.corner=4/3,rear.heave=none`"
                    .to_owned(),
            ));
        }
        Ok(result)
    }

    /// The vehicle with these clicks; each axle's setpoints are checked against that
    /// axle's dyno tables.
    pub fn apply(&self, vehicle: &Vehicle) -> Result<Vehicle, ClicksError> {
        let mut car = vehicle.clone();
        for (id, over) in self.axles.iter() {
            let axle = car.axle_mut(id);
            if let Some(clicks) = over.corner {
                check_setpoints(id, Damper::Corner, clicks, &axle.corner.damper)?;
                axle.corner.clicks = clicks;
            }
            match over.heave {
                HeaveOverride::Keep => {}
                HeaveOverride::Remove => axle.heave_damper = None,
                HeaveOverride::Set(clicks) => {
                    let Some(heave) = axle.heave_damper.as_mut() else {
                        return Err(ClicksError {
                            spec: format!("{}.heave={}", id.as_str(), Pair(clicks)),
                            message: format!("the vehicle has no {id} heave damper to set"),
                        });
                    };
                    check_setpoints(id, Damper::Heave, clicks, &heave.damper)?;
                    heave.clicks = clicks;
                }
            }
        }
        Ok(car)
    }
}

/// The canonical per-axle form: `front.corner`, `front.heave`, `rear.corner`,
/// `rear.heave`, each present only when set (`none` for a removed heave damper), comma
/// separated. [`ClicksOverride::parse`] reads it back to the same value; the default
/// (nothing set) writes an empty string, which `parse` refuses.
impl fmt::Display for ClicksOverride {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut parts = Vec::new();
        for (id, over) in self.axles.iter() {
            if let Some(clicks) = over.corner {
                parts.push(format!("{id}.corner={}", Pair(clicks)));
            }
            match over.heave {
                HeaveOverride::Keep => {}
                HeaveOverride::Remove => parts.push(format!("{id}.heave=none")),
                HeaveOverride::Set(clicks) => parts.push(format!("{id}.heave={}", Pair(clicks))),
            }
        }
        f.write_str(&parts.join(","))
    }
}

/// `C/R`, as a spec writes clicks.
struct Pair(Clicks);

impl fmt::Display for Pair {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.0.compression, self.0.rebound)
    }
}

/// What the keys of one scope said.
#[derive(Clone, Copy, Default)]
struct Given {
    corner: Option<Clicks>,
    heave: Option<HeaveOverride>,
}

impl Given {
    /// Records `key=value` (`key` as written, naming `damper`); an error for a value that
    /// is not setpoints or a damper already given.
    fn set(&mut self, key: &str, damper: Damper, value: &str) -> Result<(), String> {
        let twice = || format!("`{key}` is given twice; give each key once");
        match damper {
            Damper::Corner => {
                if self.corner.is_some() {
                    return Err(twice());
                }
                self.corner = Some(parse_pair(key, value, "")?);
            }
            Damper::Heave => {
                if self.heave.is_some() {
                    return Err(twice());
                }
                self.heave = Some(if value.eq_ignore_ascii_case("none") {
                    HeaveOverride::Remove
                } else {
                    HeaveOverride::Set(parse_pair(key, value, " (or `none`)")?)
                });
            }
        }
        Ok(())
    }

    /// This axle's keys over the both-axle ones.
    fn over(self, both: Given) -> AxleClicksOverride {
        AxleClicksOverride {
            corner: self.corner.or(both.corner),
            heave: self.heave.or(both.heave).unwrap_or_default(),
        }
    }
}

fn parse_key(key: &str) -> Option<(Scope, Damper)> {
    let (scope, damper) = match key.split_once('.') {
        None => (Scope::Both, key),
        Some(("front", damper)) => (Scope::Axle(AxleId::Front), damper),
        Some(("rear", damper)) => (Scope::Axle(AxleId::Rear), damper),
        Some(_) => return None,
    };
    match damper {
        "corner" => Some((scope, Damper::Corner)),
        "heave" => Some((scope, Damper::Heave)),
        _ => None,
    }
}

fn parse_pair(key: &str, value: &str, alternative: &str) -> Result<Clicks, String> {
    let bad = || {
        format!(
            "`{key}`: `{}` is not `compression/rebound` setpoints, e.g. `5/6`{alternative}",
            shown(value)
        )
    };
    let (c, r) = value.split_once('/').ok_or_else(bad)?;
    Ok(Clicks {
        compression: c.trim().parse().map_err(|_| bad())?,
        rebound: r.trim().parse().map_err(|_| bad())?,
    })
}

fn check_setpoints(
    axle: AxleId,
    damper_kind: Damper,
    clicks: Clicks,
    damper: &DamperModel,
) -> Result<(), ClicksError> {
    let kind = match damper_kind {
        Damper::Corner => "corner",
        Damper::Heave => "heave",
    };
    for direction in Direction::BOTH {
        let setpoint = clicks.get(direction);
        if !damper.has_setpoint(direction, setpoint) {
            let known: Vec<String> = damper.setpoints(direction).map(|s| s.to_string()).collect();
            return Err(ClicksError {
                spec: format!("{axle}.{kind}={}", Pair(clicks)),
                message: format!(
                    "the {axle} {kind} damper `{}` has no {direction} setpoint {setpoint}; it has {}",
                    damper.name,
                    known.join(", ")
                ),
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::default_vehicle;
    use std::collections::BTreeMap;

    fn clicks(compression: u32, rebound: u32) -> Clicks {
        Clicks {
            compression,
            rebound,
        }
    }

    fn axle(corner: Option<Clicks>, heave: HeaveOverride) -> AxleClicksOverride {
        AxleClicksOverride { corner, heave }
    }

    fn parsed(spec: &str) -> PerAxle<AxleClicksOverride> {
        ClicksOverride::parse(spec)
            .unwrap_or_else(|e| panic!("{spec}: {e}"))
            .axles
    }

    fn refused(spec: &str) -> String {
        ClicksOverride::parse(spec).unwrap_err().to_string()
    }

    /// The paper car with a three-setpoint damper (1-3 both ways) on the rear corners
    /// and the rear heave damper: the front keeps the 1-7 table.
    fn car_with_short_rear_damper() -> Vehicle {
        let forces = (1..=3)
            .flat_map(|s| Direction::BOTH.map(|d| ((d, s), vec![10.0 * f64::from(s)])))
            .collect::<BTreeMap<_, _>>();
        let short = std::sync::Arc::new(
            DamperModel::from_forces("short".to_owned(), vec![0.05], forces).unwrap(),
        );
        let mut car = default_vehicle().unwrap();
        car.rear.corner.damper = short.clone();
        car.rear.heave_damper.as_mut().unwrap().damper = short;
        car
    }

    #[test]
    fn per_axle_keys_land_on_their_axle() {
        let spec = "front.corner=3/4,front.heave=5/6,rear.corner=4/3,rear.heave=none";
        let o = parsed(spec);
        assert_eq!(
            o.front,
            axle(Some(clicks(3, 4)), HeaveOverride::Set(clicks(5, 6)))
        );
        assert_eq!(o.rear, axle(Some(clicks(4, 3)), HeaveOverride::Remove));
        // One axle only: the other keeps the file's.
        let o = parsed(" rear.corner = 2/7 ");
        assert_eq!(o.front, AxleClicksOverride::default());
        assert_eq!(o.rear, axle(Some(clicks(2, 7)), HeaveOverride::Keep));
    }

    #[test]
    fn the_older_keys_set_both_axles_and_axle_keys_win_wherever_they_stand() {
        let o = parsed("corner=5/6,heave=none");
        for id in AxleId::BOTH {
            assert_eq!(
                o[id],
                axle(Some(clicks(5, 6)), HeaveOverride::Remove),
                "{id}"
            );
        }
        for spec in ["corner=3/4,rear.corner=5/6", "rear.corner=5/6,corner=3/4"] {
            let o = parsed(spec);
            assert_eq!(
                o.front,
                axle(Some(clicks(3, 4)), HeaveOverride::Keep),
                "{spec}"
            );
            assert_eq!(
                o.rear,
                axle(Some(clicks(5, 6)), HeaveOverride::Keep),
                "{spec}"
            );
        }
        let o = parsed("heave=2/2,front.heave=none");
        assert_eq!(o.front, axle(None, HeaveOverride::Remove));
        assert_eq!(o.rear, axle(None, HeaveOverride::Set(clicks(2, 2))));
    }

    #[test]
    fn bad_specs_name_the_key_and_what_is_accepted() {
        assert_eq!(
            refused("front=3/4"),
            "--clicks `front=3/4`: unknown damper `front`; expected `corner`, `heave`, \
             `front.corner`, `front.heave`, `rear.corner`, `rear.heave`"
        );
        for (spec, needle) in [
            (
                "wing.corner=1/1",
                "unknown damper `wing.corner`; expected `corner`",
            ),
            ("front.wing=1/1", "unknown damper `front.wing`"),
            ("front.corner", "`front.corner` is not `key=value`"),
            (
                "rear.corner=1/1,rear.corner=2/2",
                "`rear.corner` is given twice",
            ),
            ("corner=1/1,corner=2/2", "`corner` is given twice"),
            (
                "rear.heave=none,rear.heave=5/6",
                "`rear.heave` is given twice",
            ),
            (
                "front.corner=5",
                "`front.corner`: `5` is not `compression/rebound` setpoints, e.g. `5/6`",
            ),
            ("rear.heave=a/6", "`rear.heave`: `a/6` is not"),
            ("", "nothing to set"),
            (",,", "nothing to set"),
        ] {
            let message = refused(spec);
            assert!(message.contains(needle), "{spec}: {message}");
        }
    }

    #[test]
    fn the_byte_bound_holds() {
        let at_bound = format!("corner=1/1{}", ",".repeat(MAX_CLICKS_SPEC_BYTES - 10));
        assert_eq!(at_bound.len(), 1024);
        assert_eq!(parsed(&at_bound).rear.corner, Some(clicks(1, 1)));
        let message = refused(&format!("{at_bound},"));
        assert!(message.contains("1025 bytes"), "{message}");
    }

    #[test]
    fn apply_sets_each_axle_and_keeps_what_is_not_named() {
        let car = default_vehicle().unwrap();
        let fitted = ClicksOverride::parse("front.corner=5/6,rear.corner=2/7,rear.heave=none")
            .unwrap()
            .apply(&car)
            .unwrap();
        assert_eq!(fitted.front.corner.clicks, clicks(5, 6));
        assert_eq!(fitted.rear.corner.clicks, clicks(2, 7));
        // The file's front heave damper stays as it was (5/6); the rear one goes, its
        // heave spring stays.
        assert_eq!(fitted.front.heave_damper.unwrap().clicks, clicks(5, 6));
        assert!(fitted.rear.heave_damper.is_none());
        assert!(fitted.rear.heave_spring.is_some());
    }

    #[test]
    fn apply_checks_each_axle_against_its_own_dyno_table() {
        let car = car_with_short_rear_damper();
        let applied = |spec: &str| ClicksOverride::parse(spec).unwrap().apply(&car);
        let message = applied("corner=5/6").unwrap_err().to_string();
        assert_eq!(
            message,
            "--clicks `rear.corner=5/6`: the rear corner damper `short` has no compression \
             setpoint 5; it has 1, 2, 3"
        );
        let fitted = applied("front.corner=5/6,rear.corner=2/3,front.heave=7/7").unwrap();
        assert_eq!(fitted.front.corner.clicks, clicks(5, 6));
        assert_eq!(fitted.rear.corner.clicks, clicks(2, 3));
        assert_eq!(fitted.front.heave_damper.unwrap().clicks, clicks(7, 7));
        let message = applied("rear.heave=3/4").unwrap_err().to_string();
        assert!(
            message.contains("the rear heave damper `short` has no rebound setpoint 4"),
            "{message}"
        );
        let message = applied("front.heave=8/1").unwrap_err().to_string();
        assert!(
            message.contains("`front.heave=8/1`")
                && message.contains("the front heave damper `fs2019` has no compression"),
            "{message}"
        );
    }

    #[test]
    fn heave_clicks_on_an_axle_without_a_heave_damper_name_the_axle() {
        let no_rear_heave = ClicksOverride::parse("rear.heave=none")
            .unwrap()
            .apply(&default_vehicle().unwrap())
            .unwrap();
        assert!(no_rear_heave.front.heave_damper.is_some());
        let applied = |spec: &str| ClicksOverride::parse(spec).unwrap().apply(&no_rear_heave);
        for spec in ["rear.heave=5/6", "heave=5/6"] {
            let message = applied(spec).unwrap_err().to_string();
            assert_eq!(
                message, "--clicks `rear.heave=5/6`: the vehicle has no rear heave damper to set",
                "{spec}"
            );
        }
        let fitted = applied("front.heave=2/3,rear.heave=none").unwrap();
        assert_eq!(fitted.front.heave_damper.unwrap().clicks, clicks(2, 3));
        assert!(fitted.rear.heave_damper.is_none());
    }

    #[test]
    fn a_full_setting_writes_every_axle_key_in_order() {
        let setting = PerAxle {
            front: (clicks(3, 4), Some(clicks(5, 6))),
            rear: (clicks(4, 3), None),
        };
        let o = ClicksOverride::per_axle(setting);
        assert_eq!(
            o.to_string(),
            "front.corner=3/4,front.heave=5/6,rear.corner=4/3,rear.heave=none"
        );
        assert_eq!(ClicksOverride::parse(&o.to_string()).unwrap(), o);
        let car = default_vehicle().unwrap();
        let fitted = ClicksOverride::fitted(&car);
        assert_eq!(
            fitted.to_string(),
            "front.corner=3/4,front.heave=5/6,rear.corner=3/4,rear.heave=5/6"
        );
        // Applied to the car it was read from, it changes none of the clicks.
        let again = fitted.apply(&car).unwrap();
        assert_eq!(ClicksOverride::fitted(&again), fitted);
        // The older form written canonically.
        assert_eq!(
            ClicksOverride::parse("corner=5/6,heave=none")
                .unwrap()
                .to_string(),
            "front.corner=5/6,front.heave=none,rear.corner=5/6,rear.heave=none"
        );
    }

    #[test]
    fn parse_reads_back_what_display_writes() {
        // Every shape an axle can take, on both axles: 6 x 6 values less the empty one.
        let corners = [None, Some(clicks(1, 7))];
        let heaves = [
            HeaveOverride::Keep,
            HeaveOverride::Remove,
            HeaveOverride::Set(clicks(2, 3)),
        ];
        let shapes: Vec<AxleClicksOverride> = corners
            .iter()
            .flat_map(|&c| heaves.iter().map(move |&h| axle(c, h)))
            .collect();
        let mut checked = 0;
        for &front in &shapes {
            for &rear in &shapes {
                let o = ClicksOverride {
                    axles: PerAxle { front, rear },
                };
                if o == ClicksOverride::default() {
                    assert_eq!(o.to_string(), "");
                    continue;
                }
                let text = o.to_string();
                assert_eq!(ClicksOverride::parse(&text).unwrap(), o, "{text}");
                checked += 1;
            }
        }
        assert_eq!(checked, 35);
    }
}
