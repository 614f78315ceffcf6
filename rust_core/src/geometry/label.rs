//! Labels: sets of regions as bitmasks (bit `i` ⇔ region `i` of the layout), and the rule that
//! decides how the robot radius enters the labelling.

use serde::{Deserialize, Serialize};

/// A set of regions: bit `i` set ⇔ region `i` (in layout order) is in the set.
pub type Label = u64;

/// The most regions a layout may hold (the width of [`Label`]).
pub const MAX_REGIONS: usize = 64;

/// How the robot radius `r` enters the membership test.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LabelRule {
    /// The point itself (no radius).
    Exact,
    /// Regions shrunk by `r`: the whole robot disc is inside (for regions to reach).
    Reach,
    /// Regions inflated by `r`: some part of the robot disc touches (for regions to avoid).
    Avoid,
}

impl LabelRule {
    /// The signed-distance margin of the rule: `0`, `−r` or `+r`.
    #[inline]
    pub fn margin(self, radius: f64) -> f64 {
        match self {
            Self::Exact => 0.0,
            Self::Reach => -radius,
            Self::Avoid => radius,
        }
    }

    /// Parses `"exact"`, `"reach"` or `"avoid"`.
    pub fn parse(text: &str) -> Option<Self> {
        match text {
            "exact" => Some(Self::Exact),
            "reach" => Some(Self::Reach),
            "avoid" => Some(Self::Avoid),
            _ => None,
        }
    }
}

/// The indices of the set bits of `label`, ascending.
pub fn label_indices(label: Label) -> impl Iterator<Item = usize> {
    (0..MAX_REGIONS).filter(move |i| label >> i & 1 == 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn margins_and_parsing() {
        assert_eq!(LabelRule::Reach.margin(0.1), -0.1);
        assert_eq!(LabelRule::Avoid.margin(0.1), 0.1);
        assert_eq!(LabelRule::Exact.margin(0.1), 0.0);
        assert_eq!(LabelRule::parse("avoid"), Some(LabelRule::Avoid));
        assert_eq!(LabelRule::parse("Avoid"), None);
        assert_eq!(
            label_indices(0b1010_0001).collect::<Vec<_>>(),
            vec![0, 5, 7]
        );
    }
}
