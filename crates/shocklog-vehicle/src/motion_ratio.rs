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

impl MotionRatio {
    /// The same ratio at every wheel travel.
    pub fn constant(ratio: f64) -> MotionRatio {
        MotionRatio {
            travel_m: vec![0.0],
            ratio: vec![ratio],
        }
    }

    /// The caller has checked: same lengths, at least two points, travel strictly
    /// increasing, ratios positive.
    pub fn table(travel_m: Vec<f64>, ratio: Vec<f64>) -> MotionRatio {
        MotionRatio { travel_m, ratio }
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
        let mr = MotionRatio::table(vec![-0.02, 0.0, 0.02], vec![1.2, 1.1, 1.0]);
        assert!((mr.at(0.01) - 1.05).abs() < 1e-12);
        assert!((mr.at(-0.01) - 1.15).abs() < 1e-12);
        assert_eq!(mr.at(0.05), 1.0);
        assert_eq!(mr.at(-0.05), 1.2);
        assert_eq!(mr.static_ratio(), 1.1);
        assert_eq!(MotionRatio::constant(1.09).at(0.03), 1.09);
    }
}
