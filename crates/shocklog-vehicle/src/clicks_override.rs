//! `--clicks`: damper setpoints that replace the vehicle file's for a session (the car
//! as fitted when it was logged, or as a simulation should run it).

use crate::file::shown;
use crate::limits::MAX_CLICKS_SPEC_BYTES;
use crate::{AxleId, Clicks, DamperModel, Direction, Vehicle};

/// A `--clicks` spec that does not parse or names setpoints the dampers lack.
#[derive(Debug, thiserror::Error)]
#[error("--clicks `{spec}`: {message}")]
pub struct ClicksError {
    /// The spec, or the part of it refused.
    pub spec: String,
    /// What is wrong and what would be accepted.
    pub message: String,
}

/// Heave damper setting from `--clicks`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum HeaveOverride {
    /// As in the vehicle file.
    #[default]
    Keep,
    /// Remove the heave dampers (the heave springs stay): the paper's no-heave layout.
    Remove,
    /// These clicks on both heave dampers.
    Set(Clicks),
}

/// Clicks that replace the vehicle's on both axles: `corner=5/6,heave=none`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct ClicksOverride {
    /// Compression/rebound setpoints for the four corner dampers; `None` keeps the file's.
    pub corner: Option<Clicks>,
    /// What happens to the two heave dampers.
    pub heave: HeaveOverride,
}

impl ClicksOverride {
    /// Parses `corner=C/R` and `heave=C/R` or `heave=none`, comma separated; a spec
    /// over [`MAX_CLICKS_SPEC_BYTES`] is refused (messages quote at most 40 characters
    /// of it).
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
        let mut result = ClicksOverride::default();
        for part in spec.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            let Some((key, value)) = part.split_once('=') else {
                return Err(fail(format!(
                    "`{}` is not `key=value`; expected e.g. `corner=5/6,heave=none`",
                    shown(part)
                )));
            };
            let value = value.trim();
            match key.trim() {
                "corner" => result.corner = Some(parse_pair(value).map_err(fail)?),
                "heave" if value.eq_ignore_ascii_case("none") => {
                    result.heave = HeaveOverride::Remove
                }
                "heave" => result.heave = HeaveOverride::Set(parse_pair(value).map_err(fail)?),
                other => {
                    return Err(fail(format!(
                        "unknown damper `{}`; expected `corner` or `heave`",
                        shown(other)
                    )))
                }
            }
        }
        if result == ClicksOverride::default() {
            return Err(fail(
                "nothing to set; expected e.g. `corner=5/6,heave=none` or `corner=3/4,heave=5/6`"
                    .to_owned(),
            ));
        }
        Ok(result)
    }

    /// The vehicle with these clicks; setpoints are checked against the dyno tables.
    pub fn apply(&self, vehicle: &Vehicle) -> Result<Vehicle, ClicksError> {
        let mut car = vehicle.clone();
        for id in AxleId::BOTH {
            let axle = car.axle_mut(id);
            if let Some(clicks) = self.corner {
                check_setpoints("corner", id, clicks, &axle.corner.damper)?;
                axle.corner.clicks = clicks;
            }
            match self.heave {
                HeaveOverride::Keep => {}
                HeaveOverride::Remove => axle.heave_damper = None,
                HeaveOverride::Set(clicks) => {
                    let Some(heave) = axle.heave_damper.as_mut() else {
                        return Err(ClicksError {
                            spec: format!("heave={}/{}", clicks.compression, clicks.rebound),
                            message: format!(
                                "the vehicle has no {} heave damper to set",
                                id.as_str()
                            ),
                        });
                    };
                    check_setpoints("heave", id, clicks, &heave.damper)?;
                    heave.clicks = clicks;
                }
            }
        }
        Ok(car)
    }
}

fn parse_pair(value: &str) -> Result<Clicks, String> {
    let bad = || {
        format!(
            "`{}` is not `compression/rebound` setpoints, e.g. `5/6` (or `none` for heave)",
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
    kind: &str,
    axle: AxleId,
    clicks: Clicks,
    damper: &DamperModel,
) -> Result<(), ClicksError> {
    for direction in Direction::BOTH {
        let setpoint = clicks.get(direction);
        if !damper.has_setpoint(direction, setpoint) {
            let known: Vec<String> = damper.setpoints(direction).map(|s| s.to_string()).collect();
            return Err(ClicksError {
                spec: format!("{kind}={}/{}", clicks.compression, clicks.rebound),
                message: format!(
                    "the {} {kind} damper `{}` has no {direction} setpoint {setpoint}; it has {}",
                    axle.as_str(),
                    damper.name,
                    known.join(", ")
                ),
            });
        }
    }
    Ok(())
}
