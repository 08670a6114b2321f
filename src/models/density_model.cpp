// ObjectDensity: the evaluation tree of one object under one model. CSG nodes
// combine their children's densities (csg_combine.h) where the model says so;
// sampled leaves answer from their data; shape leaves ask their model
// (model_kernel.h), through its inlined loops where the shape has a kernel
// (shapes/inlined.h).
#include "volsample/models/density_model.h"

#include <fmt/format.h>

#include <algorithm>
#include <memory>
#include <vector>

#include "csg_combine.h"
#include "model_kernel.h"
#include "volsample/core/error.h"

namespace vs {

namespace {
const Object& firstLeaf(const Object& o) {
  return o.isCsg() && !o.children().empty() ? firstLeaf(o.children().front()) : o;
}
}  // namespace

struct ObjectDensity::Node {
  const DensityField* sampled = nullptr;  // a "volume" leaf: densities come from the data
  bool isCsg = false;
  bool product = false;  // product matte algebra instead of min/max
  CsgOp op = CsgOp::Union;
  std::vector<std::unique_ptr<Node>> children;
  Leaf leaf;  // a shape leaf's model, shape and tables
  // Leaves whose shape and model have inlined loops for runAt() and the rest.
  const InlinedLeaf* inlined = nullptr;
  // Spheres and capsules (round shapes): their rows' reach (rowReach, rowSpans).
  bool round = false;
  RowSpans spans;

  const std::vector<DensityTable>& entityTables() const {
    static const std::vector<DensityTable> none;
    return leaf.set ? leaf.set->entityTables : none;
  }

  void row(const Vec3& p0, const Vec3& step, int n, float* out) const {
    if (isCsg) {
      float tmp[kMaxRow];
      children[0]->row(p0, step, n, out);
      for (std::size_t c = 1; c < children.size(); ++c) {
        children[c]->row(p0, step, n, tmp);
        combineDensities(op, product, out, tmp, n);
      }
      return;
    }
    if (sampled) return sampled->row(p0, step, n, out);  // sampled already, under any model
    leaf.model->row(leaf, p0, step, n, out);
  }
};

namespace {
std::unique_ptr<ObjectDensity::Node> buildNode(const Object& o, const ModelKernel& model,
                                               const std::shared_ptr<Eq1Tables>& tables, double u,
                                               double tau) {
  auto node = std::make_unique<ObjectDensity::Node>();
  Leaf& leaf = node->leaf;
  leaf.model = &model;
  leaf.shape = o.shape.get();
  leaf.tables = tables;
  leaf.u = u;
  leaf.Rw = tables->filter().radius() * u;
  // The exact model integrates Eq. 1 over the CSG node's combined set, and
  // point sampling is a set membership test, so it too uses the combined set
  // (closed, like Shape::contains); the others combine the children's
  // densities. A tree with sampled data has no set to integrate or test: it
  // always combines densities, its primitives each under the model
  // (docs/SAMPLED.md).
  node->isCsg = o.isCsg() && (model.combinesDensities() || containsSampledData(o));
  node->op = o.op();
  node->product = o.productMatte();
  node->sampled = o.sampled();
  if (node->isCsg) {
    for (std::size_t c = 0; c < o.children().size(); ++c) {
      // A subtracted child enters as 1 - D, so its surface must sit at 1 - tau.
      const bool subtracted = o.op() == CsgOp::Difference && c > 0;
      node->children.push_back(
          buildNode(o.children()[c], model, tables, u, subtracted ? 1 - tau : tau));
    }
    if (node->children.empty()) throw Error("csg node has no children");
    return node;
  }
  if (node->sampled || !leaf.shape) return node;
  model.prepare(leaf, tau);
  // The support's reach, padded: the densities at its ends are 0.
  const double support = model.supportRadius(leaf.Rw);
  node->spans.pad = 1e-7 * (1.0 + support);
  visitInlined(*leaf.shape, [&](const auto& s) {
    if constexpr (isRound<std::decay_t<decltype(s)>>) {
      node->round = true;
      node->spans.solid = s.roundSolid();
    }
  });
  node->spans.support = node->spans.solid.radius + support + node->spans.pad;
  node->inlined = model.inlined(leaf);
  // Deep inside an inlined round leaf every density is exactly 1 (the fill of
  // ObjectDensity::rowSpans).
  if (node->round && node->inlined) {
    const double depth = model.fillDepth(leaf);
    if (depth >= 0.0) node->spans.fill = node->spans.solid.radius - depth - node->spans.pad;
  }
  return node;
}
}  // namespace

ObjectDensity::ObjectDensity(const Object& object, Model model, std::shared_ptr<Eq1Tables> tables,
                             double voxelUnit)
    : object_(object), model_(model), tables_(tables), unit_(voxelUnit) {
  if (!object.shape) throw Error("object has no shape");
  const ModelKernel& kernel = modelKernel(model);
  // A plate of thickness 0 has no volume: Eq. 1 and point sampling give 0
  // everywhere. Only the distance model gives it meaning (its density peaks at
  // exactly 0.5 on the plate: the surface is the plate itself).
  if (!kernel.allowsFlatPlates()) {
    for (const EntityClass& c : object.shape->entityClasses())
      if ((c.kind == EntityKind::PlateFace) && c.param <= 0.0)
        throw Error(fmt::format(
            "thickness 0 has no volume under the {} model; give a positive thickness or use "
            "--model distance",
            modelName(model)));
  }
  const double Rw = tables->filter().radius() * voxelUnit;
  support_ = kernel.supportRadius(Rw);
  surface_ = kernel.surfaceDensity(firstLeaf(object), *tables, voxelUnit);
  root_ = buildNode(object, kernel, tables, voxelUnit, surface_);
}

ObjectDensity::~ObjectDensity() = default;

void ObjectDensity::row(const Vec3& p0, const Vec3& step, int n, float* out) const {
  for (int start = 0; start < n; start += kMaxRow) {
    const int len = std::min(kMaxRow, n - start);
    root_->row(p0 + step * double(start), step, len, out + start);
  }
}

void ObjectDensity::runAt(const double* x, double y, double z, double dx, int segment, int n,
                          float* out) const {
  const Node& r = *root_;
  if (r.inlined) return r.inlined->run(r.leaf, x, y, z, n, out);
  // One virtual row() per segment, placed exactly as the caller's x[] says.
  const Vec3 step(dx, 0.0, 0.0);
  for (int s = 0; s < n; s += segment)
    r.row(Vec3(x[s], y, z), step, std::min(segment, n - s), out + s);
}

void ObjectDensity::pointsAt(const double* x, const double* y, const double* z, int n,
                             float* out) const {
  const Node& r = *root_;
  if (r.inlined && r.inlined->points) return r.inlined->points(r.leaf, x, y, z, n, out);
  for (int i = 0; i < n; ++i) out[i] = static_cast<float>(at(Vec3(x[i], y[i], z[i])));
}

void ObjectDensity::distancesAt(const double* x, double y, double z, int n, double* out) const {
  const Node& r = *root_;
  if (r.inlined) return r.inlined->distances(r.leaf, x, y, z, n, out);
  const Shape& s = *object_.shape;
  for (int i = 0; i < n; ++i) out[i] = s.signedDistance(Vec3(x[i], y, z));
}

const std::vector<DensityTable>& ObjectDensity::entityTables() const {
  return root_->entityTables();
}

bool ObjectDensity::rowReach(double y, double z, double& x0, double& x1) const {
  const Node& r = *root_;
  if (!r.round) return false;
  if (!RowSpans::Plane(r.spans, z).support(y, x0, x1)) x0 = 1.0, x1 = 0.0;
  return true;
}

const RowSpans* ObjectDensity::rowSpans() const {
  const Node& r = *root_;
  return r.round && r.inlined ? &r.spans : nullptr;
}

double ObjectDensity::at(const Vec3& p) const {
  float v = 0.0f;
  root_->row(p, Vec3(0.0), 1, &v);
  return v;
}

}  // namespace vs
