//! Motion ratios: wheel travel over damper (or spring) travel, constant or tabulated
//! against wheel travel.

/// Wheel travel over damper (or spring) travel: a constant or a table against wheel
/// travel (m, bump positive), interpolated linearly and held at the ends.
#[derive(Clone, Debug, PartialEq)]
pub struct MotionRatio {
    /// Wheel travels from static ride height, m, strictly increasing; one entry for a
    /// constant.
    travel_m: Vec<f64>,
    /// The ratio at each travel.
    ratio: Vec<f64>,
}

/// Why [`MotionRatio::table`] refused a table.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MotionRatioError {
    /// Not one ratio per wheel travel.
    #[error("{travels} wheel travels, {ratios} ratios: expected one ratio per wheel travel")]
    Lengths {
        /// Number of wheel travels given.
        travels: usize,
        /// Number of ratios given.
        ratios: usize,
    },
    /// Fewer than two points.
    #[error("{points} point(s): a table needs at least two; use a constant otherwise")]
    TooFewPoints {
        /// Number of points given.
        points: usize,
    },
    /// A wheel travel that is not finite or not above the one before.
    #[error("wheel travel [{index}] = {value} m: expected finite and strictly increasing")]
    Travel {
        /// Index of the travel in the table.
        index: usize,
        /// The travel, m.
        value: f64,
    },
    /// A ratio that is not positive and finite.
    #[error("ratio [{index}] = {value}: expected a positive, finite number")]
    Ratio {
        /// Index of the ratio in the table.
        index: usize,
        /// The ratio.
        value: f64,
    },
}

impl MotionRatio {
    /// The same ratio at every wheel travel.
    pub fn constant(ratio: f64) -> MotionRatio {
        MotionRatio {
            travel_m: vec![0.0],
            ratio: vec![ratio],
        }
    }

    /// A table of `ratio` against `travel_m` (wheel travel from static ride height, m,
    /// bump positive).
    ///
    /// # Errors
    /// Unless there are as many ratios as travels, at least two points, the travels
    /// finite and strictly increasing and the ratios positive and finite.
    pub fn table(travel_m: Vec<f64>, ratio: Vec<f64>) -> Result<MotionRatio, MotionRatioError> {
        if travel_m.len() != ratio.len() {
            return Err(MotionRatioError::Lengths {
                travels: travel_m.len(),
                ratios: ratio.len(),
            });
        }
        if travel_m.len() < 2 {
            return Err(MotionRatioError::TooFewPoints {
                points: travel_m.len(),
            });
        }
        for (index, &value) in travel_m.iter().enumerate() {
            if !(value.is_finite() && (index == 0 || value > travel_m[index - 1])) {
                return Err(MotionRatioError::Travel { index, value });
            }
        }
        for (index, &value) in ratio.iter().enumerate() {
            if !(value.is_finite() && value > 0.0) {
                return Err(MotionRatioError::Ratio { index, value });
            }
        }
        Ok(MotionRatio { travel_m, ratio })
    }

    /// The ratio at a wheel travel from static ride height (m); NaN at a NaN travel
    /// (an invalid pot sample) for a table.
    pub fn at(&self, wheel_travel_m: f64) -> f64 {
        let n = self.travel_m.len();
        if n > 1 && wheel_travel_m.is_nan() {
            return f64::NAN;
        }
        if n == 1 || wheel_travel_m <= self.travel_m[0] {
            return self.ratio[0];
        }
        if wheel_travel_m >= self.travel_m[n - 1] {
            return self.ratio[n - 1];
        }
        let i = self.travel_m.partition_point(|&t| t <= wheel_travel_m);
        let (t0, t1) = (self.travel_m[i - 1], self.travel_m[i]);
        let (r0, r1) = (self.ratio[i - 1], self.ratio[i]);
        r0 + (r1 - r0) * (wheel_travel_m - t0) / (t1 - t0)
    }

    /// The ratio at static ride height (zero travel): what the design calculation uses.
    pub fn static_ratio(&self) -> f64 {
        self.at(0.0)
    }

    /// Whether the ratio is the same at every travel (not a table).
    pub fn is_constant(&self) -> bool {
        self.travel_m.len() == 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn motion_ratio_tables_interpolate_and_hold_at_the_ends() {
        let mr = MotionRatio::table(vec![-0.02, 0.0, 0.02], vec![1.2, 1.1, 1.0]).unwrap();
        assert!((mr.at(0.01) - 1.05).abs() < 1e-12);
        assert!((mr.at(-0.01) - 1.15).abs() < 1e-12);
        assert_eq!(mr.at(0.05), 1.0);
        assert_eq!(mr.at(-0.05), 1.2);
        assert_eq!(mr.static_ratio(), 1.1);
        assert_eq!(MotionRatio::constant(1.09).at(0.03), 1.09);
    }

    #[test]
    fn bad_tables_are_refused_not_a_later_panic() {
        use MotionRatioError::*;
        let table = MotionRatio::table;
        assert_eq!(table(vec![], vec![]), Err(TooFewPoints { points: 0 }));
        assert_eq!(table(vec![0.0], vec![1.0]), Err(TooFewPoints { points: 1 }));
        assert_eq!(
            table(vec![0.0, 0.01], vec![1.0]),
            Err(Lengths {
                travels: 2,
                ratios: 1
            })
        );
        assert_eq!(
            table(vec![0.01, 0.0], vec![1.0, 1.0]),
            Err(Travel {
                index: 1,
                value: 0.0
            })
        );
        assert_eq!(
            table(vec![0.0, 0.0], vec![1.0, 1.0]),
            Err(Travel {
                index: 1,
                value: 0.0
            })
        );
        assert!(matches!(
            table(vec![0.0, f64::NAN], vec![1.0, 1.0]),
            Err(Travel { index: 1, .. })
        ));
        assert!(matches!(
            table(vec![0.0, 0.01], vec![1.0, f64::NAN]),
            Err(Ratio { index: 1, .. })
        ));
        assert_eq!(
            table(vec![0.0, 0.01], vec![1.0, -1.0]),
            Err(Ratio {
                index: 1,
                value: -1.0
            })
        );
    }
}
