#include "volsample/render/integrator.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace vs {

namespace {

constexpr int kMaxLayers = 4;  // partial-coverage continuations per ray

double radicalInverse2(std::uint32_t i) {
  i = (i << 16) | (i >> 16);
  i = ((i & 0x55555555u) << 1) | ((i & 0xAAAAAAAAu) >> 1);
  i = ((i & 0x33333333u) << 2) | ((i & 0xCCCCCCCCu) >> 2);
  i = ((i & 0x0F0F0F0Fu) << 4) | ((i & 0xF0F0F0F0u) >> 4);
  i = ((i & 0x00FF00FFu) << 8) | ((i & 0xFF00FF00u) >> 8);
  return double(i) * (1.0 / 4294967296.0);
}

}  // namespace

Integrator::Integrator(const RenderInputs& inputs, const Tracer& tracer,
                       const DiscreteTracer* discrete, const ProfileInverse* inverse)
    : in_(inputs), s_(inputs.settings), tracer_(tracer), discrete_(discrete), inverse_(inverse) {
  if (inputs.scene) unit_ = inputs.scene->grid.voxelUnit();
}

Integrator::Pixel Integrator::pixel(int x, int y, TraceCounters& c) const {
  const int W = s_.width, H = s_.height;
  const Camera& cam = in_.camera;
  auto footprint = [&](const Ray& r) {
    Footprint fp;
    if (cam.type() == Camera::Type::Orthographic)
      fp.w0 = cam.pixelWidthAt(r, 0.0, W, H);
    else
      fp.dw = cam.pixelWidthAt(r, 1.0, W, H);
    return fp;
  };
  Pixel px;
  const int spp = tracer_.fuzzy() ? 1 : s_.spp;
  if (spp == 1) {
    const Ray r = cam.pixelRay(x, y, W, H);
    px.color = radiance(r, 0.0, false, 0, 0, footprint(r), true, &px, c);
    return px;
  }
  // The reference: Hammersley points over the pixel (box filter), AOV from the centre ray.
  Vec3 sum(0.0);
  for (int i = 0; i < spp; ++i) {
    const double u = (i + 0.5) / spp, v = radicalInverse2(std::uint32_t(i));
    const Ray r = cam.generate(x + u, y + v, W, H);
    sum += radiance(r, 0.0, false, 0, 0, footprint(r), false, nullptr, c);
  }
  px.color = sum / double(spp);
  const Ray r = cam.pixelRay(x, y, W, H);
  const TraceResult h =
      tracer_.trace(r, 0.0, std::numeric_limits<double>::infinity(), false, false, c);
  if (h.hit) {
    px.hit = true;
    px.position = h.position;
    px.normal = tracer_.normal(h.position, h.object);
  }
  return px;
}

double Integrator::screenEdge(const Vec3& g, bool primary, double* nx, double* ny) const {
  // The edge's normal in the image: the gradient's screen components (primary
  // rays); a secondary ray has no screen frame, so its pixel is a 1D box.
  if (!primary) {
    *nx = 1.0, *ny = 0.0;
    return 1.0;
  }
  *nx = glm::dot(g, in_.camera.right());
  *ny = glm::dot(g, in_.camera.trueUp());
  const double len = std::hypot(*nx, *ny), full = glm::length(g);
  return full > 0.0 ? len / full : 0.0;
}

double Integrator::bandDistance(int object, double density) const {
  const double tau = discrete_->threshold(object);
  return inverse_->distance(std::clamp(density * 0.5 / tau, 0.0, 1.0)) * unit_;
}

double Integrator::nearAlpha(const Ray& ray, const TraceResult& r, double sd, const Footprint& fp,
                             bool primary, Vec3* normal) const {
  if (s_.antialias == Antialias::Closeness || !inverse_ || !discrete_) return r.nearRatio;
  // Coverage: the near miss's distance sd to the surface from the inverted profile.
  const Vec3 p = ray.at(r.nearT);
  double nx, ny;
  const Vec3 g = discrete_->fieldGradient(p, s_.normals);
  // The tracer's normal there: the caller needs it too, and a uint8
  // gradient is a plane fit.
  *normal = DiscreteTracer::outwardNormal(g);
  // Only an edge seen side-on has its gradient across the ray; beside a
  // sharp edge whose near face looks at the camera, the distance to the
  // edge itself; otherwise keep the paper's ratio.
  if (screenEdge(g, primary, &nx, &ny) >= 0.5) return squareCoverage(sd / fp.at(r.nearT), nx, ny);
  double edgeDistance;
  if (creaseSilhouette(ray, p, primary, &edgeDistance, &nx, &ny))
    return squareCoverage(edgeDistance / fp.at(r.nearT), nx, ny);
  return r.nearRatio;
}

bool Integrator::creaseSilhouette(const Ray& ray, const Vec3& p, bool primary, double* distance,
                                  double* nx, double* ny) const {
  Vec3 q, e;
  if (!discrete_ || !discrete_->creaseEdge(p, &q, &e)) return false;
  // The ray and the edge: the distance between the two lines is the pixel's
  // distance from the edge's image, along their common normal.
  const Vec3 across = glm::cross(ray.dir, e);
  const double len = glm::length(across);
  if (!(len > 1e-6) || screenEdge(across, primary, nx, ny) < 0.5) return false;
  *distance = std::abs(glm::dot(q - ray.origin, across)) / len;
  return true;
}

Vec3 Integrator::radiance(const Ray& ray, double tmin, bool fromSurface, int depth, int layer,
                          const Footprint& fp, bool primary, Pixel* aov, TraceCounters& c) const {
  const bool fuzzy = tracer_.fuzzy() && s_.antialias != Antialias::Off;
  const TraceResult r =
      tracer_.trace(ray, tmin, std::numeric_limits<double>::infinity(), fromSurface, fuzzy, c);
  Vec3 solid = s_.background;
  if (r.hit) {
    Vec3 n = tracer_.normal(r.position, r.object);
    if (glm::length(n) == 0.0) n = -ray.dir;
    // No flip towards the ray: the density gradient points out of the solid on
    // every side (plates too), and at a silhouette n . dir ~ 0 either way.
    if (aov) aov->hit = true, aov->position = r.position, aov->normal = n;
    solid = shade(r.position, n, r.object, ray, r.t, depth, fp, c);
    if (fuzzy && s_.antialias == Antialias::Coverage && discrete_ && inverse_ &&
        layer < kMaxLayers) {
      // The share of the pixel the hit object covers, from the ray's deepest
      // density inside its fuzzy band (coverage.h).
      double peak, tExit;
      discrete_->interiorPeak(ray, r.t, &peak, &tExit, c);
      double nx, ny;
      // The edge's direction on screen: the hit's normal, when it lies
      // across the ray. Where it faces the camera (the near face of a sharp
      // edge, as the cone's base at its rim) the chord's depth says little
      // about the pixel: the crease model's edge there does, the ray's
      // distance from it being the pixel's distance from the silhouette.
      bool edge = false;
      double sd = 0.0;
      if (peak < 0.999 && std::isfinite(tExit)) {
        edge = screenEdge(n, primary, &nx, &ny) >= 0.5;
        if (edge) sd = bandDistance(r.object, peak);
        double edgeDistance;
        if (!edge && creaseSilhouette(ray, r.position, primary, &edgeDistance, &nx, &ny))
          edge = true, sd = -edgeDistance;  // the ray is inside
      }
      if (edge) {
        const double cov = squareCoverage(sd / fp.at(r.t), nx, ny);
        if (cov < 1.0) {
          const Vec3 behind =
              radiance(ray, tExit, false, depth, layer + 1, fp, primary, nullptr, c);
          solid = cov * solid + (1.0 - cov) * behind;
        }
      }
    }
  }
  if (fuzzy && r.nearObject >= 0 && r.nearRatio > 0.0) {
    // The near miss's distance to the threshold surface (inverted profile).
    const double sd = inverse_ && discrete_ ? bandDistance(r.nearObject, r.nearDensity) : 0.0;
    Vec3 n(std::numeric_limits<double>::quiet_NaN());
    const double a = std::clamp(nearAlpha(ray, r, sd, fp, primary, &n), 0.0, 1.0);
    if (a > 0.0) {
      Vec3 p = ray.at(r.nearT);
      if (std::isnan(n.x)) n = tracer_.normal(p, r.nearObject);
      if (glm::length(n) == 0.0) n = -ray.dir;
      // Shade the surface the ray passed by, not the empty point beside it
      // (whose shadow ray would start inside the fuzzy band): step back onto
      // the threshold surface along the normal by the inverted profile.
      if (sd > 0.0) {
        p -= sd * n;
        // The gradient is reliable on the surface, not out where D is tiny.
        const Vec3 ns = tracer_.normal(p, r.nearObject);
        if (glm::length(ns) > 0.0) n = ns;
        // Past a sharp edge the field's gradient points away from the edge,
        // the normal of no face: the pixel's covered share shows the face of
        // the edge that looks at the ray.
        Vec3 q, e, faces[2];
        if (discrete_ && discrete_->creaseEdge(p, &q, &e, faces))
          n = glm::dot(faces[0], ray.dir) <= glm::dot(faces[1], ray.dir) ? faces[0] : faces[1];
      }
      const Vec3 nearColor = shade(p, n, r.nearObject, ray, r.nearT, depth, fp, c);
      return a * nearColor + (1.0 - a) * solid;
    }
  }
  return solid;
}

Vec3 Integrator::shade(const Vec3& p, const Vec3& n, int object, const Ray& ray, double t,
                       int depth, const Footprint& fp, TraceCounters& c) const {
  const Material& m = in_.materials[std::size_t(object)];
  if (s_.shading == Shading::Flat) return m.color;
  Vec3 L = m.ambient * m.color * s_.ambientLight;
  const Vec3 v = -ray.dir;
  for (const Light& light : in_.lights) {
    double dist;
    const Vec3 l = light.toLight(p, &dist);
    const double ndl = glm::dot(n, l);
    if (ndl <= 0.0) continue;
    const double T = s_.shadows ? tracer_.transmittance(Ray{p, l}, dist, s_.softShadows, c) : 1.0;
    if (T <= 0.0) continue;
    const Vec3 rl = 2.0 * ndl * n - l;  // l mirrored about n
    const double spec =
        m.specular > 0.0 ? m.specular * std::pow(std::max(0.0, glm::dot(rl, v)), m.shininess) : 0.0;
    L += T * light.radiance() * (m.diffuse * ndl * m.color + Vec3(spec));
  }
  if (m.reflectivity > 0.0 && depth < s_.maxDepth) {
    ++c.reflectionRays;
    const Ray refl{p, glm::normalize(ray.dir - 2.0 * glm::dot(ray.dir, n) * n)};
    // A mirror keeps the footprint's growth; it restarts at this depth.
    const Footprint rfp{fp.at(t), fp.dw};
    const Vec3 Lr = radiance(refl, 0.0, true, depth + 1, 0, rfp, false, nullptr, c);
    L = (1.0 - m.reflectivity) * L + m.reflectivity * Lr;
  }
  return L;
}

}  // namespace vs
