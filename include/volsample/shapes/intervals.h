// Boolean operations on ray interval lists (sorted, disjoint [t0, t1] pieces),
// used by CSG and by primitives made of several convex pieces.
#pragma once

#include "volsample/shapes/shape.h"

namespace vs {

/// Sorts, merges overlapping or touching pieces and drops empty ones (t1 <= t0).
void normalizeIntervals(IntervalList& list);

/// Keeps only the parts of `list` inside [lo, hi]; `list` stays sorted and disjoint.
void clipIntervals(IntervalList& list, double lo, double hi);

/// out = a ∪ b, a ∩ b, a \ b. Inputs sorted and disjoint; `out` must not alias them.
void intervalUnion(const IntervalList& a, const IntervalList& b, IntervalList& out);
void intervalIntersection(const IntervalList& a, const IntervalList& b, IntervalList& out);
void intervalDifference(const IntervalList& a, const IntervalList& b, IntervalList& out);

/// Total length of the pieces.
double intervalMeasure(const IntervalList& list);

/// Whether t lies in one of the (closed) pieces.
bool intervalContains(const IntervalList& list, double t);

}  // namespace vs
