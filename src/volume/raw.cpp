// Dense raw interchange: uint8 states and float32 distance, weight, normals.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <ostream>
#include <string>

#include "volume/volume.h"

namespace holefill::volume {

namespace {

static_assert(std::endian::native == std::endian::little,
              "raw files are little endian; this build reads and writes them with memcpy");

std::int16_t quantise_distance(float d) {
  return static_cast<std::int16_t>(std::clamp(std::round(d * kDistanceUnitsPerVoxel), -32768.0f, 32767.0f));
}
std::uint16_t quantise_weight(float w) {
  return static_cast<std::uint16_t>(std::clamp(std::round(w * kWeightUnitsPerOne), 0.0f, 65535.0f));
}
std::int8_t quantise_normal(float c) {
  return static_cast<std::int8_t>(std::round(std::clamp(c, -1.0f, 1.0f) * kNormalUnits));
}

std::string voxel_name(std::int64_t i, Dims d) {
  const std::int64_t x = i % d.x, y = (i / d.x) % d.y, z = i / (std::int64_t{d.x} * d.y);
  return "voxel " + std::to_string(i) + " (x=" + std::to_string(x) + " y=" + std::to_string(y) +
         " z=" + std::to_string(z) + ")";
}

std::string size_mismatch(const std::filesystem::path& path, std::uint64_t actual, std::uint64_t expected, Dims d,
                          const char* what) {
  return path.string() + ": " + std::to_string(actual) + " bytes, expected " + std::to_string(expected) + " (" +
         std::to_string(d.x) + "x" + std::to_string(d.y) + "x" + std::to_string(d.z) + " voxels, " + what + ")";
}

// Checks, from the file system and before anything is read or allocated,
// that a raw file holds `per_voxel` values of `value_bytes` each.
void check_size(const std::filesystem::path& path, Dims d, int per_voxel, int value_bytes, const char* what) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::is_regular_file(status)) return;  // read_file_bytes names what it is
  const std::uint64_t actual = std::filesystem::file_size(path, ec);
  const std::uint64_t expected = static_cast<std::uint64_t>(d.count()) * per_voxel * value_bytes;
  if (!ec && actual != expected) throw InputError(size_mismatch(path, actual, expected, d, what));
}

// Reads a raw file that must hold `per_voxel` values of `value_bytes` each.
std::vector<char> read_sized(const std::filesystem::path& path, Dims d, int per_voxel, int value_bytes,
                             const char* what) {
  std::vector<char> bytes = read_file_bytes(path);
  const std::uint64_t expected = static_cast<std::uint64_t>(d.count()) * per_voxel * value_bytes;
  if (bytes.size() != expected) throw InputError(size_mismatch(path, bytes.size(), expected, d, what));
  return bytes;
}

float float_at(const std::vector<char>& bytes, std::int64_t i) {
  float v;
  std::memcpy(&v, bytes.data() + 4 * i, 4);
  return v;
}

// Streams one dense attribute of `volume`, line by line, into `out`.
template <typename Emit>
void write_dense(const Volume& volume, std::ostream& out, Emit emit) {
  const Dims d = volume.dims();
  std::vector<Element> line(static_cast<std::size_t>(d.x));
  std::vector<char> buffer;
  for (int z = 0; z < d.z; ++z)
    for (int y = 0; y < d.y; ++y) {
      volume.read_line(y, z, line);
      buffer.clear();
      for (const Element& e : line) emit(e, buffer);
      out.write(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    }
}

void append_float(std::vector<char>& buffer, float v) {
  char b[4];
  std::memcpy(b, &v, 4);
  buffer.insert(buffer.end(), b, b + 4);
}

}  // namespace

DenseArrays to_dense(const Volume& volume) {
  const Dims d = volume.dims();
  const auto n = static_cast<std::size_t>(d.count());
  DenseArrays dense;
  dense.states.resize(n);
  dense.distance_voxels.resize(n);
  dense.weight.resize(n);
  dense.normals.resize(3 * n);
  std::vector<Element> line(static_cast<std::size_t>(d.x));
  std::size_t i = 0;
  for (int z = 0; z < d.z; ++z)
    for (int y = 0; y < d.y; ++y) {
      volume.read_line(y, z, line);
      for (const Element& e : line) {
        dense.states[i] = static_cast<std::uint8_t>(e.state);
        dense.distance_voxels[i] = e.distance_voxels();
        dense.weight[i] = e.weight();
        const Vec3f normal = e.normal();
        for (int c = 0; c < 3; ++c) dense.normals[3 * i + c] = normal[c];
        ++i;
      }
    }
  return dense;
}

Volume import_raw(const RawFiles& files, Dims dims, double voxel_size_m, std::array<double, 3> origin_m) {
  if (const std::string problem = grid_problem(dims, voxel_size_m, origin_m); !problem.empty())
    throw InputError("import_raw: " + problem);
  // Every file's size is checked before the volume's line index (16 bytes a
  // line) or any file is allocated: a wrong --dims must not cost gigabytes.
  check_size(files.states, dims, 1, 1, "1 byte each");
  if (files.distance) check_size(*files.distance, dims, 1, 4, "float32 each");
  if (files.weight) check_size(*files.weight, dims, 1, 4, "float32 each");
  if (files.normals) check_size(*files.normals, dims, 3, 4, "three float32 each");
  Volume volume(dims, voxel_size_m, origin_m, Element::unseen());
  const std::vector<char> states = read_sized(files.states, dims, 1, 1, "1 byte each");
  std::vector<char> distance, weight, normals;
  if (files.distance) distance = read_sized(*files.distance, dims, 1, 4, "float32 each");
  if (files.weight) weight = read_sized(*files.weight, dims, 1, 4, "float32 each");
  if (files.normals) normals = read_sized(*files.normals, dims, 3, 4, "three float32 each");

  auto nan_error = [&](const std::filesystem::path& path, std::int64_t i) {
    throw InputError(path.string() + ": " + voxel_name(i, dims) + ": NaN for a SEEN voxel");
  };
  std::vector<Element> line(static_cast<std::size_t>(dims.x));
  std::int64_t i = 0;
  for (int z = 0; z < dims.z; ++z)
    for (int y = 0; y < dims.y; ++y) {
      for (int x = 0; x < dims.x; ++x, ++i) {
        const auto s = static_cast<std::uint8_t>(states[static_cast<std::size_t>(i)]);
        if (s > 2)
          throw InputError(files.states.string() + ": " + voxel_name(i, dims) + ": state " + std::to_string(s) +
                           " is not 0 (EMPTY), 1 (UNSEEN) or 2 (SEEN)");
        if (s != 2) {
          line[x] = s == 0 ? Element::empty() : Element::unseen();
          continue;
        }
        Element e;
        e.state = State::kSeen;
        if (files.distance) {
          const float v = float_at(distance, i);
          if (std::isnan(v)) nan_error(*files.distance, i);
          e.distance_q = quantise_distance(v);
        }
        if (files.weight) {
          const float v = float_at(weight, i);
          if (std::isnan(v)) nan_error(*files.weight, i);
          e.weight_q = quantise_weight(v);
        }
        if (files.normals) {
          for (int c = 0; c < 3; ++c) {
            const float v = float_at(normals, 3 * i + c);
            if (std::isnan(v)) nan_error(*files.normals, i);
            e.normal_q[c] = quantise_normal(v);
          }
        }
        line[x] = e;
      }
      volume.write_line(y, z, line);
    }
  return volume;
}

void export_raw(const Volume& volume, const RawFiles& files) {
  OutputBatch batch;  // all the files or none
  write_file_atomically(files.states, [&](std::ostream& out) {
    write_dense(volume, out, [](const Element& e, std::vector<char>& b) { b.push_back(static_cast<char>(e.state)); });
  });
  if (files.distance)
    write_file_atomically(*files.distance, [&](std::ostream& out) {
      write_dense(volume, out, [](const Element& e, std::vector<char>& b) { append_float(b, e.distance_voxels()); });
    });
  if (files.weight)
    write_file_atomically(*files.weight, [&](std::ostream& out) {
      write_dense(volume, out, [](const Element& e, std::vector<char>& b) { append_float(b, e.weight()); });
    });
  if (files.normals)
    write_file_atomically(*files.normals, [&](std::ostream& out) {
      write_dense(volume, out, [](const Element& e, std::vector<char>& b) {
        const Vec3f n = e.normal();
        for (int c = 0; c < 3; ++c) append_float(b, n[c]);
      });
    });
  batch.commit();
}

}  // namespace holefill::volume
