#include "volsample/shapes/intervals.h"

#include <algorithm>

namespace vs {

void normalizeIntervals(IntervalList& list) {
  std::erase_if(list, [](const Interval& iv) { return !(iv.t1 > iv.t0); });
  std::sort(list.begin(), list.end(),
            [](const Interval& x, const Interval& y) { return x.t0 < y.t0; });
  size_t n = 0;
  for (const Interval& iv : list) {
    if (n > 0 && iv.t0 <= list[n - 1].t1) {
      list[n - 1].t1 = std::max(list[n - 1].t1, iv.t1);
    } else {
      list[n++] = iv;
    }
  }
  list.resize(n);
}

void clipIntervals(IntervalList& list, double lo, double hi) {
  size_t n = 0;
  for (const Interval& iv : list) {
    Interval c{std::max(iv.t0, lo), std::min(iv.t1, hi)};
    if (c.t1 > c.t0) list[n++] = c;
  }
  list.resize(n);
}

void intervalUnion(const IntervalList& a, const IntervalList& b, IntervalList& out) {
  out.clear();
  out.reserve(a.size() + b.size());
  // Merge by start, then coalesce: both inputs are sorted already.
  size_t i = 0, j = 0;
  while (i < a.size() || j < b.size()) {
    const Interval& next =
        (j >= b.size() || (i < a.size() && a[i].t0 <= b[j].t0)) ? a[i++] : b[j++];
    if (!out.empty() && next.t0 <= out.back().t1) {
      out.back().t1 = std::max(out.back().t1, next.t1);
    } else {
      out.push_back(next);
    }
  }
}

void intervalIntersection(const IntervalList& a, const IntervalList& b, IntervalList& out) {
  out.clear();
  size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    double lo = std::max(a[i].t0, b[j].t0);
    double hi = std::min(a[i].t1, b[j].t1);
    if (hi > lo) out.push_back({lo, hi});
    if (a[i].t1 < b[j].t1) {
      ++i;
    } else {
      ++j;
    }
  }
}

void intervalDifference(const IntervalList& a, const IntervalList& b, IntervalList& out) {
  out.clear();
  size_t j = 0;
  for (const Interval& iv : a) {
    double start = iv.t0;
    while (j < b.size() && b[j].t1 <= start) ++j;
    size_t k = j;
    while (k < b.size() && b[k].t0 < iv.t1) {
      if (b[k].t0 > start) out.push_back({start, b[k].t0});
      start = std::max(start, b[k].t1);
      if (b[k].t1 >= iv.t1) break;
      ++k;
    }
    if (iv.t1 > start) out.push_back({start, iv.t1});
  }
}

double intervalMeasure(const IntervalList& list) {
  double m = 0.0;
  for (const Interval& iv : list) m += iv.t1 - iv.t0;
  return m;
}

bool intervalContains(const IntervalList& list, double t) {
  auto it = std::upper_bound(list.begin(), list.end(), t,
                             [](double x, const Interval& iv) { return x < iv.t0; });
  if (it == list.begin()) return false;
  --it;
  return t <= it->t1;
}

}  // namespace vs
