#include "volsample/render/render.h"

#include <fmt/format.h>
#include <oneapi/tbb/blocked_range2d.h>
#include <oneapi/tbb/combinable.h>
#include <oneapi/tbb/global_control.h>
#include <oneapi/tbb/parallel_for.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <thread>

#include "volsample/core/error.h"
#include "volsample/filters/eq1_tables.h"
#include "volsample/render/analytic_tracer.h"
#include "volsample/render/discrete_tracer.h"
#include "volsample/render/integrator.h"
#include "volsample/voxelize/provenance.h"
#include "volsample/voxelize/voxelizer.h"

namespace vs {

const RenderMode* findRenderMode(std::string_view name) {
  for (const RenderMode& m : renderModes())
    if (m.name == name) return &m;
  return nullptr;
}

RenderOutput render(const RenderInputs& inputs) {
  const RenderMode* mode = findRenderMode(inputs.settings.mode);
  if (!mode) throw Error(fmt::format("render.mode: unknown mode '{}'", inputs.settings.mode));
  checkRenderWork(inputs.settings);
  if (inputs.filter.kernel == Kernel::Cell)
    throw Error(
        "render: --filter cell (partial volumes) is for voxelize: the tracers place surfaces "
        "through a radial filter's profile; render with another filter (a cell volume can be "
        "shown with --volume)");
  const int threads = inputs.settings.threads > 0
                          ? inputs.settings.threads
                          : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                            static_cast<std::size_t>(threads));
  const auto t0 = std::chrono::steady_clock::now();
  RenderOutput out = mode->render(inputs);
  out.stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

namespace {

// Within a millionth of the extent: files round their origin and spacing.
bool sameGrid(const Grid& a, const Grid& b) {
  if (a.dims != b.dims) return false;
  for (int i = 0; i < 3; ++i) {
    const double tol = 1e-6 * std::max(1.0, std::abs(b.spacing[i]) * double(b.dims[i]));
    if (std::abs(a.origin[i] - b.origin[i]) > tol) return false;
    if (std::abs(a.spacing[i] - b.spacing[i]) > 1e-6 * b.spacing[i]) return false;
    if (glm::length(a.directions[i] - b.directions[i]) > 1e-6) return false;
  }
  return true;
}

std::string describeGrid(const Grid& g) {
  const Mat3& d = g.directions;
  const std::string directions =
      g.axisAligned() ? ""
                      : fmt::format(
                            ", directions ({:g}, {:g}, {:g}) ({:g}, {:g}, {:g}) ({:g}, "
                            "{:g}, {:g})",
                            d[0].x, d[0].y, d[0].z, d[1].x, d[1].y, d[1].z, d[2].x, d[2].y, d[2].z);
  return fmt::format("dims {}x{}x{}, origin ({:g}, {:g}, {:g}), spacing ({:g}, {:g}, {:g}){}",
                     g.dims[0], g.dims[1], g.dims[2], g.origin.x, g.origin.y, g.origin.z,
                     g.spacing.x, g.spacing.y, g.spacing.z, directions);
}

}  // namespace

void useVolume(RenderInputs& in, const Volume& volume, const std::string& volumeName,
               const std::string& sceneName, std::optional<double> threshold) {
  const Scene& scene = *in.scene;
  if (!sameGrid(volume.grid(), scene.grid))
    throw Error(fmt::format("{}: its grid differs from the grid of {} ({} against {})", volumeName,
                            sceneName, describeGrid(volume.grid()), describeGrid(scene.grid)));
  // The model and filter it was made with, from its provenance.
  try {
    const Provenance p = fromMetadata(volume.metadata());
    if (p.model) in.model = *p.model;
    if (p.kernel) in.filter.kernel = *p.kernel;
    if (p.radius) in.filter.radius = *p.radius;
    if (p.sigma) in.filter.sigma = *p.sigma;
    in.thresholds = objectThresholds(scene, in.model, in.filter, &volume, threshold);
  } catch (const Error& e) {
    throw Error(fmt::format("{}: {}", volumeName, e.what()));
  }
}

RenderInputs prepareRender(const Scene& scene, const std::string& sceneName,
                           const RenderOverrides& o, const std::function<const Volume&()>& given,
                           const std::string& volumeName, Volume& storage) {
  // The scene's blocks (errors name the scene and the key path), then the overrides.
  RenderInputs in = renderInputsFromScene(scene, sceneName);
  RenderSettings& s = in.settings;
  if (o.width) s.width = *o.width;
  if (o.height) s.height = *o.height;
  if (o.tracer) s.tracer = *o.tracer == "analytic" ? TracerKind::Analytic : TracerKind::Discrete;
  if (o.antialias) s.antialias = parseAntialias(*o.antialias);
  if (o.shading) s.shading = *o.shading == "flat" ? Shading::Flat : Shading::Phong;
  if (o.normals) s.normals = parseGradientMethod(*o.normals);
  if (o.hits) s.cubicHits = *o.hits == "tricubic";
  if (o.reconstruction) s.reconstruction = parseReconstruction(*o.reconstruction);
  if (o.step) s.step = *o.step;
  if (o.threshold) s.threshold = *o.threshold;
  if (o.bisectionLevels) s.bisectionLevels = *o.bisectionLevels;
  if (o.maxDepth) s.maxDepth = *o.maxDepth;
  if (o.spp) s.spp = *o.spp;
  if (o.threads) s.threads = *o.threads;
  if (o.shadows) s.shadows = *o.shadows;
  if (o.softShadows) s.softShadows = *o.softShadows;
  if (o.skipEmpty) s.skipEmpty = *o.skipEmpty;
  checkRenderWork(s);
  checkAllocation(std::uint64_t(s.width) * std::uint64_t(s.height) * 9 * sizeof(float),
                  "the image and its AOVs");

  // The volume: the one given (on the scene's grid), or voxelized now.
  in.model = scene.model;
  in.filter = scene.filter;
  const RenderMode* mode = findRenderMode(s.mode);
  const bool needVolume = mode && mode->needsVolume && s.tracer == TracerKind::Discrete;
  if (needVolume && given) {
    const Volume& volume = given();
    useVolume(in, volume, volumeName, sceneName, s.threshold);
    in.volume = &volume;
  } else if (needVolume) {
    VoxelizeOptions opt;
    opt.model = in.model;
    opt.dtype = scene.dtype;
    opt.filter = in.filter;
    opt.threads = s.threads;
    try {
      storage = voxelize(scene.grid, scene.objects, opt).volume;
    } catch (const Error& e) {
      throw Error(fmt::format("{}: {}", sceneName, e.what()));
    }
    in.thresholds = objectThresholds(scene, in.model, in.filter, &storage, s.threshold);
    in.volume = &storage;
  } else {
    in.thresholds = std::vector<double>(scene.objects.size(), s.threshold.value_or(0.5));
  }
  return in;
}

std::vector<double> objectThresholds(const Scene& scene, Model model, const FilterSpec& filter,
                                     const Volume* volume, std::optional<double> override) {
  const std::size_t n = scene.objects.size();
  if (override) return std::vector<double>(n, *override);
  std::vector<double> out(n, 0.5);
  if (volume) {
    const Provenance p = fromMetadata(volume->metadata());
    if (p.objectCount && *p.objectCount != n)
      throw Error(fmt::format("the volume has {} objects ({}) but the scene {}", *p.objectCount,
                              kObjectCountKey, n));
    bool all = p.objects.size() >= n;
    for (std::size_t i = 0; i < n && all; ++i) {
      all = p.objects[i].threshold.has_value();
      if (all) out[i] = *p.objects[i].threshold;
    }
    if (all) return out;
  }
  // The model's own surface densities (0.5 except for the paper model).
  if (model == Model::Paper) {
    const auto tables = Eq1Tables::forFilter(Filter(filter));
    for (std::size_t i = 0; i < n; ++i)
      out[i] =
          ObjectDensity(scene.objects[i], model, tables, scene.grid.voxelUnit()).surfaceDensity();
  }
  return out;
}

std::vector<std::uint8_t> toSrgb8(const std::vector<float>& linear) {
  std::vector<std::uint8_t> out(linear.size());
  for (std::size_t i = 0; i < linear.size(); ++i) {
    const double c = std::clamp(double(linear[i]), 0.0, 1.0);
    const double s = c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
    out[i] = static_cast<std::uint8_t>(std::lround(255.0 * s));
  }
  return out;
}

RenderInputs renderInputsFromScene(const Scene& scene, const std::string& sourceName) {
  RenderInputs in;
  in.scene = &scene;
  try {
    in.settings = parseRenderSettings(scene.render);
    in.camera = Camera::fromJson(scene.camera);
    in.lights = parseLights(scene.lights);
    for (std::size_t i = 0; i < scene.objects.size(); ++i)
      in.materials.push_back(
          parseMaterial(scene.info(i).material, fmt::format("objects[{}].material", i)));
  } catch (const Error& e) {
    throw Error(fmt::format("{}: {}", sourceName, e.what()));
  }
  return in;
}

RenderOutput renderPixels(int width, int height,
                          const std::function<PixelSample(int, int, TraceCounters&)>& pixel) {
  RenderOutput out;
  out.width = width, out.height = height;
  const std::size_t n = std::size_t(width) * std::size_t(height) * 3;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  out.color.assign(n, 0.0f);
  out.position.assign(n, nan);
  out.normal.assign(n, nan);
  tbb::combinable<TraceCounters> counters;
  tbb::parallel_for(tbb::blocked_range2d<int>(0, height, 16, 0, width, 16),
                    [&](const tbb::blocked_range2d<int>& r) {
                      TraceCounters& c = counters.local();
                      for (int y = r.rows().begin(); y < r.rows().end(); ++y)
                        for (int x = r.cols().begin(); x < r.cols().end(); ++x) {
                          const PixelSample p = pixel(x, y, c);
                          const std::size_t i = (std::size_t(y) * std::size_t(width) + x) * 3;
                          for (int a = 0; a < 3; ++a) {
                            out.color[i + a] = static_cast<float>(std::clamp(p.color[a], 0.0, 1.0));
                            if (p.hit) {
                              out.position[i + a] = static_cast<float>(p.position[a]);
                              out.normal[i + a] = static_cast<float>(p.normal[a]);
                            }
                          }
                        }
                    });
  counters.combine_each([&](const TraceCounters& c) {
    out.stats.samples += c.samples;
    out.stats.shadowRays += c.shadowRays;
    out.stats.reflectionRays += c.reflectionRays;
  });
  return out;
}

const DensityTable* distanceProfile(const RenderInputs& in, const Volume& volume,
                                    const Eq1Tables& tables) {
  // Only the volume's own provenance proves D = H(s): a scan or an imported
  // file without it is traced by a density reconstruction.
  if (in.model != Model::Distance) return nullptr;
  const auto md = volume.metadata().find(std::string(kModelKey));
  if (md == volume.metadata().end() || md->second != modelName(Model::Distance)) return nullptr;
  if (in.scene)
    for (const Object& o : in.scene->objects)
      if (containsSampledData(o)) return nullptr;  // a scan's densities are no profile
  return &tables.halfSpace();
}

RenderOutput renderSurface(const RenderInputs& in) {
  const RenderSettings& s = in.settings;
  if (!in.scene) throw Error("render: no scene");
  if (in.materials.size() != in.scene->objects.size())
    throw Error("render: one material per object needed");
  std::vector<const Shape*> shapes;
  for (const Object& o : in.scene->objects) shapes.push_back(o.shape.get());

  // The tracer: the discrete one over the volume (Fig. 4), or the analytic one.
  std::unique_ptr<VolumeSampler> sampler;
  std::unique_ptr<Tracer> tracer;
  const DiscreteTracer* discrete = nullptr;
  std::unique_ptr<ProfileInverse> inverse;
  std::shared_ptr<Eq1Tables> tables;
  if (s.tracer == TracerKind::Discrete) {
    if (!in.volume) throw Error("render: the discrete tracer needs a volume");
    sampler = std::make_unique<VolumeSampler>(*in.volume);
    tables = Eq1Tables::forFilter(Filter(in.filter));
    DiscreteTracerOptions options = DiscreteTracerOptions::from(s);
    options.profile = distanceProfile(in, *in.volume, *tables);
    auto d = std::make_unique<DiscreteTracer>(*sampler, shapes, in.thresholds, options);
    discrete = d.get();
    tracer = std::move(d);
    inverse = std::make_unique<ProfileInverse>(tables->halfSpace());
  } else {
    // Sampled data has no exact surface to intersect: its shape is only its support box.
    for (std::size_t i = 0; i < in.scene->objects.size(); ++i)
      if (containsSampledData(in.scene->objects[i]))
        throw Error(fmt::format(
            "render: objects[{}]{}: the analytic tracer cannot trace sampled data (a volume "
            "object); use the discrete tracer",
            i, in.scene->objects[i].name.empty() ? "" : " ('" + in.scene->objects[i].name + "')"));
    tracer = std::make_unique<AnalyticTracer>(shapes, in.scene->grid.voxelUnit());
  }
  const Integrator integrator(in, *tracer, discrete, inverse.get());

  RenderOutput out = renderPixels(
      s.width, s.height, [&](int x, int y, TraceCounters& c) { return integrator.pixel(x, y, c); });
  out.stats.primaryRays = std::uint64_t(s.width) * std::uint64_t(s.height) *
                          std::uint64_t(s.tracer == TracerKind::Analytic ? s.spp : 1);
  return out;
}

}  // namespace vs
