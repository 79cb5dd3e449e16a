//! The paper's numbers (`shared/domain/fs2019-car.md`), to 0.5 %.

use super::{design, AxleDesign, DamperKind, Design};
use crate::damper::{Clicks, Direction};
use crate::{default_vehicle, Verdict};
use std::f64::consts::PI;

fn paper() -> Design {
    design(&default_vehicle().unwrap())
}

/// Relative tolerance of the issue: 0.5 %.
fn close(got: f64, want: f64) -> bool {
    ((got - want) / want).abs() <= 0.005
}

macro_rules! assert_close {
    ($got:expr, $want:expr) => {{
        let (got, want) = ($got, $want);
        assert!(
            close(got, want),
            "{} = {got}, expected {want} (0.5 %)",
            stringify!($got)
        );
    }};
}

fn ride(axle: &AxleDesign, damper: DamperKind, direction: Direction, setpoint: u32, v: f64) -> f64 {
    axle.ride_ratio
        .iter()
        .find(|r| {
            r.damper == damper
                && r.direction == direction
                && r.setpoint == setpoint
                && r.velocity_mm_s == v
        })
        .unwrap()
        .ratio
}

fn roll(axle: &AxleDesign, compression: u32, rebound: u32, v: f64) -> f64 {
    axle.roll_ratio
        .iter()
        .find(|r| {
            r.compression_setpoint == compression
                && r.rebound_setpoint == rebound
                && r.velocity_mm_s == v
        })
        .unwrap()
        .ratio
}

fn total(axle: &AxleDesign, direction: Direction, corner: u32, heave: u32, v: f64) -> f64 {
    axle.total_ride_ratio
        .iter()
        .find(|r| {
            r.direction == direction
                && r.corner_setpoint == corner
                && r.heave_setpoint == heave
                && r.velocity_mm_s == v
        })
        .unwrap()
        .ratio
}

#[test]
fn wheel_rates_and_critical_damping_match_the_paper() {
    let d = paper();
    assert_close!(d.axles.front.wheel_rate_n_per_mm, 57.4);
    assert_close!(d.axles.rear.wheel_rate_n_per_mm, 63.1);
    assert_close!(d.axles.front.critical_damping_ns_per_m, 3652.1);
    assert_close!(d.axles.rear.critical_damping_ns_per_m, 4274.6);
}

#[test]
fn ride_ratios_match_the_paper_spot_values() {
    let d = paper();
    use Direction::*;
    assert_close!(
        ride(&d.axles.front, DamperKind::Corner, Compression, 1, 25.0),
        0.154
    );
    assert_close!(
        ride(&d.axles.rear, DamperKind::Corner, Compression, 7, 25.0),
        2.938
    );
}

#[test]
fn ride_ratios_match_hand_computed_values() {
    let d = paper();
    use Direction::*;
    // Front rebound 6 at 50 mm/s: 4760 / (1.10^2 * 3650.5) with Cc = 2 sqrt(K_w m/2),
    // K_w = 4 pi^2 5^2 58.1 = 57342 N/m -> Cc = 3650.5 N*s/m.
    let cc = 2.0 * (4.0 * PI * PI * 25.0 * 58.1 * 58.1_f64).sqrt();
    assert_close!(
        ride(&d.axles.front, DamperKind::Corner, Rebound, 6, 50.0),
        4760.0 / (1.21 * cc)
    );
    assert_close!(
        ride(&d.axles.front, DamperKind::Corner, Rebound, 6, 50.0),
        1.0776
    );
    // Rear heave compression 5 at 75 mm/s: 3546.67 / (0.98^2 * 4276.1) = 0.8637.
    assert_close!(
        ride(&d.axles.rear, DamperKind::Heave, Compression, 5, 75.0),
        0.8637
    );
}

#[test]
fn springs_match_the_paper() {
    let d = paper();
    let front = &d.axles.front.springs.corner;
    let rear = &d.axles.rear.springs.corner;
    assert_close!(front.required_n_per_mm, 34.01);
    assert_close!(front.required_lb_per_in, 194.4);
    assert_close!(rear.required_n_per_mm, 34.76);
    assert_close!(rear.required_lb_per_in, 198.6);
    assert_eq!(front.catalogue_lb_per_in.map(f64::round), Some(200.0));
    assert_eq!(rear.catalogue_lb_per_in.map(f64::round), Some(200.0));
    assert_close!(front.corrected_motion_ratio.unwrap(), 1.116);
    assert_close!(rear.corrected_motion_ratio.unwrap(), 1.094);
    // Heave spring, by hand: K_w3 = 57342 - 28098 N/m; K_s3 = 2 * 1.04^2 * 29244 = 63.26 N/mm.
    let heave = d.axles.front.springs.heave.as_ref().unwrap();
    assert_close!(heave.required_n_per_mm, 63.26);
}

#[test]
fn critical_roll_damping_matches_the_paper() {
    let d = paper();
    assert_close!(d.axles.front.critical_roll_damping_nms_per_rad, 1227.07);
    // Rear by hand: sqrt(4 * 9.94 * 693.2 * 180/pi) = 1256.6 N*m*s/rad.
    assert_close!(d.axles.rear.critical_roll_damping_nms_per_rad, 1256.6);
}

#[test]
fn roll_ratios_match_the_paper() {
    let d = paper();
    assert_close!(roll(&d.axles.front, 3, 4, 25.0), 0.688);
    // The paper prints 1.885 for this cell; its own data give 1.859 (fs2019-car.md).
    assert_close!(roll(&d.axles.front, 4, 6, 25.0), 1.859);
    assert_eq!(d.axles.front.roll_motion_ratio, 1.0);
    assert_eq!(d.axles.front.roll_motion_ratio_source, "vehicle file");
}

#[test]
fn total_ride_ratio_matches_the_paper() {
    let d = paper();
    assert_close!(
        total(&d.axles.front, Direction::Compression, 3, 4, 25.0),
        0.441
    );
}

#[test]
fn every_combination_appears() {
    let d = paper();
    let a = &d.axles.front;
    // 2 dampers x 2 directions x 7 setpoints x 4 velocities.
    assert_eq!(a.ride_ratio.len(), 2 * 2 * 7 * 4);
    assert_eq!(a.total_ride_ratio.len(), 2 * 7 * 7 * 4);
    assert_eq!(a.roll_ratio.len(), 7 * 7 * 4);
    assert!(a.ride_ratio.iter().all(|r| r.ratio > 0.0));
}

#[test]
fn recommended_clicks_match_the_paper() {
    let d = paper();
    for (_, axle) in d.axles.iter() {
        let without = &axle.recommended.without_heave_damper;
        assert_eq!(
            without.corner,
            Clicks {
                compression: 5,
                rebound: 6
            }
        );
        let with = axle.recommended.with_heave_damper.as_ref().unwrap();
        assert_eq!(
            with.corner,
            Clicks {
                compression: 3,
                rebound: 4
            }
        );
        assert_eq!(with.heave.unwrap().rebound, 6);
    }
    // Heave compression: front 4-5 in the paper, rear 5.
    let front_heave = d
        .axles
        .front
        .recommended
        .with_heave_damper
        .as_ref()
        .unwrap()
        .heave
        .unwrap();
    assert!([4, 5].contains(&front_heave.compression));
    let rear_heave = d
        .axles
        .rear
        .recommended
        .with_heave_damper
        .as_ref()
        .unwrap()
        .heave
        .unwrap();
    assert_eq!(rear_heave.compression, 5);
}

#[test]
fn without_heave_damper_the_roll_ratio_is_far_above_target() {
    let d = paper();
    let without = &d.axles.front.recommended.without_heave_damper;
    // (2680 + 4120) * 1.25^2 / 4 / 1227.07 = 2.165; paper: 1.9-2.6.
    assert_close!(without.roll_ratio, 2.165);
    assert_eq!(without.roll_verdict, Verdict::Above);
    assert!(
        without.statement.contains("over-damped"),
        "{}",
        without.statement
    );
    let with = d
        .axles
        .front
        .recommended
        .with_heave_damper
        .as_ref()
        .unwrap();
    assert_eq!(with.roll_verdict, Verdict::Inside);
}

#[test]
fn roll_stiffness_split_reproduces_the_paper_within_a_tenth_of_a_percent() {
    let d = paper();
    let front = &d.axles.front.roll_stiffness;
    assert!(((front.tyre_free_required_nm_per_deg - 804.14) / 804.14).abs() < 0.001);
    assert_close!(front.tyres_nm_per_deg, 1230.83);
    let rear = &d.axles.rear.roll_stiffness;
    assert!(((rear.tyre_free_required_nm_per_deg - 693.2) / 693.2).abs() < 0.001);
    // The bar is what the springs leave.
    assert_close!(
        front.anti_roll_bar_required_nm_per_deg + front.springs_nm_per_deg,
        front.tyre_free_required_nm_per_deg
    );
}

#[test]
fn the_suspension_share_of_roll_splits_it_against_the_tyres() {
    // fs2019-car.md: front tyre-free 804.14, tyres 1230.83 N*m/deg in series:
    // 1230.83 / (1230.83 + 804.14) = 0.60484. Rear: tyres (pi/180) 90270 N/m 1.22^2/2 =
    // 1172.49, tyre-free 693.2: 1172.49 / 1865.69 = 0.62845.
    let d = paper();
    assert_close!(
        d.axles.front.roll_stiffness.suspension_share_of_roll(),
        0.60484
    );
    assert_close!(
        d.axles.rear.roll_stiffness.suspension_share_of_roll(),
        0.62845
    );
}

#[test]
fn without_a_roll_motion_ratio_the_corner_damper_ratio_is_used() {
    let mut car = default_vehicle().unwrap();
    car.front.roll_motion_ratio = None;
    let d = design(&car);
    assert_eq!(d.axles.front.roll_motion_ratio, 1.10);
    assert_eq!(
        d.axles.front.roll_motion_ratio_source,
        "corner damper motion ratio"
    );
    // C_roll scales with 1/MR^2.
    assert_close!(roll(&d.axles.front, 3, 4, 25.0), 0.688 / 1.21);
}

#[test]
fn a_car_without_heave_parts_gets_corner_and_roll_tables_only() {
    let mut car = default_vehicle().unwrap();
    for axle in [&mut car.front, &mut car.rear] {
        axle.heave_damper = None;
        axle.heave_spring = None;
    }
    let d = design(&car);
    let a = &d.axles.front;
    assert!(a.total_ride_ratio.is_empty());
    assert_eq!(a.ride_ratio.len(), 2 * 7 * 4);
    assert!(a.recommended.with_heave_damper.is_none());
    assert!(a.springs.heave.is_none());
    // The corner spring is now sized for the full 5 Hz.
    assert_close!(a.springs.corner.wheel_rate_n_per_mm, 57.34);
}
