#include "py_args.h"

#include <fmt/format.h>
#include <pybind11/numpy.h>

#include <cmath>
#include <cstdint>
#include <limits>

#include "volsample/core/error.h"
#include "volsample/scene/mesh_scene.h"

namespace vs_python {

using namespace pybind11::literals;

namespace {

py::object numpy() { return py::module_::import("numpy"); }

std::string typeName(const py::handle& value) {
  return py::str(py::type::handle_of(value).attr("__name__")).cast<std::string>();
}

std::string shapeText(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t d = 0; d < a.ndim(); ++d) s += (d ? ", " : "") + std::to_string(a.shape(d));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

std::string dtypeText(const py::array& a) { return py::str(a.dtype()).cast<std::string>(); }

// np.asarray(value), with numpy's own errors (ragged lists, ...) as vs::Error.
py::array asArray(const py::object& value, const std::string& what) {
  try {
    return numpy().attr("asarray")(value).cast<py::array>();
  } catch (const py::error_already_set& e) {
    throw vs::Error(
        fmt::format("{}: not an array: {}", what, py::str(e.value()).cast<std::string>()));
  }
}

// A scene dict as the JSON value json.dumps(scene, allow_nan=False) would
// give after parsing (and with the same messages), built directly: no text
// and no second parse. Numbers keep their JSON kinds (a non-negative int is
// unsigned, as the parser makes it); numpy scalars and arrays are their
// .tolist() (numeric arrays read straight from their buffer); paths are
// strings. Nesting is limited as the text parser limits it.
class SceneJson {
 public:
  nlohmann::json convert(const py::handle& o, int depth = 0) {
    if (depth > vs::kMaxSceneJsonDepth)
      throw vs::Error(fmt::format("scene: invalid JSON: nested more than {} levels deep",
                                  vs::kMaxSceneJsonDepth));
    if (o.is_none()) return nullptr;
    if (PyBool_Check(o.ptr())) return o.ptr() == Py_True;
    if (PyLong_Check(o.ptr())) return integer(o);
    if (PyFloat_Check(o.ptr())) return real(PyFloat_AS_DOUBLE(o.ptr()));
    if (PyUnicode_Check(o.ptr())) return text(o);
    if (PyDict_Check(o.ptr())) {
      nlohmann::json j = nlohmann::json::object();
      for (const auto& [k, v] : py::reinterpret_borrow<py::dict>(o)) {
        j[key(k)] = convert(v, depth + 1);
      }
      return j;
    }
    if (PyList_Check(o.ptr()) || PyTuple_Check(o.ptr())) {
      nlohmann::json j = nlohmann::json::array();
      const py::sequence seq = py::reinterpret_borrow<py::sequence>(o);
      j.get_ref<nlohmann::json::array_t&>().reserve(seq.size());
      for (const py::handle v : seq) j.push_back(convert(v, depth + 1));
      return j;
    }
    if (py::isinstance<py::array>(o)) {
      const py::array a = py::reinterpret_borrow<py::array>(o);
      const char kind = a.dtype().kind();
      const bool native = a.dtype().attr("isnative").cast<bool>();
      if (native && a.ndim() + depth <= vs::kMaxSceneJsonDepth) {
        if (kind == 'f' && a.itemsize() <= 8)
          return fromArray<double>(a, [this](double v) { return real(v); });
        if (kind == 'i') return fromArray<std::int64_t>(a, signedNumber);
        if (kind == 'u') return fromArray<std::uint64_t>(a, unsignedNumber);
        if (kind == 'b') return fromArray<bool>(a, [](bool v) { return nlohmann::json(v); });
      }
    }
    // json.dumps's fallback (default=): numpy scalars and other arrays, then paths.
    if (py::hasattr(o, "tolist")) return convert(call(o, "tolist"), depth);
    if (py::isinstance(o, py::module_::import("os").attr("PathLike"))) {
      const py::object path = py::module_::import("os").attr("fspath")(o);
      if (py::isinstance<py::str>(path)) return text(path);
    }
    throw vs::Error(fmt::format("scene: {} is not JSON serializable", typeName(o)));
  }

 private:
  static nlohmann::json signedNumber(std::int64_t v) {
    return v >= 0 ? nlohmann::json(std::uint64_t(v)) : nlohmann::json(v);
  }
  static nlohmann::json unsignedNumber(std::uint64_t v) { return nlohmann::json(v); }
  static nlohmann::json real(double v) {
    if (!std::isfinite(v)) throw vs::Error("scene: a number is NaN or infinite (not valid JSON)");
    return v;
  }
  static nlohmann::json integer(const py::handle& o) {
    int overflow = 0;
    const long long v = PyLong_AsLongLongAndOverflow(o.ptr(), &overflow);
    if (overflow == 0) return signedNumber(v);
    if (overflow > 0) {
      const unsigned long long u = PyLong_AsUnsignedLongLong(o.ptr());
      if (!PyErr_Occurred()) return nlohmann::json(std::uint64_t(u));
      PyErr_Clear();
    }
    // Past 64 bits the JSON parser reads a float, if it fits a double at all.
    const double d = PyLong_AsDouble(o.ptr());
    if (d == -1.0 && PyErr_Occurred()) {
      PyErr_Clear();
      throw vs::Error(fmt::format("scene: invalid JSON: number overflow parsing '{}'",
                                  py::str(o).cast<std::string>()));
    }
    return d;
  }
  static std::string text(const py::handle& o) {
    Py_ssize_t size = 0;
    const char* s = PyUnicode_AsUTF8AndSize(o.ptr(), &size);
    if (!s) throw py::error_already_set();
    return std::string(s, std::size_t(size));
  }
  // json.dumps's keys: strings, and ints, floats, booleans and None as their JSON text.
  std::string key(const py::handle& k) {
    if (PyUnicode_Check(k.ptr())) return text(k);
    if (k.is_none()) return "null";
    if (PyBool_Check(k.ptr())) return k.ptr() == Py_True ? "true" : "false";
    if (PyLong_Check(k.ptr())) return py::str(k).cast<std::string>();
    if (PyFloat_Check(k.ptr())) return real(PyFloat_AS_DOUBLE(k.ptr())).dump();
    throw vs::Error(
        fmt::format("scene: keys must be str, int, float, bool or None, not {}", typeName(k)));
  }
  static py::object call(const py::handle& o, const char* method) {
    try {
      return o.attr(method)();
    } catch (const py::error_already_set& e) {
      throw vs::Error(fmt::format("scene: {}", py::str(e.value()).cast<std::string>()));
    }
  }
  // A numeric array's nested lists, as .tolist() gives them, from its buffer.
  template <class T, class F>
  static nlohmann::json fromArray(const py::array& a, F&& number) {
    const auto c = py::array_t<T, py::array::c_style | py::array::forcecast>::ensure(a);
    if (!c) throw py::error_already_set();
    const T* data = c.data();
    const py::ssize_t n = c.ndim();
    std::vector<py::ssize_t> shape(c.shape(), c.shape() + n);
    std::size_t at = 0;
    const auto build = [&](auto&& self, py::ssize_t dim) -> nlohmann::json {
      if (dim == n) return number(data[at++]);
      nlohmann::json j = nlohmann::json::array();
      j.get_ref<nlohmann::json::array_t&>().reserve(std::size_t(shape[dim]));
      for (py::ssize_t i = 0; i < shape[dim]; ++i) j.push_back(self(self, dim + 1));
      return j;
    };
    return build(build, 0);
  }
};

}  // namespace

vs::Scene SceneSource::load() const {
  if (json) return vs::parseSceneJson(*json, name, baseDir);
  return text ? vs::parseScene(*text, name, baseDir) : vs::loadScene(path);
}

bool isPathLike(const py::object& value) {
  return py::isinstance<py::str>(value) || py::isinstance<py::bytes>(value) ||
         py::isinstance(value, py::module_::import("os").attr("PathLike"));
}

std::filesystem::path pathArg(const py::object& path, const char* what) {
  if (!isPathLike(path))
    throw vs::Error(
        fmt::format("{} must be a path (str or os.PathLike), got {}", what, typeName(path)));
  return std::filesystem::path(
      py::module_::import("os").attr("fsdecode")(path).cast<std::string>());
}

SceneSource sceneSource(const py::object& scene) {
  SceneSource src;
  src.name = "scene";
  if (py::isinstance<py::dict>(scene)) {
    try {
      src.json = std::make_shared<const nlohmann::json>(SceneJson().convert(scene));
    } catch (py::error_already_set& e) {
      throw vs::Error(fmt::format("scene: {}", py::str(e.value()).cast<std::string>()));
    }
    src.baseDir = std::filesystem::current_path();
    return src;
  }
  if (py::isinstance<py::str>(scene)) {
    const std::string s = scene.cast<std::string>();
    const auto first = s.find_first_not_of(" \t\r\n");
    if (first != std::string::npos && s[first] == '{') {
      src.text = s;
      src.baseDir = std::filesystem::current_path();
      return src;
    }
  }
  if (!isPathLike(scene))
    throw vs::Error(fmt::format(
        "scene must be a dict, a path to a scene file or JSON text (got {})", typeName(scene)));
  src.path = pathArg(scene, "scene");
  src.name = src.path.string();
  if (vs::isMeshPath(src.path))
    throw vs::Error(fmt::format(
        "{}: not a scene file (.json); for a mesh use voxelize_mesh(path, res=N)", src.name));
  return src;
}

std::optional<std::string> optString(const py::object& value, const char* what) {
  if (value.is_none()) return std::nullopt;
  if (!py::isinstance<py::str>(value))
    throw vs::Error(fmt::format("{} must be a string (got {})", what, typeName(value)));
  return value.cast<std::string>();
}

vs::MeshSolid solidArg(const py::object& solid) {
  if (solid.is_none()) return vs::MeshSolid::Auto;
  if (py::isinstance<py::bool_>(solid))
    return solid.cast<bool>() ? vs::MeshSolid::Solid : vs::MeshSolid::Shell;
  const auto s = optString(solid, "solid");
  if (s == "auto") return vs::MeshSolid::Auto;
  if (s == "true" || s == "solid") return vs::MeshSolid::Solid;
  if (s == "false" || s == "shell") return vs::MeshSolid::Shell;
  throw vs::Error(fmt::format("solid must be True, False or \"auto\" (got {})",
                              py::repr(solid).cast<std::string>()));
}

vs::SceneOverrides overridesArg(const py::object& model, const py::object& dtype,
                                const py::object& filter, const py::object& radius,
                                const py::object& sigma, const py::object& threads) {
  // Checked in this order, so the first bad keyword is the one named.
  vs::SceneOverrides o;
  if (auto s = optString(model, "model")) o.model = vs::parseModel(*s);
  if (auto s = optString(dtype, "dtype")) o.dtype = vs::parseDType(*s);
  if (auto s = optString(filter, "filter")) o.kernel = vs::parseKernel(*s);
  o.radius = optNumber(radius, "radius");
  o.sigma = optNumber(sigma, "sigma");
  o.threads = threadsArg(threads);
  return o;
}

std::optional<double> optNumber(const py::object& value, const char* what) {
  if (value.is_none()) return std::nullopt;
  if (py::isinstance<py::bool_>(value) || py::isinstance<py::str>(value) ||
      py::isinstance<py::bytes>(value) || !py::hasattr(value, "__float__"))
    throw vs::Error(fmt::format("{} must be a number (got {})", what, typeName(value)));
  try {
    return py::float_(value).cast<double>();
  } catch (const py::error_already_set&) {
    throw vs::Error(fmt::format("{} must be a number (got {})", what, typeName(value)));
  }
}

std::optional<int> optInt(const py::object& value, const char* what) {
  if (value.is_none()) return std::nullopt;
  if (py::isinstance<py::bool_>(value) || !py::hasattr(value, "__index__"))
    throw vs::Error(fmt::format("{} must be an integer (got {})", what, typeName(value)));
  const py::int_ i(py::reinterpret_steal<py::object>(PyNumber_Index(value.ptr())));
  const long long v = PyLong_AsLongLong(i.ptr());
  if (PyErr_Occurred() || v < std::numeric_limits<int>::min() ||
      v > std::numeric_limits<int>::max()) {
    PyErr_Clear();
    throw vs::Error(
        fmt::format("{} is out of range (got {})", what, py::str(value).cast<std::string>()));
  }
  return static_cast<int>(v);
}

int threadsArg(const py::object& value) {
  const int t = optInt(value, "threads").value_or(0);
  if (t < 0) throw vs::Error(fmt::format("threads must be >= 0 (got {})", t));
  return t;
}

std::optional<vs::IndexBox> regionArg(const py::object& region) {
  if (region.is_none()) return std::nullopt;
  const char* expected = "region must be ((i0, j0, k0), (i1, j1, k1)) of integers";
  py::array a;
  try {
    a = numpy().attr("asarray")(region).cast<py::array>();
  } catch (const py::error_already_set&) {
    throw vs::Error(expected);
  }
  const char kind = a.dtype().kind();
  if ((kind != 'i' && kind != 'u') || a.size() != 6 ||
      !((a.ndim() == 2 && a.shape(0) == 2) || a.ndim() == 1))
    throw vs::Error(fmt::format("{} (got {})", expected, py::repr(region).cast<std::string>()));
  const py::array_t<std::int64_t> v =
      numpy().attr("ascontiguousarray")(a, "dtype"_a = "int64").cast<py::array>();
  const std::int64_t* p = v.data();
  vs::IndexBox box;
  for (int i = 0; i < 3; ++i) {
    box.lo[i] = p[i];
    box.hi[i] = p[3 + i];
  }
  return box;
}

RawMesh meshArrays(const py::object& mesh) {
  py::object vertices, faces;
  if (py::hasattr(mesh, "points") && py::hasattr(mesh, "cells_dict")) {  // meshio.Mesh
    vertices = mesh.attr("points");
    const py::dict cells = mesh.attr("cells_dict");
    if (!cells.contains("triangle")) throw vs::Error("mesh: the meshio.Mesh has no triangle cells");
    faces = cells["triangle"];
  } else if (py::hasattr(mesh, "vertices") && py::hasattr(mesh, "faces")) {
    vertices = mesh.attr("vertices");
    faces = mesh.attr("faces");
  } else if ((py::isinstance<py::tuple>(mesh) || py::isinstance<py::list>(mesh)) &&
             py::len(mesh) == 2) {
    vertices = mesh[py::int_(0)];
    faces = mesh[py::int_(1)];
  } else {
    throw vs::Error(fmt::format(
        "mesh must be a file path or a (vertices, faces) pair of arrays (got {})", typeName(mesh)));
  }

  RawMesh raw;
  const py::array v = asArray(vertices, "mesh: vertices");
  const char vk = v.dtype().kind();
  if ((vk != 'f' && vk != 'i' && vk != 'u') || v.ndim() != 2 || v.shape(1) != 3)
    throw vs::Error(
        fmt::format("mesh: vertices must be an (n, 3) array of numbers (got shape {}, dtype {})",
                    shapeText(v), dtypeText(v)));
  const py::array_t<double> vd =
      numpy().attr("ascontiguousarray")(v, "dtype"_a = "float64").cast<py::array>();
  const double* vp = vd.data();
  const auto n = static_cast<std::size_t>(v.shape(0));
  raw.vertices.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    raw.vertices[i] = vs::Vec3(vp[3 * i], vp[3 * i + 1], vp[3 * i + 2]);

  const py::array f = asArray(faces, "mesh: faces");
  const char fk = f.dtype().kind();
  if ((fk != 'i' && fk != 'u') || f.ndim() != 2 || f.shape(1) != 3)
    throw vs::Error(fmt::format(
        "mesh: faces must be an (m, 3) array of integer vertex indices (got shape {}, dtype {})",
        shapeText(f), dtypeText(f)));
  const py::array_t<std::int64_t> fd =
      numpy().attr("ascontiguousarray")(f, "dtype"_a = "int64").cast<py::array>();
  const std::int64_t* fp = fd.data();
  const auto m = static_cast<std::size_t>(f.shape(0));
  raw.triangles.resize(m);
  for (std::size_t t = 0; t < m; ++t)
    for (int c = 0; c < 3; ++c) {
      const std::int64_t idx = fp[3 * t + c];
      if (idx < 0 || static_cast<std::uint64_t>(idx) >= n)
        throw vs::Error(
            fmt::format("mesh: face {} has vertex index {} (the mesh has {} vertices)", t, idx, n));
      raw.triangles[t][c] = static_cast<std::uint32_t>(idx);
    }
  return raw;
}

void warn(const std::vector<std::string>& lines) {
  for (const std::string& line : lines)
    if (PyErr_WarnEx(PyExc_UserWarning, line.c_str(), 2) != 0) throw py::error_already_set();
}

}  // namespace vs_python
