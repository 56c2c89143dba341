//! A scenario's walls as a walkable area (WKT) and back, for running
//! JuPedSim in the same geometry (see `docs/ecosystem.md`).

use crate::geometry::walkable::{self, WalkableError};
use crate::geometry::Point;
use crate::world::spec::{Region, WallSpec};

use super::{Scenario, ScenarioError};

/// A scenario's free floor: the region of its walls holding the start.
#[derive(Debug, Clone, PartialEq)]
pub struct WalkableArea {
    /// The polygon as WKT.
    pub wkt: String,
    /// Its area, square metres.
    pub area: f64,
    /// `[xmin, ymin, xmax, ymax]`, metres.
    pub bounds: [f64; 4],
}

impl Scenario {
    /// The walkable area of this scenario: the floor its walls bound around
    /// the centre of the start region.
    pub fn walkable_area(&self) -> Result<WalkableArea, ScenarioError> {
        let polygon = walkable::walkable_area(&self.wall_segments(), start_centre(&self.start.region))
            .map_err(|e| self.invalid("walls", e))?;
        Ok(WalkableArea {
            wkt: walkable::to_wkt(&polygon),
            area: walkable::area_of(&polygon),
            bounds: walkable::bounds_of(&polygon),
        })
    }

    /// This scenario with its walls replaced by those whose faces are the
    /// rings of the walkable area `wkt` (`thickness` metres thick), checked
    /// like a scenario file; `origin` names the WKT in errors.
    pub fn with_walls_from_wkt(&self, wkt: &str, thickness: f64, origin: &str) -> Result<Scenario, ScenarioError> {
        let rings = walkable::walls_from_wkt(wkt, thickness).map_err(|e| ScenarioError::Invalid {
            file: origin.to_string(),
            field: "walkable area".into(),
            reason: e.to_string(),
        })?;
        let mut scenario = self.clone();
        scenario.walls = rings.into_iter().map(|points| WallSpec { points, thickness }).collect();
        scenario.validate(origin)?;
        Ok(scenario)
    }

    fn invalid(&self, field: &str, e: WalkableError) -> ScenarioError {
        ScenarioError::Invalid { file: self.name.clone(), field: field.into(), reason: e.to_string() }
    }
}

/// The centre of a start region.
fn start_centre(region: &Region) -> Point {
    match region {
        Region::Point { at } => *at,
        Region::Box { min, max } => [(min[0] + max[0]) / 2.0, (min[1] + max[1]) / 2.0],
        Region::Disc { center, .. } => *center,
    }
}
