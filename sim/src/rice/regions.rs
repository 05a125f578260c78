//! Where a grain is, defined geometrically from its centre: in the spoon's
//! bowl volume (checked first: a scooping spoon lies inside the container),
//! in the target bowl, in the source container, else spilled (on the table,
//! on the floor, or in the air), or lost (pushed through geometry, out of the
//! world, non-finite).

use rapier3d::na::{Isometry3, Point3};
use serde::Serialize;

use super::geometry::SceneGeometry;

/// The region a grain is in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Region {
    /// In the spoon's bowl volume (up to the heap height above the rim).
    Spoon,
    /// In the target bowl.
    Target,
    /// In the source container.
    Source,
    /// Spilled onto the table (or onto the outside of a bowl).
    Table,
    /// Spilled onto the floor.
    Floor,
    /// Elsewhere, in the air (falling).
    Air,
    /// Lost: fell through geometry, flew out of the world, or non-finite.
    Lost,
}

impl Region {
    /// All regions, in record order.
    pub const ALL: [Region; 7] = [
        Region::Spoon,
        Region::Target,
        Region::Source,
        Region::Table,
        Region::Floor,
        Region::Air,
        Region::Lost,
    ];

    /// Index into [`Region::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Region::Spoon => "spoon",
            Region::Target => "target",
            Region::Source => "source",
            Region::Table => "table",
            Region::Floor => "floor",
            Region::Air => "air",
            Region::Lost => "lost",
        }
    }

    /// Whether this counts as spilled (table, floor, air).
    pub fn is_spilled(self) -> bool {
        matches!(self, Region::Table | Region::Floor | Region::Air)
    }

    /// RGB colour used for drawing grains in this region.
    pub fn color(self) -> [u8; 3] {
        match self {
            Region::Spoon => [255, 200, 0],
            Region::Target => [40, 200, 60],
            Region::Source => [240, 240, 230],
            Region::Table => [230, 60, 40],
            Region::Floor => [150, 30, 20],
            Region::Air => [255, 120, 200],
            Region::Lost => [0, 0, 0],
        }
    }
}

/// Why a grain was lost.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LossKind {
    /// Its centre went inside a static floor slab (a bowl's floor or the
    /// table top): pushed through geometry by the kinematic spoon.
    ThroughGeometry,
    /// It fell below the world's floor.
    ThroughFloor,
    /// It left the world's bounds sideways or upward (a blow-up).
    FlewOff,
    /// It left the world's bounds sideways at floor level: it rolled across
    /// the floor to its edge (a round, slippery grain spilled), not a
    /// blow-up; the same as falling off the floor's edge.
    RolledOff,
    /// Its position is not finite.
    NonFinite,
}

/// Classifies grain centres.
#[derive(Debug, Clone)]
pub struct Classifier {
    geom: SceneGeometry,
    radius: f64,
    bounds_x: [f64; 2],
    bounds_y: [f64; 2],
    min_z: f64,
    max_z: f64,
    /// Height above a bowl's rim still counted as in the bowl (m).
    bowl_heap: f64,
}

impl Classifier {
    /// A classifier for grains of `radius` (m) in this geometry.
    pub fn new(geom: &SceneGeometry, radius: f64, bounds: &super::config::BoundsConfig) -> Self {
        Classifier {
            geom: geom.clone(),
            radius,
            bounds_x: bounds.x,
            bounds_y: bounds.y,
            min_z: bounds.min_z,
            max_z: bounds.max_z,
            bowl_heap: 0.03,
        }
    }

    /// The geometry classified against.
    pub fn geometry(&self) -> &SceneGeometry {
        &self.geom
    }

    /// Whether (and how) a grain at `p` is lost. Sticky: the caller keeps
    /// a lost grain lost.
    pub fn loss(&self, p: &Point3<f64>) -> Option<LossKind> {
        if !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()) {
            return Some(LossKind::NonFinite);
        }
        if p.z < self.min_z {
            return Some(LossKind::ThroughFloor);
        }
        if p.x < self.bounds_x[0]
            || p.x > self.bounds_x[1]
            || p.y < self.bounds_y[0]
            || p.y > self.bounds_y[1]
            || p.z > self.max_z
        {
            if p.z <= 3.0 * self.radius + 1e-3 {
                return Some(LossKind::RolledOff);
            }
            return Some(LossKind::FlewOff);
        }
        let depth = 0.5 * self.radius;
        let g = &self.geom;
        if g.source.in_floor(p, depth) || g.target.in_floor(p, depth) {
            return Some(LossKind::ThroughGeometry);
        }
        let t = &g.table;
        if t.is_over(p) && p.z < t.top_z - depth && p.z > t.top_z - t.thickness {
            return Some(LossKind::ThroughGeometry);
        }
        None
    }

    /// The region of a grain at `p` that is not lost, given the inverse of
    /// the spoon mount's pose and the spoon hysteresis margin (m): use a
    /// positive margin for a grain already in the spoon, so that it leaves
    /// only when clearly out.
    pub fn region(&self, p: &Point3<f64>, spoon_inv: &Isometry3<f64>, spoon_margin: f64) -> Region {
        let g = &self.geom;
        if g.spoon.contains_local(&(spoon_inv * p), spoon_margin) {
            return Region::Spoon;
        }
        if g.target.contains(p, self.bowl_heap) {
            return Region::Target;
        }
        if g.source.contains(p, self.bowl_heap) {
            return Region::Source;
        }
        let t = &g.table;
        if t.is_over(p) && p.z >= t.top_z - self.radius && p.z <= t.top_z + 0.12 {
            return Region::Table;
        }
        if p.z <= 3.0 * self.radius + 1e-3 {
            return Region::Floor;
        }
        Region::Air
    }

    /// Whether the horizontal position `p` is over the target bowl's rim.
    pub fn over_target(&self, p: &Point3<f64>) -> bool {
        self.geom.target.is_over(p)
    }

    /// Whether the horizontal position `p` is over the source container's rim.
    pub fn over_source(&self, p: &Point3<f64>) -> bool {
        self.geom.source.is_over(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rice::SceneConfig;

    /// A candy that rolls across the floor to its edge is spilled (lost),
    /// not a blow-up; one leaving the bounds above the floor is.
    #[test]
    fn a_grain_rolling_off_the_floor_is_lost_not_a_blow_up() {
        let p =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/rice-serving.toml");
        let cfg = SceneConfig::from_file(&p).unwrap();
        let geom = SceneGeometry::build(&cfg);
        let r = 0.005;
        let c = Classifier::new(&geom, r, &cfg.bounds);
        let edge = cfg.bounds.y[0] - 0.001;
        assert_eq!(
            c.loss(&Point3::new(1.43, edge, r)),
            Some(LossKind::RolledOff)
        );
        assert_eq!(
            c.loss(&Point3::new(1.43, edge, 0.3)),
            Some(LossKind::FlewOff)
        );
        assert_eq!(c.loss(&Point3::new(1.43, 0.0, r)), None);
    }
}
