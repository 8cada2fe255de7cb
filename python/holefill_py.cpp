// The holefill Python module (pybind11): meshes as numpy (V, 3) float32 /
// (F, 3) uint32 arrays, volumes as a Volume object that converts to and
// from numpy arrays, and the pipeline's steps. holefill's errors become
// Python exceptions with the same messages: InputError (a ValueError),
// IoError (an OSError), NumericError (an ArithmeticError), ResourceError
// (a MemoryError). Long work releases the GIL.
//
// Threads: each Volume holds a reader/writer lock. Reading it (counts,
// to_numpy, copy, write, extract) shares the lock; changing it (apply,
// fill) holds it alone, so one volume may be used from several Python
// threads at once and each call sees the volume between whole calls. The
// GIL is always released before the lock is taken and taken again only
// after the lock is released: a thread holding the lock never waits for
// the GIL, so the two cannot deadlock.
//
// Memory: max_memory (bytes; None = half this machine's memory, as the
// command line's --max-memory; 0 = no limit) bounds every call that can
// allocate a lot. Work whose estimate exceeds it is refused before it
// starts with ResourceError, whose message gives the estimate.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <array>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <shared_mutex>
#include <string>
#include <string_view>
#include <utility>

#include "bricks/bricks.h"
#include "extract/extract.h"
#include "fill/fill.h"
#include "io/io.h"
#include "merge/merge.h"
#include "mesh/mesh.h"
#include "ops/ops.h"
#include "pipeline/pipeline.h"
#include "scan/scan.h"
#include "volume/volume.h"

namespace py = pybind11;
using namespace holefill;

namespace {

// A volume and its lock (see the top of the file).
struct SharedVolume {
  explicit SharedVolume(volume::Volume v) : volume(std::move(v)) {}
  volume::Volume volume;
  std::shared_mutex mutex;
};
using VolumePtr = std::unique_ptr<SharedVolume>;

VolumePtr shared(volume::Volume&& v) { return std::make_unique<SharedVolume>(std::move(v)); }

// f(volume) with the GIL released and the lock shared (reading) or held
// alone (writing). The lock is released before the GIL is taken again (the
// members are destroyed in reverse order), so f must not touch Python.
template <typename F>
auto reading(SharedVolume& v, F&& f) {
  py::gil_scoped_release release;
  std::shared_lock lock(v.mutex);
  return f(std::as_const(v.volume));
}
template <typename F>
auto writing(SharedVolume& v, F&& f) {
  py::gil_scoped_release release;
  std::unique_lock lock(v.mutex);
  return f(v.volume);
}

// max_memory as given (None = the command line's default).
std::uint64_t memory_limit(std::optional<std::uint64_t> max_memory) {
  return max_memory ? *max_memory : default_memory_limit_bytes();
}

// `message` (a library error) with the names of option fields replaced by
// the Python arguments that set them ("max_memory_bytes" -> "max_memory"),
// where a field stands as a word of its own (not inside a path).
std::string with_argument_names(std::string message) {
  static const std::pair<std::string_view, std::string_view> kFields[] = {
      {"max_memory_bytes", "max_memory"},
      {"voxel_size_m", "voxel_size"},
      {"filler", "fill"},
  };
  return rename_fields(std::move(message), kFields);
}

// Moves `values` to the heap and returns a numpy array over them, owned by
// the array (no copy).
template <typename T, typename Value>
py::array_t<T> owning_array(std::vector<Value>&& values, std::vector<py::ssize_t> shape) {
  auto* held = new std::vector<Value>(std::move(values));
  py::capsule owner(held, [](void* p) { delete static_cast<std::vector<Value>*>(p); });
  return py::array_t<T>(shape, reinterpret_cast<T*>(held->data()), owner);
}

// A mesh as (V, 3) float32 positions and (F, 3) uint32 triangles, without a copy.
py::tuple mesh_to_numpy(Mesh&& mesh) {
  static_assert(sizeof(Vec3f) == 3 * sizeof(float) && sizeof(std::array<std::uint32_t, 3>) == 12);
  const auto v = static_cast<py::ssize_t>(mesh.positions.size()), f = static_cast<py::ssize_t>(mesh.triangles.size());
  return py::make_tuple(owning_array<float>(std::move(mesh.positions), {v, 3}),
                        owning_array<std::uint32_t>(std::move(mesh.triangles), {f, 3}));
}

Mesh mesh_from_numpy(const py::array_t<float, py::array::c_style | py::array::forcecast>& vertices,
                     const py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>& faces) {
  if (vertices.ndim() != 2 || vertices.shape(1) != 3) throw InputError("vertices: expected an array of shape (V, 3)");
  if (faces.ndim() != 2 || faces.shape(1) != 3) throw InputError("faces: expected an array of shape (F, 3)");
  Mesh mesh;
  const auto nv = static_cast<std::size_t>(vertices.shape(0));
  mesh.positions.resize(nv);
  const float* p = vertices.data();
  for (std::size_t i = 0; i < nv; ++i) mesh.positions[i] = {p[3 * i], p[3 * i + 1], p[3 * i + 2]};
  const std::int64_t* t = faces.data();
  mesh.triangles.resize(static_cast<std::size_t>(faces.shape(0)));
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      const std::int64_t index = t[3 * i + k];
      if (index < 0 || static_cast<std::size_t>(index) >= nv)
        throw InputError("faces[" + std::to_string(i) + "][" + std::to_string(k) + "]: vertex " +
                         std::to_string(index) + " is not in [0, " + std::to_string(nv) + ")");
      mesh.triangles[i][k] = static_cast<std::uint32_t>(index);
    }
  return mesh;
}

// The topology report with the command line's keys (mesh::report_fields).
py::dict report_dict(const mesh::TopologyReport& r) {
  py::dict d;
  for (const mesh::ReportField& f : mesh::report_fields(r))
    d[py::str(std::string(f.key))] = std::visit(
        [](const auto& v) -> py::object {
          if constexpr (std::is_same_v<std::decay_t<decltype(v)>, std::monostate>) {
            return py::none();
          } else {
            return py::cast(v);
          }
        },
        f.value);
  return d;
}

// The rules of the command line's --box: min <= max on every axis, and the
// box meets the volume; InputError naming `box` otherwise.
std::optional<Box> box_of(const std::optional<std::array<int, 6>>& box, Dims dims) {
  if (!box) return std::nullopt;
  const auto& b = *box;
  const Box out{b[0], b[1], b[2], b[3], b[4], b[5]};
  std::string text = "(";
  for (int i = 0; i < 6; ++i) text += std::to_string(b[i]) + (i < 5 ? ", " : ")");
  if (b[0] > b[1] || b[2] > b[3] || b[4] > b[5])
    throw InputError("box: " + text + " is not a box (x0, x1, y0, y1, z0, z1) with x0 <= x1, y0 <= y1 and z0 <= z1");
  if (intersect(out, Box::of(dims)).is_empty())
    throw InputError("box: " + text + " does not meet the volume (dims " + std::to_string(dims.x) + "x" +
                     std::to_string(dims.y) + "x" + std::to_string(dims.z) + ")");
  return out;
}

// apply()'s docstring, from the operator table.
const std::string& apply_doc() {
  static const std::string doc = [] {
    std::string text =
        "Applies an operator in place, optionally in a box (x0, x1, y0, y1, z0, z1, inclusive, x0 <= x1 etc., "
        "meeting the volume); returns the voxels changed. sweeps: the number of sweeps, or for a diffusion its "
        "reach in voxels. A diffusion is refused (ResourceError) when its box held dense exceeds max_memory (bytes; "
        "None = half this machine's memory; 0 = no limit). The operators:\n";
    for (const ops::OperatorInfo& row : ops::kOperatorTable)
      text += "  " + std::string(row.name) + " (" + (row.kind == ops::OperatorKind::kDiffusion ? "reach" : "sweeps") +
              " 1 to " + std::to_string(row.max_count) + "): " + std::string(row.help) + "\n";
    return text;
  }();
  return doc;
}

ops::Operator operator_of(const std::string& name) {
  if (const ops::OperatorInfo* row = ops::find_operator(name)) return row->op;
  throw InputError("op: '" + name + "': unknown operator (" + ops::operator_names() + ")");
}

py::dict volume_to_numpy(SharedVolume& v, std::optional<std::uint64_t> max_memory) {
  const std::uint64_t limit = memory_limit(max_memory);
  Dims d;
  volume::DenseArrays dense = reading(v, [&](const volume::Volume& vol) {
    d = vol.dims();
    // states 1 byte a voxel, distance and weight 4, normals 12.
    const std::uint64_t voxels =
        static_cast<std::uint64_t>(d.x) * static_cast<std::uint64_t>(d.y) * static_cast<std::uint64_t>(d.z);
    check_memory(21 * voxels, limit, "to_numpy",
                 std::to_string(d.x) + " x " + std::to_string(d.y) + " x " + std::to_string(d.z) +
                     " voxels as dense arrays, 21 bytes a voxel");
    return volume::to_dense(vol);
  });
  const std::vector<py::ssize_t> shape = {d.z, d.y, d.x};
  py::dict out;
  out["states"] = owning_array<std::uint8_t>(std::move(dense.states), shape);
  out["distance"] = owning_array<float>(std::move(dense.distance_voxels), shape);
  out["weight"] = owning_array<float>(std::move(dense.weight), shape);
  out["normals"] = owning_array<float>(std::move(dense.normals), {d.z, d.y, d.x, 3});
  return out;
}

using FloatArray = py::array_t<float, py::array::c_style | py::array::forcecast>;

VolumePtr volume_from_numpy(const py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast>& states,
                            const std::optional<FloatArray>& distance, const std::optional<FloatArray>& weight,
                            const std::optional<FloatArray>& normals, double voxel_size, std::array<double, 3> origin) {
  if (states.ndim() != 3) throw InputError("states: expected an array of shape (Z, Y, X)");
  const Dims d{static_cast<int>(states.shape(2)), static_cast<int>(states.shape(1)), static_cast<int>(states.shape(0))};
  auto check = [&](const std::optional<FloatArray>& a, const char* name, int components) {
    if (!a) return;
    const bool ok = a->ndim() == (components == 1 ? 3 : 4) && a->shape(0) == d.z && a->shape(1) == d.y &&
                    a->shape(2) == d.x && (components == 1 || a->shape(3) == components);
    if (!ok)
      throw InputError(std::string(name) + ": expected the shape of states" + (components == 1 ? "" : " + (3,)"));
  };
  check(distance, "distance", 1);
  check(weight, "weight", 1);
  check(normals, "normals", 3);
  volume::Volume vol(d, voxel_size, origin, volume::Element::unseen());
  std::vector<volume::Element> line(static_cast<std::size_t>(d.x));
  const std::uint8_t* s = states.data();
  for (int z = 0; z < d.z; ++z)
    for (int y = 0; y < d.y; ++y) {
      for (int x = 0; x < d.x; ++x) {
        const std::size_t i = x + static_cast<std::size_t>(d.x) * (y + static_cast<std::size_t>(d.y) * z);
        switch (s[i]) {
          case 0: line[x] = volume::Element::empty(); break;
          case 1: line[x] = volume::Element::unseen(); break;
          case 2: {
            const Vec3f n = normals
                                ? Vec3f{normals->data()[3 * i], normals->data()[3 * i + 1], normals->data()[3 * i + 2]}
                                : Vec3f{};
            line[x] =
                volume::Element::seen(distance ? distance->data()[i] : 0.0f, weight ? weight->data()[i] : 0.0f, n);
            break;
          }
          default:
            throw InputError("states[" + std::to_string(z) + ", " + std::to_string(y) + ", " + std::to_string(x) +
                             "]: " + std::to_string(s[i]) + " is not 0 (EMPTY), 1 (UNSEEN) or 2 (SEEN)");
        }
      }
      vol.write_line(y, z, line);
    }
  return shared(std::move(vol));
}

// reconstruct's options from the Python arguments (the same for
// reconstruct and reconstruct_in_bricks).
pipeline::ReconstructOptions reconstruct_options(double voxel_size, const std::string& fill, const std::string& recipe,
                                                 bool smooth_caps, bool remove_handles, bool align,
                                                 bool explain_handles, int threads,
                                                 std::optional<std::uint64_t> max_memory) {
  pipeline::ReconstructOptions opts;
  opts.align = align;
  opts.handles.explain_kept = explain_handles;
  opts.voxel_size_m = voxel_size;
  opts.filler = pipeline::parse_filler(fill);
  opts.recipe = recipe;
  opts.smooth_caps = smooth_caps;
  opts.remove_handles = remove_handles;
  opts.threads = threads;
  opts.max_memory_bytes = memory_limit(max_memory);
  return opts;
}

// reconstruct's result as a dict: vertices, faces, report, seconds, and
// what the handle stage found and removed.
py::dict reconstruct_dict(pipeline::ReconstructResult&& r) {
  py::dict out;
  out["report"] = report_dict(r.report);
  out["seconds"] = r.timings.total_s;
  if (r.handles) {
    // What the handle stage found and removed (docs/pipeline.md, "Handles").
    py::dict h;
    h["genus_before"] = r.handles->before.genus;
    h["pieces_before"] = r.handles->before.components;
    h["genus_after"] = r.handles->after.genus;
    h["removed_by_fill"] = r.handles->removed_by_fill;
    h["removed_by_cut"] = r.handles->removed_by_cut;
    h["flipped_voxels"] = r.handles->flipped_voxels;
    py::list kept;  // the handles left, each with why (handles::KeptReason)
    for (const handles::KeptHandle& k : r.handles->kept) {
      const Vec3f p = k.handle.position_m;
      py::dict d;
      d["position"] = py::make_tuple(p.x, p.y, p.z);
      d["reason"] = std::string(handles::name(k.reason));
      d["loop"] = k.handle.cheaper().loop_m;
      kept.append(d);
    }
    h["kept"] = kept;
    h["kept_unlocated"] = r.handles->kept_unlocated;
    h["specks_removed"] = r.handles->specks_removed;
    h["cavities_filled"] = r.handles->cavities_filled;
    out["handles"] = h;
  }
  auto [vertices, faces] = mesh_to_numpy(std::move(r.mesh)).cast<std::pair<py::object, py::object>>();
  out["vertices"] = vertices;
  out["faces"] = faces;
  return out;
}

}  // namespace

PYBIND11_MODULE(holefill, m) {
  m.doc() = "holefill: range scans to clean, watertight meshes (VRIP-style volumes, hole filling, topology repair)";
  // pybind11 looks numpy's C API up once, in a function-local static whose
  // first call imports numpy, and the import gives up the GIL while it reads
  // files: a second thread reaching that static then holds the GIL while it
  // waits for the first, which waits for the GIL. Looked up here, at import,
  // by one thread, it never is again.
  static_cast<void>(py::detail::npy_api::get());
  static py::exception<InputError> input_error(m, "InputError", PyExc_ValueError);
  static py::exception<IoError> io_error(m, "IoError", PyExc_OSError);
  static py::exception<NumericError> numeric_error(m, "NumericError", PyExc_ArithmeticError);
  static py::exception<ResourceError> resource_error(m, "ResourceError", PyExc_MemoryError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      input_error(with_argument_names(e.what()).c_str());
    } catch (const IoError& e) {
      io_error(with_argument_names(e.what()).c_str());
    } catch (const NumericError& e) {
      numeric_error(with_argument_names(e.what()).c_str());
    } catch (const ResourceError& e) {
      resource_error(with_argument_names(e.what()).c_str());
    }
  });

  // ---- meshes
  m.def(
      "read_mesh", [](const std::filesystem::path& path) { return mesh_to_numpy(io::read_mesh(path)); },
      py::arg("path"), "Reads a mesh file: (vertices (V, 3) float32, faces (F, 3) uint32).");
  m.def(
      "write_mesh",
      [](const std::filesystem::path& path, const FloatArray& vertices,
         const py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>& faces) {
        const Mesh mesh = mesh_from_numpy(vertices, faces);
        py::gil_scoped_release release;
        io::write_mesh(mesh, path);
      },
      py::arg("path"), py::arg("vertices"), py::arg("faces"), "Writes a mesh (by extension), atomically.");
  m.def(
      "stats",
      [](const FloatArray& vertices,
         const py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>& faces) {
        const Mesh mesh = mesh_from_numpy(vertices, faces);
        mesh::TopologyReport report;
        {
          py::gil_scoped_release release;
          report = mesh::topology_report(mesh);
        }
        return report_dict(report);
      },
      py::arg("vertices"), py::arg("faces"),
      "The topology report: components, boundary loops, manifold, closed, genus.");

  // ---- volumes
  py::class_<SharedVolume, VolumePtr>(m, "Volume",
                                      "A three-state volume (EMPTY 0, UNSEEN 1, SEEN 2), run-length encoded. Safe to "
                                      "use from several threads: readers share its lock, apply and fill hold it alone.")
      .def_property_readonly("dims",
                             [](SharedVolume& v) {
                               const Dims d = reading(v, [](const volume::Volume& vol) { return vol.dims(); });
                               return py::make_tuple(d.x, d.y, d.z);
                             })
      .def_property_readonly(
          "voxel_size",
          [](SharedVolume& v) { return reading(v, [](const volume::Volume& vol) { return vol.voxel_size_m(); }); },
          "metres")
      .def_property_readonly(
          "origin",
          [](SharedVolume& v) { return reading(v, [](const volume::Volume& vol) { return vol.origin_m(); }); },
          "world position of voxel (0, 0, 0), metres")
      .def("counts",
           [](SharedVolume& v) {
             const volume::VolumeStats s =
                 reading(v, [](const volume::Volume& vol) { return volume::volume_stats(vol); });
             py::dict d;
             d["empty"] = s.empty;
             d["unseen"] = s.unseen;
             d["seen"] = s.seen;
             d["runs"] = s.runs;
             return d;
           })
      .def("to_numpy", &volume_to_numpy, py::arg("max_memory") = py::none(),
           "Dense arrays indexed [z, y, x]: states uint8, distance float32 (voxel units, positive outside), "
           "weight float32, normals float32 [..., 3]; 21 bytes a voxel, refused (ResourceError) beyond max_memory "
           "(bytes; None = half this machine's memory, 0 = no limit).")
      .def("copy",
           [](SharedVolume& v) {
             return shared(reading(v, [](const volume::Volume& vol) { return volume::Volume(vol); }));
           })
      .def(
          "write",
          [](SharedVolume& v, const std::filesystem::path& path) {
            reading(v, [&](const volume::Volume& vol) { volume::write_volume(vol, path); });
          },
          py::arg("path"), "Writes the volume (.hfv), atomically.");
  m.def(
      "read_volume",
      [](const std::filesystem::path& path) {
        volume::Volume vol = [&] {
          py::gil_scoped_release release;
          return volume::read_volume(path);
        }();
        return shared(std::move(vol));
      },
      py::arg("path"), "Reads a volume (.hfv).");
  m.def("volume_from_numpy", &volume_from_numpy, py::arg("states"), py::arg("distance") = py::none(),
        py::arg("weight") = py::none(), py::arg("normals") = py::none(), py::arg("voxel_size") = 0.001,
        py::arg("origin") = std::array<double, 3>{0, 0, 0},
        "A volume from dense arrays indexed [z, y, x] (the layout of Volume.to_numpy).");

  // ---- the pipeline's steps
  m.def(
      "merge",
      [](const std::filesystem::path& conf, double voxel_size, std::optional<std::uint64_t> max_memory) {
        const std::uint64_t limit = memory_limit(max_memory);
        volume::Volume vol = [&] {
          py::gil_scoped_release release;
          pipeline::ReconstructOptions defaults;
          defaults.voxel_size_m = voxel_size;
          merge::MergeOptions opts = pipeline::merge_options_for(defaults);
          opts.max_memory_bytes = limit;
          return merge::merge_scans(scan::load_scans(conf), opts);
        }();
        return shared(std::move(vol));
      },
      py::arg("conf"), py::arg("voxel_size") = 0.0005, py::arg("max_memory") = py::none(),
      "Merges the scans of a .conf into a volume, with reconstruct's defaults (2 mm ramp, conservative carving, 1 mm "
      "deep-back rule). Refused (ResourceError) when its estimate exceeds max_memory (bytes; None = half this "
      "machine's memory, as the command line; 0 = no limit).");
  m.def(
      "apply",
      [](SharedVolume& v, const std::string& op, int sweeps, const std::optional<std::array<int, 6>>& box,
         std::optional<std::uint64_t> max_memory) {
        const ops::Step step{operator_of(op), sweeps};
        const ops::OperatorInfo& info = ops::operator_info(step.op);
        const bool diffusion = info.kind == ops::OperatorKind::kDiffusion;
        if (sweeps < 1 || sweeps > info.max_count)  // named as the argument, before the library's own check
          throw InputError("sweeps: " + std::to_string(sweeps) + " not in [1, " + std::to_string(info.max_count) + "]" +
                           (diffusion ? " (for " + op + ", the reach in voxels)" : ""));
        const std::uint64_t limit = memory_limit(max_memory);
        return writing(v, [&](volume::Volume& vol) {
          const std::optional<Box> in = box_of(box, vol.dims());
          if (diffusion) {
            // Diffusion holds its box dense, about 10 bytes a voxel (ops.h).
            const Box b = in ? intersect(*in, Box::of(vol.dims())) : Box::of(vol.dims());
            const auto voxels = static_cast<std::uint64_t>(b.x1 - b.x0 + 1) *
                                static_cast<std::uint64_t>(b.y1 - b.y0 + 1) *
                                static_cast<std::uint64_t>(b.z1 - b.z0 + 1);
            check_memory(10 * voxels, limit, op, "a box of " + std::to_string(voxels) + " voxels held dense");
          }
          return ops::apply_step(vol, step, {.box = in}).voxels_changed;
        });
      },
      py::arg("volume"), py::arg("op"), py::arg("sweeps") = 1, py::arg("box") = py::none(),
      py::arg("max_memory") = py::none(), apply_doc().c_str());
  m.def(
      "fill",
      [](SharedVolume& v, std::optional<std::uint64_t> max_memory) {
        const std::uint64_t limit = memory_limit(max_memory);
        return writing(v, [&](volume::Volume& vol) {
          const Dims d = vol.dims();
          check_memory(
              pipeline::estimate_memory_bytes(vol), limit, "fill",
              "a " + std::to_string(d.x) + " x " + std::to_string(d.y) + " x " + std::to_string(d.z) + " grid to fill");
          return fill::fill_mincut(vol).outside;
        });
      },
      py::arg("volume"), py::arg("max_memory") = py::none(),
      "Fills by the minimum cut, in place; returns the UNSEEN voxels labelled outside. Refused (ResourceError) when "
      "its estimate exceeds max_memory (bytes; None = half this machine's memory; 0 = no limit).");
  m.def(
      "extract",
      [](SharedVolume& v, const std::string& fill, std::optional<std::uint64_t> max_memory) {
        const extract::Fill how = extract::parse_fill(fill, "fill");
        const std::uint64_t limit = memory_limit(max_memory);
        Mesh mesh = reading(v, [&](const volume::Volume& vol) {
          const extract::ExtractEstimate e = extract::estimate_extract_memory(vol, {.fill = how});
          check_memory(e.bytes, limit, "extract",
                       "a mesh of about " + std::to_string(e.crossed_edges) + " vertices and " +
                           std::to_string(e.faces) + " faces");
          return extract::extract_mesh(vol, {.fill = how});
        });
        return mesh_to_numpy(std::move(mesh));
      },
      py::arg("volume"), py::arg("fill") = "vrip", py::arg("max_memory") = py::none(),
      "Marching cubes: (vertices, faces) in world metres. Refused (ResourceError) when its estimate (the grid "
      "edges the surface crosses) exceeds max_memory (bytes; None = half this machine's memory; 0 = no limit).");
  m.def(
      "reconstruct",
      [](const std::filesystem::path& conf, double voxel_size, const std::string& fill, const std::string& recipe,
         bool smooth_caps, bool remove_handles, bool align, bool explain_handles, int threads,
         std::optional<std::uint64_t> max_memory) {
        const pipeline::ReconstructOptions opts = reconstruct_options(
            voxel_size, fill, recipe, smooth_caps, remove_handles, align, explain_handles, threads, max_memory);
        pipeline::ReconstructResult r;
        {
          py::gil_scoped_release release;
          r = pipeline::reconstruct(conf, opts);
        }
        return reconstruct_dict(std::move(r));
      },
      py::arg("conf"), py::arg("voxel_size") = 0.0005, py::arg("fill") = "cut",
      py::arg("recipe") = std::string(pipeline::kDefaultRecipe), py::arg("smooth_caps") = true,
      py::arg("remove_handles") = true, py::arg("align") = true, py::arg("explain_handles") = false,
      py::arg("threads") = 0, py::arg("max_memory") = py::none(),
      "The whole pipeline on a .conf of scans (their poses refined first unless align is false): a dict with "
      "vertices, faces, report, seconds, and handles (what the handle stage found and removed, and with "
      "explain_handles the handles it kept, with why: positions and loops in metres) unless remove_handles is false. "
      "Refused (ResourceError) when its "
      "estimate exceeds max_memory (bytes; None = half this machine's memory, as the command line; 0 = no limit).");

  // ---- a campaign in bricks (bricks.h; holefill_distributed runs them on Dask)
  m.def(
      "reconstruct_in_bricks",
      [](const std::filesystem::path& conf, const py::object& run, int bricks, const std::filesystem::path& work_dir,
         int threads_per_brick, double voxel_size, const std::string& fill, const std::string& recipe, bool smooth_caps,
         bool remove_handles, bool align, bool explain_handles, int threads, std::optional<std::uint64_t> max_memory) {
        const pipeline::ReconstructOptions opts = reconstruct_options(
            voxel_size, fill, recipe, smooth_caps, remove_handles, align, explain_handles, threads, max_memory);
        // Runs the Python callable with the GIL; its exceptions pass through.
        auto run_in_python = [&run](const std::filesystem::path& plan, std::span<const std::filesystem::path> outputs) {
          py::gil_scoped_acquire acquire;
          py::list files;
          for (const auto& f : outputs) files.append(f.string());
          run(plan.string(), files);
        };
        const bricks::BrickOptions how{
            .count = bricks, .threads_per_brick = threads_per_brick, .work_dir = work_dir, .run = run_in_python};
        pipeline::ReconstructResult r;
        {
          py::gil_scoped_release release;
          bricks::BrickedResult bricked = bricks::reconstruct_in_bricks(conf, opts, how);
          r = std::move(bricked.result);
        }
        return reconstruct_dict(std::move(r));
      },
      py::arg("conf"), py::arg("run"), py::arg("bricks"), py::arg("work_dir"), py::arg("threads_per_brick") = 0,
      py::arg("voxel_size") = 0.0005, py::arg("fill") = "cut",
      py::arg("recipe") = std::string(pipeline::kDefaultRecipe), py::arg("smooth_caps") = true,
      py::arg("remove_handles") = true, py::arg("align") = true, py::arg("explain_handles") = false,
      py::arg("threads") = 0, py::arg("max_memory") = py::none(),
      "reconstruct, the merge in `bricks` bricks: plans them (plan.json in work_dir, an existing folder), calls "
      "run(plan_path, outputs), which must merge brick i into outputs[i] (merge_brick) wherever it likes, then "
      "assembles them and runs the stages after the merge here. The same dict as reconstruct, the same mesh. "
      "max_memory bounds each brick's merge and the stages here (ResourceError naming which).");
  m.def(
      "merge_brick",
      [](const std::filesystem::path& plan, std::size_t index, const std::filesystem::path& output) {
        bricks::BrickResult r;
        {
          py::gil_scoped_release release;
          r = bricks::merge_brick(bricks::read_plan(plan), index, output);
        }
        py::dict out;
        out["seconds"] = r.seconds;
        out["scans"] = r.scans;
        out["seen"] = r.stats.seen;
        out["peak_rss_mb"] = pipeline::peak_rss_mb();
        return out;
      },
      py::arg("plan"), py::arg("index"), py::arg("output"),
      "Merges brick `index` (from 0) of a plan (plan.json) from its scans alone into `output` (.hfv), atomically: a "
      "dict with seconds, scans, seen voxels and this process's peak memory (MB). InputError naming the brick and "
      "the scan for a scan that cannot be read.");
}
