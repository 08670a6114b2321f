#include "volsample/render/dvr.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "volsample/core/error.h"
#include "volsample/core/json_at.h"
#include "volsample/filters/eq1_tables.h"
#include "volsample/render/discrete_tracer.h"
#include "volsample/render/sampler.h"
#include "volsample/render/skip_grid.h"
#include "volsample/voxelize/voxelizer.h"

namespace vs {

// --- transfer function ---------------------------------------------------------

TransferFunction::TransferFunction(std::vector<TransferPoint> points) : points_(std::move(points)) {
  if (points_.empty()) throw Error("transfer function: needs at least one point");
  for (std::size_t i = 0; i < points_.size(); ++i) {
    const TransferPoint& p = points_[i];
    if (i > 0 && !(p.value > points_[i - 1].value))
      throw Error(fmt::format("transfer function: point {}: values must increase", i));
    if (!(p.opacity >= 0.0 && p.opacity <= 1.0))
      throw Error(fmt::format("transfer function: point {}: opacity must be in [0, 1]", i));
  }
  // Opacity is 0 below the last of the leading zero-opacity points.
  transparentBelow_ = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < points_.size() && points_[i].opacity == 0.0; ++i)
    transparentBelow_ =
        i + 1 < points_.size() ? points_[i].value : std::numeric_limits<double>::infinity();
}

void TransferFunction::evaluate(double d, Vec3& color, double& opacity) const {
  const auto& p = points_;
  if (d <= p.front().value) {
    color = p.front().color, opacity = p.front().opacity;
    return;
  }
  if (d >= p.back().value) {
    color = p.back().color, opacity = p.back().opacity;
    return;
  }
  std::size_t i = 1;
  while (p[i].value < d) ++i;
  const double w = (d - p[i - 1].value) / (p[i].value - p[i - 1].value);
  color = p[i - 1].color + w * (p[i].color - p[i - 1].color);
  opacity = p[i - 1].opacity + w * (p[i].opacity - p[i - 1].opacity);
}

// --- settings --------------------------------------------------------------------

const std::vector<std::string>& dvrKeys() {
  static const std::vector<std::string> keys = {"transfer_function", "opacity_cutoff",
                                                "volume_shading"};
  return keys;
}

DvrSettings parseDvrSettings(const nlohmann::json& keys, const std::string& path) {
  DvrSettings s;
  if (keys.is_null()) return s;
  const JsonAt n(keys, path);
  if (n.has("transfer_function")) {
    const JsonAt tf = n.at("transfer_function");
    if (tf.arraySize() == 0) tf.fail("must be a non-empty array of {value, color, opacity} points");
    s.transfer.clear();
    for (std::size_t i = 0; i < tf.arraySize(); ++i) {
      const JsonAt p = tf.at(i);
      p.requireObject({"value", "color", "opacity"});
      TransferPoint t;
      const JsonAt v = p.at("value");
      t.value = v.number();
      if (!s.transfer.empty() && !(t.value > s.transfer.back().value))
        v.fail(
            fmt::format("must increase (got {:g} after {:g})", t.value, s.transfer.back().value));
      if (p.has("color")) t.color = p.at("color").color();
      if (p.has("opacity")) t.opacity = p.at("opacity").inRange(0.0, 1.0);
      s.transfer.push_back(t);
    }
  }
  if (n.has("opacity_cutoff")) {
    const JsonAt c = n.at("opacity_cutoff");
    s.opacityCutoff = c.inRange(0.0, 1.0);
    if (s.opacityCutoff == 0.0) c.fail("must be positive");
  }
  if (n.has("volume_shading")) {
    const JsonAt v = n.at("volume_shading");
    const std::string m = v.string();
    if (m != "phong" && m != "none") v.fail("must be \"phong\" or \"none\"");
    s.volumeShading = m == "phong";
  }
  return s;
}

// --- rendering -------------------------------------------------------------------

namespace {

struct Hit {
  bool any = false;
  Vec3 position{0.0}, normal{0.0};
};

}  // namespace

struct DvrRenderer::Impl {
  Impl(const RenderInputs& in, const DvrSettings& d)
      : in_(in), s_(in.settings), tf_(d.transfer), d_(d) {
    const Scene& scene = *in.scene;
    const Grid& g = scene.grid;
    unit_ = g.voxelUnit();
    step_ = s_.step * unit_;
    // Opacity correction 1 - (1 - a)^(step / voxel) by table (pow per sample
    // was an eighth of the time); linear between 4096 entries, error < 1e-7.
    corrected_.resize(kAlphaTable + 2);
    for (int i = 0; i <= kAlphaTable; ++i)
      corrected_[std::size_t(i)] = 1.0 - std::pow(1.0 - double(i) / kAlphaTable, step_ / unit_);
    corrected_[kAlphaTable + 1] = 1.0;
    std::vector<std::size_t> scans, geometry;
    for (std::size_t i = 0; i < scene.objects.size(); ++i) {
      if (containsSampledData(scene.objects[i])) {
        scans.push_back(i);
        if (scanMaterial_ < 0) scanMaterial_ = int(i);
      } else {
        geometry.push_back(i);
        geomIndex_.push_back(int(i));
      }
    }
    // The scan in float32 (the transfer function sees its full precision),
    // the geometry in the scene's dtype, as the surface mode has it.
    std::vector<double> thresholds;
    scanVolume_ = voxelizeGroup(scans, DType::Float32, nullptr);
    scan_ = std::make_unique<VolumeSampler>(scanVolume_);
    if (s_.skipEmpty) scanSkip_ = std::make_unique<SkipGrid>(*scan_, s_.brickSize);
    if (!geometry.empty()) {
      geomVolume_ = voxelizeGroup(geometry, scene.dtype, &thresholds);
      std::vector<const Shape*> shapes;
      for (int i : geomIndex_) shapes.push_back(scene.objects[std::size_t(i)].shape.get());
      geom_ = std::make_unique<VolumeSampler>(geomVolume_);
      // Every tracer setting, "hits" included (it used to be dropped here).
      // Made here by in_.model: the distance model's profile is known.
      DiscreteTracerOptions options = DiscreteTracerOptions::from(s_);
      if (in_.model == Model::Distance)
        options.profile = &Eq1Tables::forFilter(Filter(in_.filter))->halfSpace();
      tracer_ = std::make_unique<DiscreteTracer>(*geom_, shapes, thresholds, options);
    }
  }

  // The objects `ids` (scene indices) in one volume, by maximum; errors name
  // the scene file and the object as the voxelize command does.
  Volume voxelizeGroup(const std::vector<std::size_t>& ids, DType dtype,
                       std::vector<double>* thresholds) const {
    const Scene& scene = *in_.scene;
    Volume vol(scene.grid, dtype);
    const auto tables = Eq1Tables::forFilter(Filter(in_.filter));
    for (std::size_t i : ids) {
      const Object& o = scene.objects[i];
      try {
        const ObjectDensity density(o, in_.model, tables, scene.grid.voxelUnit());
        voxelizeInto(vol, density);
        if (thresholds) thresholds->push_back(s_.threshold.value_or(density.surfaceDensity()));
      } catch (const Error& e) {
        throw Error(fmt::format("{}{}objects[{}] ({}): {}", scene.file.string(),
                                scene.file.empty() ? "" : ": ", i, o.type, e.what()));
      }
    }
    return vol;
  }

  /// Radiance along `ray` from tmin on; `hit` (primary rays) gets the first
  /// surface or the point where the scan becomes half opaque.
  Vec3 radiance(const Ray& ray, bool fromSurface, int depth, Hit* hit, TraceCounters& c) const {
    Vec3 C(0.0);
    double T = 1.0;  // transmittance so far
    const double stopT = 1.0 - d_.opacityCutoff;
    TraceResult r;
    if (tracer_) {
      r = tracer_->trace(ray, 0.0, std::numeric_limits<double>::infinity(), fromSurface,
                         s_.antialias != Antialias::Off, c);
    }
    const double tEnd = r.hit ? r.t : std::numeric_limits<double>::infinity();
    double t = 0.0;
    // A near miss in front: the scan up to it, then its layer (closeness ratio).
    if (r.nearObject >= 0 && r.nearRatio > 0.0 && r.nearT < tEnd) {
      composite(ray, t, r.nearT, C, T, hit, c);
      t = r.nearT;
      if (T > stopT) {
        const Vec3 p = ray.at(r.nearT);
        Vec3 n = tracer_->normal(p, r.nearObject);
        if (glm::length(n) == 0.0) n = -ray.dir;
        if (glm::dot(n, ray.dir) > 0.0) n = -n;
        const double a = std::clamp(r.nearRatio, 0.0, 1.0);
        C += T * a * surface(ray, p, n, r.nearObject, depth, c);
        T *= 1.0 - a;
      }
    }
    composite(ray, t, tEnd, C, T, hit, c);
    if (T <= stopT) return C;
    if (r.hit) {
      const Vec3 n = tracer_->normal(r.position, r.object);
      if (hit && !hit->any) *hit = {true, r.position, n};
      C += T * surface(ray, r.position, n, r.object, depth, c);
    } else {
      C += T * s_.background;
    }
    return C;
  }

  const Grid& grid() const { return in_.scene->grid; }

  // Front-to-back compositing of the scan over [t0, t1): samples on the
  // lattice k * step of the ray (so a split segment samples as an unsplit one),
  // in the bricks that the transfer function does not make transparent.
  void composite(const Ray& ray, double t0, double t1, Vec3& C, double& T, Hit* hit,
                 TraceCounters& c) const {
    const double stopT = 1.0 - d_.opacityCutoff;
    if (T <= stopT || !(t1 > t0)) return;
    const double cut = tf_.transparentBelow();
    auto run = [&](double a, double b) {
      for (double k = std::ceil(a / step_); k * step_ < b; k += 1.0) {
        const double t = k * step_;
        const Vec3 p = ray.at(t);
        const double D = scan_->at(p);
        ++c.samples;
        Vec3 color;
        double alpha;
        tf_.evaluate(D, color, alpha);
        if (alpha <= 0.0) continue;
        // Opacity per voxel length, corrected for the step (Max 1995).
        const double a1 = correctedAlpha(alpha);
        Vec3 lit = color;
        if (d_.volumeShading) lit = shadeScan(ray, p, color);
        C += T * a1 * lit;
        const double before = T;
        T *= 1.0 - a1;
        if (hit && !hit->any && before > 0.5 && T <= 0.5) {
          const Vec3 g = scan_->gradient(p, s_.normals);
          const double len = glm::length(g);
          *hit = {true, p, len > 0.0 ? -g / len : -ray.dir};
        }
        if (T <= stopT) return false;  // early ray termination
      }
      return true;
    };
    if (cut == std::numeric_limits<double>::infinity()) return;  // all transparent
    if (scanSkip_ && std::isfinite(cut)) {
      scanSkip_->traverse(ray, t0, t1, [&](double a, double b, float, float maxD) {
        return double(maxD) < cut ? true : run(a, b);
      });
      return;
    }
    double a = t0, b = t1;  // no skipping: every sample inside the grid's field
    if (clipToGrid(ray, a, b)) run(a, b);
  }

  double correctedAlpha(double alpha) const {
    if (alpha >= 1.0) return 1.0;
    const double u = alpha * kAlphaTable;
    const int i = static_cast<int>(u);
    const double w = u - i;
    return corrected_[std::size_t(i)] +
           w * (corrected_[std::size_t(i) + 1] - corrected_[std::size_t(i)]);
  }

  bool clipToGrid(const Ray& ray, double& t0, double& t1) const {
    const Aabb box = scan_->domainIndex();
    if (!grid().axisAligned()) {
      // An oriented grid's box is a box in index space (the parameter t is the same).
      return clipToBox(grid().indexFromWorld(ray.origin), grid().indexFromWorldVector(ray.dir), box,
                       t0, t1) &&
             t0 < t1;
    }
    const Aabb world{grid().worldFromIndex(box.lo), grid().worldFromIndex(box.hi)};
    return clipToBox(ray.origin, ray.dir, world, t0, t1) && t0 < t1;
  }

  // Gradient shading of a scan sample (Levoy 1988): Phong with the outward
  // normal -grad D; where the gradient vanishes (homogeneous tissue) the
  // sample is lit as if facing the light.
  Vec3 shadeScan(const Ray& ray, const Vec3& p, const Vec3& color) const {
    const Material& m = scanMaterial();
    const Vec3 g = scan_->gradient(p, s_.normals);
    const double len = glm::length(g);
    Vec3 L = m.ambient * color * s_.ambientLight;
    for (const Light& light : in_.lights) {
      double dist;
      const Vec3 l = light.toLight(p, &dist);
      if (len < 1e-9) {
        L += light.radiance() * m.diffuse * color;
        continue;
      }
      Vec3 n = -g / len;
      if (glm::dot(n, ray.dir) > 0.0) n = -n;  // two-sided: either face of a shell
      const double ndl = glm::dot(n, l);
      if (ndl <= 0.0) continue;
      const Vec3 rl = 2.0 * ndl * n - l;
      const double spec =
          m.specular > 0.0
              ? m.specular * std::pow(std::max(0.0, glm::dot(rl, -ray.dir)), m.shininess)
              : 0.0;
      L += light.radiance() * (m.diffuse * ndl * color + Vec3(spec));
    }
    return L;
  }

  const Material& scanMaterial() const {
    static const Material plain;
    return scanMaterial_ >= 0 ? in_.materials[std::size_t(scanMaterial_)] : plain;
  }

  // A geometry surface: Phong with (soft) shadows from the geometry; a mirror
  // continues the compositing along the reflected ray (the scan in the mirror).
  Vec3 surface(const Ray& ray, const Vec3& p, const Vec3& n, int object, int depth,
               TraceCounters& c) const {
    const Material& m = in_.materials[std::size_t(geomIndex_[std::size_t(object)])];
    if (s_.shading == Shading::Flat) return m.color;
    Vec3 L = m.ambient * m.color * s_.ambientLight;
    for (const Light& light : in_.lights) {
      double dist;
      const Vec3 l = light.toLight(p, &dist);
      const double ndl = glm::dot(n, l);
      if (ndl <= 0.0) continue;
      const double T =
          s_.shadows ? tracer_->transmittance(Ray{p, l}, dist, s_.softShadows, c) : 1.0;
      if (T <= 0.0) continue;
      const Vec3 rl = 2.0 * ndl * n - l;
      const double spec =
          m.specular > 0.0
              ? m.specular * std::pow(std::max(0.0, glm::dot(rl, -ray.dir)), m.shininess)
              : 0.0;
      L += T * light.radiance() * (m.diffuse * ndl * m.color + Vec3(spec));
    }
    if (m.reflectivity > 0.0 && depth < s_.maxDepth) {
      ++c.reflectionRays;
      const Ray refl{p, glm::normalize(ray.dir - 2.0 * glm::dot(ray.dir, n) * n)};
      const Vec3 Lr = radiance(refl, true, depth + 1, nullptr, c);
      L = (1.0 - m.reflectivity) * L + m.reflectivity * Lr;
    }
    return L;
  }

  const RenderInputs& in_;
  const RenderSettings& s_;
  TransferFunction tf_;
  DvrSettings d_;
  double unit_ = 1.0, step_ = 0.5;
  static constexpr int kAlphaTable = 4096;
  std::vector<double> corrected_;
  int scanMaterial_ = -1;
  std::vector<int> geomIndex_;  // tracer object -> scene object
  Volume scanVolume_, geomVolume_;
  std::unique_ptr<VolumeSampler> scan_, geom_;
  std::unique_ptr<SkipGrid> scanSkip_;
  std::unique_ptr<DiscreteTracer> tracer_;
};

namespace {
const RenderInputs& checked(const RenderInputs& in) {
  if (!in.scene) throw Error("render: no scene");
  if (in.materials.size() != in.scene->objects.size())
    throw Error("render: one material per object needed");
  if (in.settings.tracer != TracerKind::Discrete)
    throw Error("render.tracer: the dvr mode renders the voxelized scene (tracer \"discrete\")");
  return in;
}

// The dvr keys are read here, after the scene: name the scene file as its parser does.
DvrSettings dvrSettingsOf(const RenderInputs& in) {
  try {
    return parseDvrSettings(in.settings.modeKeys);
  } catch (const Error& e) {
    if (!in.scene || in.scene->file.empty()) throw;
    throw Error(fmt::format("{}: {}", in.scene->file.string(), e.what()));
  }
}
}  // namespace

DvrRenderer::DvrRenderer(const RenderInputs& in)
    : impl_(std::make_unique<Impl>(checked(in), dvrSettingsOf(checked(in)))) {}

DvrRenderer::~DvrRenderer() = default;

RenderOutput renderDvr(const RenderInputs& in) { return DvrRenderer(in).render(); }

RenderOutput DvrRenderer::render() const {
  const Impl& r = *impl_;
  const RenderInputs& in = r.in_;
  const RenderSettings& s = in.settings;

  RenderOutput out = renderPixels(s.width, s.height, [&](int x, int y, TraceCounters& c) {
    Hit hit;
    PixelSample p;
    p.color = r.radiance(in.camera.pixelRay(x, y, s.width, s.height), false, 0, &hit, c);
    p.hit = hit.any;
    p.position = hit.position;
    p.normal = hit.normal;
    return p;
  });
  out.stats.primaryRays = std::uint64_t(s.width) * std::uint64_t(s.height);
  return out;
}

}  // namespace vs
