#pragma once
// holefill::core: the small value types every module shares (vectors, the
// indexed triangle mesh, voxel boxes), progress reporting, and atomic file
// output. No module below this one; everything else depends on it.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <iosfwd>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/errors.h"

namespace holefill {

// A 3-vector of float; the frame (scan, world, voxel index) is named by the
// variable that holds it.
struct Vec3f {
  float x = 0, y = 0, z = 0;

  constexpr float& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
  constexpr float operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
  friend constexpr Vec3f operator+(Vec3f a, Vec3f b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
  friend constexpr Vec3f operator-(Vec3f a, Vec3f b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
  friend constexpr Vec3f operator-(Vec3f a) { return {-a.x, -a.y, -a.z}; }
  friend constexpr Vec3f operator*(Vec3f a, float s) { return {a.x * s, a.y * s, a.z * s}; }
  friend constexpr Vec3f operator*(float s, Vec3f a) { return a * s; }
  friend constexpr Vec3f operator/(Vec3f a, float s) { return {a.x / s, a.y / s, a.z / s}; }
  constexpr Vec3f& operator+=(Vec3f b) { return *this = *this + b; }
  constexpr Vec3f& operator-=(Vec3f b) { return *this = *this - b; }
  friend constexpr bool operator==(Vec3f a, Vec3f b) = default;
};

constexpr float dot(Vec3f a, Vec3f b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
constexpr Vec3f cross(Vec3f a, Vec3f b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline float norm(Vec3f a) { return std::sqrt(dot(a, a)); }
// a / |a|, or the zero vector when |a| is zero.
inline Vec3f normalized(Vec3f a) {
  const float n = norm(a);
  return n > 0 ? a / n : Vec3f{};
}

// The axis-aligned bounds {min corner, max corner} of `points`; with no
// points an empty box (min above max).
inline std::array<Vec3f, 2> bounding_box(std::span<const Vec3f> points) {
  constexpr float kBig = std::numeric_limits<float>::max();
  std::array<Vec3f, 2> box{Vec3f{kBig, kBig, kBig}, Vec3f{-kBig, -kBig, -kBig}};
  for (const Vec3f& p : points)
    for (int a = 0; a < 3; ++a) {
      box[0][a] = std::min(box[0][a], p[a]);
      box[1][a] = std::max(box[1][a], p[a]);
    }
  return box;
}

// A union-find over dense ids with path halving; unite keeps the smaller id
// as root, so results do not depend on the order of unions.
class DisjointSets {
 public:
  DisjointSets() = default;
  explicit DisjointSets(std::size_t n) : parent_(n) {
    for (std::size_t i = 0; i < n; ++i) parent_[i] = static_cast<std::uint32_t>(i);
  }
  // A new singleton set; returns its id (the number of ids before).
  std::uint32_t add() {
    parent_.push_back(static_cast<std::uint32_t>(parent_.size()));
    return parent_.back();
  }
  std::size_t size() const { return parent_.size(); }
  std::uint32_t find(std::uint32_t x) {
    while (parent_[x] != x) x = parent_[x] = parent_[parent_[x]];
    return x;
  }
  void unite(std::uint32_t a, std::uint32_t b) {
    a = find(a);
    b = find(b);
    if (a < b) parent_[b] = a;
    if (b < a) parent_[a] = b;
  }

 private:
  std::vector<std::uint32_t> parent_;
};

// An indexed triangle mesh with shared vertices, structure of arrays: one
// array per attribute. Triangles are counter-clockwise seen from outside
// (outward normals by the right-hand rule).
struct Mesh {
  std::vector<Vec3f> positions;                    // vertex positions, metres (world) unless said
  std::vector<std::array<uint32_t, 3>> triangles;  // vertex indices into positions

  std::size_t vertex_count() const { return positions.size(); }
  std::size_t face_count() const { return triangles.size(); }
};

// Grid dimensions in voxels (or samples), x fastest.
struct Dims {
  int x = 0, y = 0, z = 0;
  constexpr std::int64_t count() const { return std::int64_t{x} * y * z; }
  friend constexpr bool operator==(Dims, Dims) = default;
};

// An axis-aligned box of voxel indices, bounds inclusive on both ends:
// x0 <= x <= x1 and likewise for y and z.
struct Box {
  int x0 = 0, x1 = -1, y0 = 0, y1 = -1, z0 = 0, z1 = -1;

  constexpr bool is_empty() const { return x1 < x0 || y1 < y0 || z1 < z0; }
  constexpr bool contains(int x, int y, int z) const {
    return x >= x0 && x <= x1 && y >= y0 && y <= y1 && z >= z0 && z <= z1;
  }
  // The whole grid.
  static constexpr Box of(Dims d) { return {0, d.x - 1, 0, d.y - 1, 0, d.z - 1}; }
  // The intersection of two boxes (possibly empty).
  friend constexpr Box intersect(Box a, Box b) {
    return {a.x0 > b.x0 ? a.x0 : b.x0, a.x1 < b.x1 ? a.x1 : b.x1, a.y0 > b.y0 ? a.y0 : b.y0,
            a.y1 < b.y1 ? a.y1 : b.y1, a.z0 > b.z0 ? a.z0 : b.z0, a.z1 < b.z1 ? a.z1 : b.z1};
  }
  friend constexpr bool operator==(Box, Box) = default;
};

// Progress of long work: stage names a step ("merge", "extract"), fraction
// is in [0, 1]. The library calls it from the calling thread only, and may
// call it often; an empty function means no reporting.
using ProgressFn = std::function<void(std::string_view stage, double fraction)>;

// Where a write to `path` goes: `path` itself, or, if it is a symbolic link
// (a chain of them), the file it points to, so that writing keeps the link
// and replaces its target. InputError naming the path if that is something
// other than a regular file (a directory, FIFO, device or socket: never
// replaced by a file), or a chain of links too long or circular.
std::filesystem::path output_target(const std::filesystem::path& path);

// Writes a file atomically: `write` fills a stream that goes to a temporary
// file next to output_target(path), which is renamed over it only once
// `write` returned and the stream was flushed without error (or, while an
// OutputBatch is open on this thread, when the batch commits). On any
// failure the temporary file is removed and the target is untouched; errors
// of the stream or the rename throw IoError naming the path; exceptions of
// `write` propagate; output_target's InputError comes before anything is
// written. Temporary files are listed for remove_temporary_files() while
// they exist. Within an OutputBatch, InputError (before anything is
// written) for a path that is the same file as one the batch already
// holds: the same path once links are followed and "." and ".." resolved,
// or, for files that exist, the same inode.
void write_file_atomically(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write);

// True if writing `a` and writing `b` would write one file: their
// output_targets are the same path once "." and ".." and the links of their
// folders are resolved (std::filesystem::weakly_canonical), or both exist
// and are one inode (std::filesystem::equivalent: a hard link).
// output_target's InputError for either.
bool is_same_output(const std::filesystem::path& a, const std::filesystem::path& b);

// Makes the outputs of one piece of work appear together or not at all.
// While a batch is open, write_file_atomically on this thread writes each
// file to its temporary and keeps it there; commit() renames them all, in
// the order written. A batch destroyed without commit() (an exception on
// the way) removes every temporary it holds, so none of its outputs
// appears. A batch opened while another is open on the thread joins it:
// its commit() does nothing, the outer one decides. (The renames are the
// only window: if the file system refuses the k-th rename, the first k-1
// outputs have been replaced and commit() throws IoError naming the k-th.)
class OutputBatch {
 public:
  OutputBatch();
  ~OutputBatch();
  OutputBatch(const OutputBatch&) = delete;
  OutputBatch& operator=(const OutputBatch&) = delete;
  void commit();

 private:
  friend void write_file_atomically(const std::filesystem::path&, const std::function<void(std::ostream&)>&);
  struct Staged {
    std::filesystem::path temporary, target;
    int slot;  // in the list of temporary files
  };
  OutputBatch* outer_;  // the batch this one joined, or null
  std::vector<Staged> staged_;
};

// Removes every temporary file write_file_atomically has open or staged in
// this process. Async-signal-safe (unlink on a fixed table), so a SIGINT
// or SIGTERM handler may call it before the process ends.
void remove_temporary_files() noexcept;

// The memory this process may use: the machine's physical memory, or the
// control group's limit (cgroup v2 memory.max) when that is lower. 0 if
// neither can be read.
std::uint64_t available_memory_bytes();
// The memory limit used when none is given (the CLI's --max-memory, the
// Python module's max_memory): half of available_memory_bytes(), 0 (no
// limit) where that is unknown.
std::uint64_t default_memory_limit_bytes();

// "1.5 GB", "320 MB", "12 kB", "900 bytes" (decimal units), for messages.
std::string format_bytes(std::uint64_t bytes);

// ResourceError unless `estimate_bytes` <= `limit_bytes` (0 = no limit).
// The message: "WHAT needs about 6.1 GB (DETAIL), more than the limit of
// 4.0 GB (FIELD)", FIELD being the option that sets the limit.
void check_memory(std::uint64_t estimate_bytes, std::uint64_t limit_bytes, std::string_view what,
                  std::string_view detail, std::string_view field = "max_memory_bytes");

// Reads a whole file into memory; throws IoError naming the path when it
// cannot be opened or read, and InputError when the path names something
// that is not a regular file (a directory, FIFO, device or socket), which
// is refused before it is opened: a FIFO would block, and a directory's or
// device's size is not its content's.
std::vector<char> read_file_bytes(const std::filesystem::path& path);

}  // namespace holefill
