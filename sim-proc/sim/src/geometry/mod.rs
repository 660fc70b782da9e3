//! Planar polylines, in one place for the whole world.
//!
//! Two number types, each where its users are: [`route`] in f32 for the towns,
//! the physics, the auto-pilot and the events (everything per frame is f32),
//! [`mesh`] in f64 for the renderer's meshes (world coordinates before the
//! upload). The two offsets differ at a vertex that turns by `a` by about
//! `d * (1 - cos(a/2))`: the centre lines are sampled at most 1 m apart, so
//! for a 1.75 m lane offset that stays below 2 mm on every town
//! (`route_and_mesh_offsets_agree` measures 1.9 mm at worst).

pub mod mesh;
pub mod route;

#[cfg(test)]
mod tests {
    use crate::town::{Canonical, Town};

    /// Lane centre lines (route) and road markings (mesh) are offsets of the
    /// same centre lines by different formulas: they agree within 2.5 mm
    /// (d (1 - cos(a/2)) at a vertex turning by a: 2 m x 1 - cos(0.05) on
    /// the 10 m urban corners sampled every metre).
    #[test]
    fn route_and_mesh_offsets_agree() {
        let mut worst = 0.0f64;
        for spec in Canonical::ALL.iter().map(|c| c.name()).chain(["urban:301", "rural:302"]) {
            let town = Town::from_spec(spec).unwrap();
            for road in &town.roads {
                let wide: Vec<[f64; 2]> = road.centerline.iter().map(|p| [f64::from(p[0]), f64::from(p[1])]).collect();
                let lane = road.lane_center_offset(0, true).abs();
                for d in [-lane, lane] {
                    let a = super::route::offset_along_normals(&road.centerline, d);
                    let b = super::mesh::offset_mitred(&wide, f64::from(d));
                    for (p, q) in a.iter().zip(&b) {
                        worst = worst.max((f64::from(p[0]) - q[0]).hypot(f64::from(p[1]) - q[1]));
                    }
                }
            }
        }
        assert!(worst < 2.5e-3, "route and mesh offsets differ by {worst} m");
    }
}
