//! Published figures of the thesis used by tests, examples and the calibration check (Ch. 4).

/// Table 4.2: joint displacements [swing, boom, stick] of Example 1's eight knots (deg).
pub const TABLE_4_2_DEG: [[f64; 3]; 8] = [
    [0.0, -25.0, -111.5],
    [5.7, -17.0, -106.0],
    [10.0, -10.0, -96.3],
    [20.0, -3.0, -81.0],
    [50.0, 11.5, -78.5],
    [70.0, 23.5, -60.2],
    [80.0, 34.5, -51.6],
    [90.0, 40.0, -42.0],
];

/// Sec. 4.1: the lower bound V0' of eq. (3.48) for Table 4.2's knots (s).
pub const V0_LOWER_BOUND_S: [f64; 7] = [0.43, 0.42, 0.67, 0.75, 0.81, 0.6, 0.43];

/// Table 4.3 / Table 4.1: motion time of the first feasible vertex of Example 1 (s).
pub const FIRST_FEASIBLE_VERTEX_S: f64 = 13.71;

/// Table 4.2's knots in radians.
pub fn table_4_2() -> Vec<[f64; 3]> {
    TABLE_4_2_DEG.iter().map(|q| q.map(f64::to_radians)).collect()
}
