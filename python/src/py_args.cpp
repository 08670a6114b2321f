#include "py_args.h"

#include <fmt/format.h>
#include <pybind11/numpy.h>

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

// json.dumps's fallback for what JSON does not know: numpy scalars and arrays
// (their .tolist()) and paths; anything else stays a TypeError.
py::object jsonDefault(const py::object& o) {
  if (py::hasattr(o, "tolist")) return o.attr("tolist")();
  if (py::isinstance(o, py::module_::import("os").attr("PathLike")))
    return py::module_::import("os").attr("fspath")(o);
  throw py::type_error(fmt::format("{} is not JSON serializable", typeName(o)));
}

}  // namespace

vs::Scene SceneSource::load() const {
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
      src.text = py::module_::import("json")
                     .attr("dumps")(scene, "allow_nan"_a = false,
                                    "default"_a = py::cpp_function(&jsonDefault))
                     .cast<std::string>();
    } catch (py::error_already_set& e) {
      if (e.matches(PyExc_ValueError))
        throw vs::Error("scene: a number is NaN or infinite (not valid JSON)");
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
