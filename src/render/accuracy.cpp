#include "volsample/render/accuracy.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>

#include "volsample/core/error.h"
#include "volsample/filters/eq1_tables.h"
#include "volsample/render/camera.h"
#include "volsample/render/discrete_tracer.h"
#include "volsample/shapes/box.h"
#include "volsample/shapes/csg.h"
#include "volsample/shapes/cylinder.h"
#include "volsample/shapes/sphere.h"
#include "volsample/shapes/transformed.h"
#include "volsample/voxelize/voxelizer.h"

namespace vs {

namespace {

void accumulate(ErrorStats& s, double e) {
  ++s.count;
  s.mean += e;
  s.rms += e * e;
  s.max = std::max(s.max, e);
  s.values.push_back(float(e));
}

void finish(ErrorStats& s) {
  if (s.count == 0) return;
  s.mean /= double(s.count);
  s.rms = std::sqrt(s.rms / double(s.count));
  const std::size_t k = std::min(s.values.size() - 1, std::size_t(0.99 * double(s.values.size())));
  std::nth_element(s.values.begin(), s.values.begin() + std::ptrdiff_t(k), s.values.end());
  s.p99 = s.values[k];
  s.values = {};
}

// The volume sampled shape and the discrete tracer over it, as the render
// command builds them (the distance reconstruction reads the filter's profile).
struct Study {
  VoxelizeResult vr;
  std::unique_ptr<VolumeSampler> sampler;
  std::unique_ptr<DiscreteTracer> tracer;
  Study(const AccuracyOptions& o, const Object& object) {
    if (o.filter.kernel == Kernel::Cell)
      throw Error(
          "accuracy: --filter cell (partial volumes) has no radial profile for the tracers to "
          "invert; use bartlett, box or gaussian");
    Grid grid;
    grid.dims = {o.dims, o.dims, o.dims};
    VoxelizeOptions vo;
    vo.model = o.model;
    vo.filter = o.filter;
    vo.dtype = o.dtype;
    vr = voxelize(grid, {object}, vo);
    sampler = std::make_unique<VolumeSampler>(vr.volume);
    DiscreteTracerOptions to;
    to.step = o.step;
    to.bisectionLevels = o.bisectionLevels;
    to.brickSize = o.brickSize;
    to.normals = o.normals;
    to.cubicHits = o.cubicHits;
    to.reconstruction = o.reconstruction;
    if (o.model == Model::Distance)
      to.profile = &Eq1Tables::forFilter(Filter(o.filter))->halfSpace();
    tracer =
        std::make_unique<DiscreteTracer>(*sampler, std::vector<const Shape*>{object.shape.get()},
                                         std::vector<double>{vr.objects[0].surfaceDensity}, to);
  }
};

// An orthographic view of a shape of radius r around c along d.
Camera studyCamera(const AccuracyOptions& o, double r) {
  const Vec3 d = glm::normalize(o.viewDir);
  const Vec3 up = std::abs(d.z) < 0.9 ? Vec3(0, 0, 1) : Vec3(0, 1, 0);
  return Camera(Camera::Type::Orthographic, o.center - d * (2.0 * r), o.center, up, 2.2 * r);
}

void initImages(AccuracyReport& rep, int width) {
  rep.width = width;
  const std::size_t n = std::size_t(width) * std::size_t(width);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  rep.intersectionError.assign(n, nan);
  rep.normalError.assign(n, nan);
  rep.surfaceError.assign(n, nan);
  rep.kind.assign(n, 0);
}

double angleDeg(const Vec3& a, const Vec3& b) {
  return std::acos(std::clamp(glm::dot(a, b), -1.0, 1.0)) * 180.0 / kPi;
}

}  // namespace

AccuracyReport sphereAccuracy(const AccuracyOptions& o) {
  Object sphere;
  sphere.type = "sphere";
  sphere.shape = std::make_shared<Sphere>(o.center, o.radius);
  const Study study(o, sphere);
  const DiscreteTracer& tracer = *study.tracer;
  const Camera cam = studyCamera(o, o.radius);
  AccuracyReport rep;
  initImages(rep, o.width);
  TraceCounters counters;
  for (int y = 0; y < o.width; ++y)
    for (int x = 0; x < o.width; ++x) {
      const Ray ray = cam.pixelRay(x, y, o.width, o.width);
      // The exact intersection: |origin + t dir - c| = r.
      const Vec3 oc = ray.origin - o.center;
      const double b = glm::dot(oc, ray.dir);
      const double disc = b * b - (glm::dot(oc, oc) - o.radius * o.radius);
      const bool exactHit = disc >= 0.0;
      const double tExact = exactHit ? -b - std::sqrt(disc) : 0.0;
      const double impact = std::sqrt(std::max(0.0, glm::dot(oc, oc) - b * b));
      const TraceResult r =
          tracer.trace(ray, 0.0, std::numeric_limits<double>::infinity(), false, false, counters);
      const std::size_t i = std::size_t(y) * o.width + x;
      ++rep.rays;
      if (r.hit && exactHit) {
        rep.kind[i] = 1;
        const double e = std::abs(r.t - tExact);  // spacing 1: world = voxels
        // The normal error at the hit's own point (the sphere's radial there).
        const double ang =
            angleDeg(tracer.normal(r.position, 0), glm::normalize(r.position - o.center));
        const double se = std::abs(glm::length(r.position - o.center) - o.radius);
        rep.intersectionError[i] = float(e);
        rep.normalError[i] = float(ang);
        rep.surfaceError[i] = float(se);
        accumulate(rep.intersection, e);
        accumulate(rep.normal, ang);
        accumulate(rep.surface, se);
        if (impact > o.radius - 2.0) {
          accumulate(rep.rimIntersection, e);
          accumulate(rep.rimNormal, ang);
        } else {
          accumulate(rep.coreIntersection, e);
          accumulate(rep.coreNormal, ang);
        }
      } else if (r.hit) {
        rep.kind[i] = 2;
        ++rep.falseHits;
        accumulate(rep.falseHitDistance, glm::length(r.position - o.center) - o.radius);
      } else if (exactHit) {
        rep.kind[i] = 3;
        ++rep.falseMisses;
        accumulate(rep.falseMissDepth, o.radius - impact);
      }
    }
  for (ErrorStats* s :
       {&rep.intersection, &rep.surface, &rep.normal, &rep.coreIntersection, &rep.coreNormal,
        &rep.rimIntersection, &rep.rimNormal, &rep.falseHitDistance, &rep.falseMissDepth})
    finish(*s);
  return rep;
}

namespace {

// A convex solid with sharp edges, as the cube and cylinder studies see it.
struct SolidStudyShape {
  std::shared_ptr<const Shape> shape;
  std::string type;
  double extent = 0.0;  // the camera's half width
  // The exact chord [tIn, tOut] of a ray through the solid (tIn >= tOut: a miss).
  std::function<void(const Ray&, double&, double&)> chord;
  // Whether a point of the true surface lies within 2 voxels of an edge.
  std::function<bool(const Vec3&)> nearEdge;
  // The true outward normal of the face nearest a point (away from edges).
  std::function<Vec3(const Vec3&)> faceNormal;
};

// The first interval of a shape's exact ray intervals, as a chord.
std::function<void(const Ray&, double&, double&)> firstChord(std::shared_ptr<const Shape> shape) {
  return [shape](const Ray& ray, double& tIn, double& tOut) {
    IntervalList in;
    shape->rayIntervals(ray.origin, ray.dir, std::numeric_limits<double>::infinity(), in);
    tIn = 0.0, tOut = -1.0;
    if (!in.empty()) tIn = std::max(0.0, in.front().t0), tOut = in.front().t1;
  };
}

// Every ray of the oblique orthographic view, traced and compared with the
// exact solid: hits (their distance to the solid: |signed distance| is exact
// for these shapes), hits near an edge, face normals, false hits (their
// distance) and false misses (the depth of the chord's deepest point: the
// distance of a convex solid is convex along a line).
AccuracyReport solidAccuracy(const AccuracyOptions& o, const SolidStudyShape& solid) {
  Object object;
  object.type = solid.type;
  object.shape = solid.shape;
  const Study study(o, object);
  const DiscreteTracer& tracer = *study.tracer;
  const Shape& shape = *solid.shape;
  const Camera cam = studyCamera(o, solid.extent);
  AccuracyReport rep;
  initImages(rep, o.width);
  TraceCounters counters;
  const double inf = std::numeric_limits<double>::infinity();
  for (int y = 0; y < o.width; ++y)
    for (int x = 0; x < o.width; ++x) {
      const Ray ray = cam.pixelRay(x, y, o.width, o.width);
      double tIn = 0.0, tOut = -1.0;
      solid.chord(ray, tIn, tOut);
      const bool exactHit = tIn < tOut;
      const TraceResult r = tracer.trace(ray, 0.0, inf, false, false, counters);
      const std::size_t i = std::size_t(y) * o.width + x;
      ++rep.rays;
      if (r.hit) {
        const double se = std::abs(shape.signedDistance(r.position));
        rep.surfaceError[i] = float(se);
        if (exactHit) {
          rep.kind[i] = 1;
          rep.intersectionError[i] = float(std::abs(r.t - tIn));
          accumulate(rep.intersection, std::abs(r.t - tIn));
          accumulate(rep.surface, se);
          if (solid.nearEdge(ray.at(tIn))) {
            accumulate(rep.edgeSurface, se);
          } else {
            const double ang = angleDeg(tracer.normal(r.position, 0), solid.faceNormal(r.position));
            rep.normalError[i] = float(ang);
            accumulate(rep.normal, ang);
          }
        } else {
          rep.kind[i] = 2;
          ++rep.falseHits;
          accumulate(rep.falseHitDistance, se);
        }
      } else if (exactHit) {
        rep.kind[i] = 3;
        ++rep.falseMisses;
        double a = tIn, b = tOut;
        for (int it = 0; it < 80; ++it) {
          const double m1 = a + (b - a) / 3.0, m2 = b - (b - a) / 3.0;
          if (shape.signedDistance(ray.at(m1)) < shape.signedDistance(ray.at(m2)))
            b = m2;
          else
            a = m1;
        }
        const double depth = -shape.signedDistance(ray.at(0.5 * (a + b)));
        rep.surfaceError[i] = float(depth);
        accumulate(rep.falseMissDepth, depth);
      }
    }
  for (ErrorStats* s : {&rep.intersection, &rep.surface, &rep.normal, &rep.edgeSurface,
                        &rep.falseHitDistance, &rep.falseMissDepth})
    finish(*s);
  return rep;
}

}  // namespace

AccuracyReport cubeAccuracy(const AccuracyOptions& o) {
  const double h = 0.5 * o.cubeSide;
  const Mat3 rot = rotationFromAxisAngle(o.cubeAxis, o.cubeAngleDeg);
  const Mat3 toLocal = glm::transpose(rot);
  SolidStudyShape solid;
  solid.shape = std::make_shared<Box>(o.center, Vec3(h), rot);
  solid.type = "box";
  solid.extent = h * std::sqrt(3.0);
  // Slabs in the box's frame.
  solid.chord = [&](const Ray& ray, double& tIn, double& tOut) {
    const Vec3 lo = toLocal * (ray.origin - o.center), ld = toLocal * ray.dir;
    tIn = 0.0, tOut = std::numeric_limits<double>::infinity();
    for (int a = 0; a < 3; ++a) {
      if (ld[a] == 0.0) {
        if (std::abs(lo[a]) > h) tOut = -1.0;
        continue;
      }
      const double t1 = (-h - lo[a]) / ld[a], t2 = (h - lo[a]) / ld[a];
      tIn = std::max(tIn, std::min(t1, t2));
      tOut = std::min(tOut, std::max(t1, t2));
    }
  };
  // Near an edge: the second smallest distance to a face plane.
  solid.nearEdge = [&](const Vec3& p) {
    const Vec3 q = toLocal * (p - o.center);
    double m[3] = {h - std::abs(q.x), h - std::abs(q.y), h - std::abs(q.z)};
    std::sort(m, m + 3);
    return m[1] < 2.0;
  };
  solid.faceNormal = [&](const Vec3& p) {
    const Vec3 ql = toLocal * (p - o.center);
    int a = 0;
    for (int k = 1; k < 3; ++k)
      if (std::abs(ql[k]) - h > std::abs(ql[a]) - h) a = k;
    Vec3 nl(0.0);
    nl[a] = ql[a] > 0 ? 1.0 : -1.0;
    return rot * nl;
  };
  return solidAccuracy(o, solid);
}

AccuracyReport cylinderAccuracy(const AccuracyOptions& o) {
  const Vec3 axis = rotationFromAxisAngle(o.cubeAxis, o.cubeAngleDeg) * Vec3(0.0, 0.0, 1.0);
  const double r = o.cylinderRadius, hh = 0.5 * o.cylinderHeight;
  auto cylinder = std::make_shared<Cylinder>(o.center - hh * axis, o.center + hh * axis, r);
  SolidStudyShape solid;
  solid.shape = cylinder;
  solid.type = "cylinder";
  solid.extent = std::hypot(r, hh);
  solid.chord = firstChord(cylinder);
  // Axial offset from the middle and distance from the axis.
  auto local = [&](const Vec3& p, double& z, double& rho) {
    const Vec3 w = p - o.center;
    z = glm::dot(w, axis);
    rho = glm::length(w - z * axis);
  };
  // Near a rim: within 2 voxels of a cap plane and of the side.
  solid.nearEdge = [&](const Vec3& p) {
    double z, rho;
    local(p, z, rho);
    return hh - std::abs(z) < 2.0 && r - rho < 2.0;
  };
  solid.faceNormal = [&](const Vec3& p) {
    double z, rho;
    local(p, z, rho);
    if (std::abs(z) - hh > rho - r) return z > 0.0 ? axis : -axis;
    const Vec3 w = p - o.center;
    return glm::normalize(w - z * axis);
  };
  return solidAccuracy(o, solid);
}

AccuracyReport notchAccuracy(const AccuracyOptions& o) {
  // The cube of cubeAccuracy minus the octant nearest the camera (a CSG
  // difference of two boxes): three concave edges meet at a concave corner
  // in its centre, beside the cube's convex ones. In the cube's frame,
  // flipped per axis (s) so the notch is q > 0: the solid's faces lie on the
  // planes |q_a| = h and, where they bound the notch, q_a = 0.
  const double h = 0.5 * o.cubeSide;
  const Mat3 rot = rotationFromAxisAngle(o.cubeAxis, o.cubeAngleDeg);
  const Mat3 toLocal = glm::transpose(rot);
  const Vec3 towardsEye = toLocal * -glm::normalize(o.viewDir);
  Vec3 s;
  for (int a = 0; a < 3; ++a) s[a] = towardsEye[a] >= 0.0 ? 1.0 : -1.0;
  // The notch box reaches past the cube, so only its faces inside it count.
  const double m = 0.5 * (h + 4.0);
  auto cube = std::make_shared<Box>(o.center, Vec3(h), rot);
  auto notch = std::make_shared<Box>(o.center + rot * (s * m), Vec3(m), rot);
  auto solidShape =
      std::make_shared<CsgShape>(CsgOp::Difference, std::vector<ShapePtr>{cube, notch});
  SolidStudyShape solid;
  solid.shape = solidShape;
  solid.type = "difference";
  solid.extent = h * std::sqrt(3.0);
  solid.chord = firstChord(solidShape);
  // The face planes' distances from p: |q_a| = h (outward +-a), q_a = 0 (outward +a).
  auto planes = [=](const Vec3& p, double(&d)[6], Vec3(&n)[6]) {
    const Vec3 q = s * (toLocal * (p - o.center));
    for (int a = 0; a < 3; ++a) {
      Vec3 e(0.0);
      e[a] = s[a];
      d[a] = h - std::abs(q[a]);
      n[a] = rot * (q[a] >= 0.0 ? e : -e);
      d[3 + a] = std::abs(q[a]);
      n[3 + a] = rot * e;
    }
  };
  // Near an edge: within 2 voxels of two face planes (also where one of
  // them bounds no face there: a stricter split, never a laxer one).
  solid.nearEdge = [=](const Vec3& p) {
    double d[6];
    Vec3 n[6];
    planes(p, d, n);
    return std::count_if(d, d + 6, [](double x) { return x < 2.0; }) >= 2;
  };
  solid.faceNormal = [=](const Vec3& p) {
    double d[6];
    Vec3 n[6];
    planes(p, d, n);
    return n[std::min_element(d, d + 6) - d];
  };
  return solidAccuracy(o, solid);
}

const char* antialiasStudyScene(bool sphereOnly) {
  if (sphereOnly)
    return R"({
  "grid": { "dims": [64, 64, 64] },
  "objects": [
    { "type": "sphere", "center": [31.7, 32.2, 32.4], "radius": 21.3, "material": {"color": [1, 1, 1]} } ],
  "camera": { "type": "orthographic", "eye": [32, -30, 44], "look_at": [32, 32, 32], "width": 50 },
  "render": { "width": 128, "height": 128, "shading": "flat" }
})";
  return R"({
  "grid": { "dims": [64, 64, 64] },
  "objects": [
    { "type": "sphere", "center": [20.3, 32.2, 36.1], "radius": 13.4, "material": {"color": [1, 1, 1]} },
    { "type": "box", "center": [45.1, 32.3, 38.7], "size": [13, 20, 15], "rotate": [20, 30, 17],
      "material": {"color": [1, 1, 1]} },
    { "type": "disk", "center": [32.4, 30.0, 16.2], "normal": [0.2, -0.8, 1], "radius": 16,
      "thickness": 2, "material": {"color": [1, 1, 1]} } ],
  "camera": { "type": "orthographic", "eye": [32, -30, 44], "look_at": [32, 32, 28], "width": 60 },
  "render": { "width": 128, "height": 128, "shading": "flat" }
})";
}

std::vector<EdgeStats> antialiasStudy(RenderInputs in, int refSpp) {
  in.settings.shading = Shading::Flat;
  in.settings.tracer = TracerKind::Analytic;
  in.settings.spp = refSpp;
  const RenderOutput ref = render(in);
  const int W = ref.width, H = ref.height;
  auto grey = [](const RenderOutput& o, int x, int y) {
    const std::size_t i = (std::size_t(y) * o.width + x) * 3;
    return (o.color[i] + o.color[i + 1] + o.color[i + 2]) / 3.0;
  };
  std::vector<char> edge(std::size_t(W) * H, 0);
  for (int y = 1; y + 1 < H; ++y)
    for (int x = 1; x + 1 < W; ++x) {
      double lo = 1e9, hi = -1e9;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const double v = grey(ref, x + dx, y + dy);
          lo = std::min(lo, v), hi = std::max(hi, v);
        }
      edge[std::size_t(y) * W + x] = hi - lo > 0.05;
    }
  auto compare = [&](const std::string& name, const RenderOutput& o) {
    EdgeStats s;
    s.mode = name;
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        if (!edge[std::size_t(y) * W + x]) continue;
        const double e = grey(o, x, y) - grey(ref, x, y);
        ++s.pixels;
        s.rmse += e * e, s.bias += e, s.maxAbs = std::max(s.maxAbs, std::abs(e));
      }
    if (s.pixels) s.rmse = std::sqrt(s.rmse / double(s.pixels)), s.bias /= double(s.pixels);
    return s;
  };
  std::vector<EdgeStats> out;
  in.settings.spp = 1;
  out.push_back(compare("analytic 1 spp", render(in)));
  in.settings.tracer = TracerKind::Discrete;
  for (Antialias a : {Antialias::Off, Antialias::Closeness, Antialias::Coverage}) {
    in.settings.antialias = a;
    out.push_back(compare(fmt::format("discrete, {}", antialiasName(a)), render(in)));
  }
  return out;
}

Image errorImage(const AccuracyReport& rep, const std::vector<float>& errors,
                 const double bins[3]) {
  Image img;
  img.width = img.height = rep.width;
  img.channels = 3;
  img.pixels.resize(std::size_t(rep.width) * rep.width * 3);
  for (std::size_t i = 0; i < errors.size(); ++i) {
    std::uint8_t c[3] = {0, 0, 0};
    switch (rep.kind[i]) {
      case 1: {
        const double e = errors[i];
        if (e < bins[0])
          c[1] = 200;  // green
        else if (e < bins[1])
          c[0] = 230, c[1] = 220;  // yellow
        else if (e < bins[2])
          c[0] = 220;  // red
        else
          c[0] = 230, c[2] = 230;  // magenta: beyond the paper's bins
        break;
      }
      case 2:
        c[2] = 255;
        break;  // false hit: blue
      case 3:
        c[0] = c[1] = c[2] = 255;
        break;  // false miss: white
      default:
        break;
    }
    for (int a = 0; a < 3; ++a) img.pixels[i * 3 + a] = c[a];
  }
  return img;
}

}  // namespace vs
