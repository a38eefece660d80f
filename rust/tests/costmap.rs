//! The costmaps' tests: interpolation, bounds.

use airl::costmap::*;

#[test]
fn world_map_interpolates_and_reads_outside() {
    // value = x + 10 y on a 1 m grid from (-1, -1).
    let (rows, cols) = (3, 4);
    let data = (0..rows).flat_map(|j| (0..cols).map(move |i| (i as f32 - 1.0) + 10.0 * (j as f32 - 1.0))).collect();
    let m = WorldMap::new(data, rows, cols, [-1.0, -1.0], 1.0).unwrap();
    assert!((m.value(0.5, 0.25) - 3.0).abs() < 1e-5);
    assert!((m.value(2.0, 1.0) - 12.0).abs() < 1e-5);
    assert_eq!(m.value(-1.5, 0.0), m.outside_value);
    assert_eq!(m.value(f32::NAN, 0.0), m.outside_value);
}

#[test]
fn bad_maps_are_rejected() {
    assert!(ImageCostmap::new(&[0.0; 10], 4, 4).is_err());
    assert!(ImageCostmap::new(&[f32::NAN; 4], 2, 2).is_err());
    assert!(WorldMap::new(vec![0.0; 4], 2, 2, [0.0, 0.0], 0.0).is_err());
    assert!(WorldMap::new(vec![0.0; 3], 1, 3, [0.0, 0.0], 1.0).is_err());
}
