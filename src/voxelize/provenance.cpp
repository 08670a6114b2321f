#include "volsample/voxelize/provenance.h"

#include <fmt/format.h>

#include <cstdlib>
#include <sstream>

#include "volsample/core/error.h"

namespace vs {

std::string objectTypeKey(std::size_t o) { return fmt::format("volsample_object{}_type", o); }
std::string objectNameKey(std::size_t o) { return fmt::format("volsample_object{}_name", o); }
std::string objectThresholdKey(std::size_t o) {
  return fmt::format("volsample_object{}_threshold", o);
}

std::map<std::string, std::string> toMetadata(const Provenance& p) {
  std::map<std::string, std::string> md;
  const auto put = [&](std::string_view key, std::string value) {
    md[std::string(key)] = std::move(value);
  };
  if (p.model) put(kModelKey, std::string(modelName(*p.model)));
  if (p.kernel) put(kFilterKey, std::string(kernelName(*p.kernel)));
  if (p.radius) put(kFilterRadiusKey, fmt::format("{:g}", *p.radius));
  if (p.sigma) put(kFilterSigmaKey, fmt::format("{:g}", *p.sigma));
  if (p.objectCount) put(kObjectCountKey, fmt::format("{}", *p.objectCount));
  for (std::size_t o = 0; o < p.objects.size(); ++o) {
    const ObjectProvenance& info = p.objects[o];
    md[objectTypeKey(o)] = info.type;
    if (!info.name.empty()) md[objectNameKey(o)] = info.name;
    if (info.threshold) md[objectThresholdKey(o)] = fmt::format("{:.9g}", *info.threshold);
  }
  if (p.region) {
    const IndexBox& r = *p.region;
    put(kRegionKey,
        fmt::format("{} {} {} {} {} {}", r.lo[0], r.lo[1], r.lo[2], r.hi[0], r.hi[1], r.hi[2]));
  }
  return md;
}

Provenance fromMetadata(const std::map<std::string, std::string>& md) {
  const auto find = [&](std::string_view key) -> const std::string* {
    const auto it = md.find(std::string(key));
    return it == md.end() ? nullptr : &it->second;
  };
  Provenance p;
  if (const std::string* v = find(kModelKey)) p.model = parseModel(*v);
  if (const std::string* v = find(kFilterKey)) p.kernel = parseKernel(*v);
  try {
    if (const std::string* v = find(kFilterRadiusKey)) p.radius = std::stod(*v);
    if (const std::string* v = find(kFilterSigmaKey)) p.sigma = std::stod(*v);
  } catch (const std::exception&) {
    throw Error("unreadable volsample_filter_* key");
  }
  if (const std::string* v = find(kObjectCountKey)) {
    char* end = nullptr;
    const unsigned long long n = std::strtoull(v->c_str(), &end, 10);
    if (v->empty() || (*v)[0] < '0' || (*v)[0] > '9' || *end != '\0')
      throw Error(fmt::format("{}: not a count of objects: '{}'", kObjectCountKey, *v));
    p.objectCount = static_cast<std::size_t>(n);
  }
  for (std::size_t o = 0;; ++o) {
    const std::string *type = find(objectTypeKey(o)), *name = find(objectNameKey(o)),
                      *threshold = find(objectThresholdKey(o));
    if (!type && !name && !threshold) break;
    ObjectProvenance& info = p.objects.emplace_back();
    if (type) info.type = *type;
    if (name) info.name = *name;
    if (threshold) {
      char* end = nullptr;
      const double t = std::strtod(threshold->c_str(), &end);
      if (end == threshold->c_str() || *end != '\0' || !(t > 0.0 && t < 1.0))
        throw Error(
            fmt::format("{}: not a density in (0, 1): '{}'", objectThresholdKey(o), *threshold));
      info.threshold = t;
    }
  }
  if (const std::string* v = find(kRegionKey)) {
    std::istringstream in(*v);
    IndexBox r;
    in >> r.lo[0] >> r.lo[1] >> r.lo[2] >> r.hi[0] >> r.hi[1] >> r.hi[2];
    if (!in || !(in >> std::ws).eof())
      throw Error(fmt::format("{}: not six voxel indices: '{}'", kRegionKey, *v));
    p.region = r;
  }
  return p;
}

}  // namespace vs
