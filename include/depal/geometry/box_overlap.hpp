#pragma once
// Separating-axis test between oriented boxes: interpenetration checks for the scene generators
// and support / on-top queries.

#include "depal/geometry/box.hpp"

namespace depal {

/// Largest signed separation (mm) of the two boxes' projections over the 15 separating-axis
/// candidates (3 face normals of each box, 9 edge-edge cross products). Positive: the boxes are
/// disjoint and at least this far apart (exactly their distance when the closest features are
/// parallel faces); zero: touching; negative: they overlap on every axis and -value bounds the
/// depth by which they interpenetrate.
double sat_separation(const OrientedBox& a, const OrientedBox& b);

/// True when the boxes interpenetrate by more than tolerance_mm (touching is not overlapping).
inline bool boxes_overlap(const OrientedBox& a, const OrientedBox& b, double tolerance_mm = 1e-6) {
  return sat_separation(a, b) < -tolerance_mm;
}

}  // namespace depal
