//! The coordinate transform that maps a recording's floor coordinates into
//! a scenario's frame.
//!
//! Recordings use whatever axes and origin the camera set-up had; scenarios
//! have their own. A scenario file embeds this transform as
//! `[demo_transform]`, e.g.
//!
//! ```toml
//! [demo_transform]
//! unit_scale = 0.01   # the file is in centimetres
//! swap_xy = true
//! flip_y = true
//! offset = [1.8, 0.0] # metres, added last
//! ```

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Maps recorded coordinates into the scenario frame.
///
/// Applied to every position, in this order:
///
/// 1. multiply by the unit scale (metres per file unit),
/// 2. swap x and y if `swap_xy`,
/// 3. negate x if `flip_x`, then negate y if `flip_y`,
/// 4. add `offset` (metres).
///
/// Velocities get steps 1 to 3 (an offset does not move a velocity).
/// The default is the identity beyond the format's own unit conversion:
/// no swap, no flips, no offset, and the format's native unit
/// (centimetres for Juelich, metres for CSV and ETH).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DatasetTransform {
    /// Metres per file unit (0.01 for centimetres). Absent: the format's
    /// native unit, see [`TraceFormat::native_unit_scale`](crate::demos::import::TraceFormat::native_unit_scale).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub unit_scale: Option<f64>,
    /// Exchange the x and y axes (after scaling).
    pub swap_xy: bool,
    /// Mirror the x axis (after the swap).
    pub flip_x: bool,
    /// Mirror the y axis (after the swap).
    pub flip_y: bool,
    /// Translation in metres, added after scaling, swapping and flipping.
    pub offset: [f64; 2],
}

/// Why a [`DatasetTransform`] cannot be used.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TransformError {
    /// The unit scale must be a finite positive number (mirroring is done
    /// with the flips, not with a negative scale).
    #[error("unit_scale must be finite and positive, got {0}")]
    UnitScale(f64),
    /// The offset must be finite.
    #[error("offset must be finite, got [{}, {}]", .0[0], .0[1])]
    Offset([f64; 2]),
}

impl DatasetTransform {
    /// Checks that the transform maps finite points to finite points.
    pub fn validate(&self) -> Result<(), TransformError> {
        if let Some(scale) = self.unit_scale {
            if !(scale.is_finite() && scale > 0.0) {
                return Err(TransformError::UnitScale(scale));
            }
        }
        if !self.offset.iter().all(|v| v.is_finite()) {
            return Err(TransformError::Offset(self.offset));
        }
        Ok(())
    }

    /// The scale in use when the format's native unit is `native_unit`
    /// metres per file unit.
    pub fn scale_for(&self, native_unit: f64) -> f64 {
        self.unit_scale.unwrap_or(native_unit)
    }

    /// Maps a recorded position (file units) to scenario metres.
    pub fn apply_point(&self, p: [f64; 2], native_unit: f64) -> [f64; 2] {
        let [x, y] = self.apply_vector(p, native_unit);
        [x + self.offset[0], y + self.offset[1]]
    }

    /// Maps a recorded velocity (file units per second) to metres per
    /// second in the scenario frame: scale, swap and flips, no offset.
    pub fn apply_vector(&self, v: [f64; 2], native_unit: f64) -> [f64; 2] {
        let scale = self.scale_for(native_unit);
        let [mut x, mut y] = [v[0] * scale, v[1] * scale];
        if self.swap_xy {
            std::mem::swap(&mut x, &mut y);
        }
        if self.flip_x {
            x = -x;
        }
        if self.flip_y {
            y = -y;
        }
        [x, y]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_apply_in_documented_order() {
        let t =
            DatasetTransform { unit_scale: Some(0.01), swap_xy: true, flip_x: true, flip_y: false, offset: [1.0, 2.0] };
        // (300 cm, 100 cm) -> (3, 1) m -> swap (1, 3) -> flip x (-1, 3) -> +offset.
        assert_eq!(t.apply_point([300.0, 100.0], 1.0), [0.0, 5.0]);
        assert_eq!(t.apply_vector([300.0, 100.0], 1.0), [-1.0, 3.0]);
    }

    #[test]
    fn default_is_identity_with_native_unit() {
        let t = DatasetTransform::default();
        assert_eq!(t.apply_point([150.0, -20.0], 0.01), [1.5, -0.2]);
        assert!(t.validate().is_ok());
    }

    #[test]
    fn parses_from_toml_and_rejects_unknown_keys() {
        let t: DatasetTransform = toml::from_str("flip_y = true\noffset = [0.5, 0.0]").unwrap();
        assert!(t.flip_y && !t.flip_x && t.unit_scale.is_none());
        assert_eq!(t.offset, [0.5, 0.0]);
        assert!(toml::from_str::<DatasetTransform>("scale = 2.0").is_err());
    }

    #[test]
    fn rejects_non_positive_scale() {
        let t = DatasetTransform { unit_scale: Some(-1.0), ..Default::default() };
        assert_eq!(t.validate(), Err(TransformError::UnitScale(-1.0)));
    }
}
