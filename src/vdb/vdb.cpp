// A volume as OpenVDB grids and back; the grids are described in vdb.h and
// docs/formats.md.
//
// Reading: OpenVDB's parser trusts its input, so the file is read into
// memory, walked first by detail::scan_vdb (which checks every size and
// count OpenVDB will read), and only the grids chosen from that walk are
// handed to OpenVDB, through a stream that throws on a short read.
#include <openvdb/io/GridDescriptor.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/Prune.h>
#include <openvdb/tools/SignedFloodFill.h>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <new>
#include <optional>
#include <span>
#include <streambuf>
#include <string>
#include <tuple>
#include <unordered_set>
#include <vector>

#include "vdb/detail/scan.h"
#include "vdb/vdb.h"

namespace holefill::vdb {

namespace {

using volume::Element;
using volume::State;

// Archive::writeHeader's first 8 bytes: the int64 0x56444220 ("VDB "),
// little endian.
constexpr std::array<unsigned char, 8> kMagic = {0x20, 0x42, 0x44, 0x56, 0, 0, 0, 0};
// OpenVDB's scale maps throw for |determinant| < 3 * 1e-15 (Maps.h).
constexpr double kMinScaleDeterminant = 3.0 * 1e-15;
// Accessors that do not register with their tree: a registered ("safe")
// one goes into the tree's tbb::concurrent_hash_map, whose iterator casts
// sentinel pointers (UBSan flags it under fuzz_vdb), and registration only
// matters when a tree changes under a live accessor, which none here sees.
template <typename TreeT>
using Accessor = openvdb::tree::ValueAccessor<TreeT, /*IsSafe=*/false>;
// Leaf nodes are 8^3: slabs of 8 z-planes never share a leaf.
constexpr int kLeafDim = 8;

void initialize_openvdb() {
  static std::once_flag once;
  std::call_once(once, [] { openvdb::initialize(); });
}

openvdb::math::Transform::Ptr transform_of(const volume::Volume& vol) {
  openvdb::math::Transform::Ptr t = openvdb::math::Transform::createLinearTransform(vol.voxel_size_m());
  const std::array<double, 3> o = vol.origin_m();
  t->postTranslate(openvdb::Vec3d(o[0], o[1], o[2]));
  return t;
}

std::uint32_t compression_flags(Compression c) {
  switch (c) {
    case Compression::kBlosc: return openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK;
    case Compression::kZip: return openvdb::io::COMPRESS_ZIP | openvdb::io::COMPRESS_ACTIVE_MASK;
    case Compression::kNone: return openvdb::io::COMPRESS_ACTIVE_MASK;
  }
  return openvdb::io::COMPRESS_ACTIVE_MASK;
}

// io::File writes only to a file it opens itself; this writes the same
// (seekable, with grid offsets) to write_file_atomically's stream.
class StreamWriter : public openvdb::io::Archive {
 public:
  void write_to(std::ostream& out, const openvdb::GridCPtrVec& grids) const {
    Archive::write(out, grids, /*seekable=*/true);
  }
};

// The four trees of a z-range of the volume, built by one thread.
struct Trees {
  openvdb::Int32Tree state;
  openvdb::FloatTree surface, weight;
  openvdb::Vec3STree normal;
  float max_abs_distance_voxels = 0;
  bool has_normals = false;
  Trees(int state_background, float surface_background)
      : state(state_background), surface(surface_background), weight(0.0f), normal(openvdb::Vec3s(0.0f)) {}
};

// The state of the common background of write_vdb's "state" grid.
State common_state(const volume::VolumeStats& stats) {
  State common = State::kEmpty;
  if (stats.unseen > stats.empty) common = State::kUnseen;
  if (stats.seen > std::max(stats.empty, stats.unseen)) common = State::kSeen;
  return common;
}

// Sets bits [b0, b1] of `bits`.
void mark(std::vector<std::uint64_t>& bits, std::size_t b0, std::size_t b1) {
  for (std::size_t b = b0; b <= b1;) {
    if (b % 64 == 0 && b + 63 <= b1) {
      bits[b / 64] = ~std::uint64_t{0};
      b += 64;
    } else {
      bits[b / 64] |= std::uint64_t{1} << (b % 64);
      ++b;
    }
  }
}

// The nodes of one tree: leaves (8^3 voxels), the internal nodes above them
// (128^3) and those above those (4096^3).
struct NodeCounts {
  std::uint64_t leaves = 0, lower = 0, upper = 0;
};

// Counts the nodes of a tree active where `bits` (per 8 x-voxels of each 8 x
// 8 group of lines) are set, group by group; the internal nodes are keyed
// by their index.
class NodeCounter {
 public:
  void add_group(const std::vector<std::uint64_t>& bits, int yg, int zg) {
    for (std::size_t w = 0; w < bits.size(); ++w) {
      if (bits[w] == 0) continue;
      counts_.leaves += static_cast<std::uint64_t>(std::popcount(bits[w]));
      // A lower node spans 16 leaves along x: a quarter of a word.
      for (int q = 0; q < 4; ++q)
        if ((bits[w] >> (16 * q)) & 0xffff) add_lower(4 * w + static_cast<std::size_t>(q), yg / 16, zg / 16);
    }
  }
  NodeCounts counts() const { return {counts_.leaves, lower_.size(), upper_.size()}; }

 private:
  void add_lower(std::uint64_t x, std::uint64_t y, std::uint64_t z) {
    lower_.insert(x | y << 21 | z << 42);
    upper_.insert(x / 32 | (y / 32) << 21 | (z / 32) << 42);
  }
  NodeCounts counts_;
  std::unordered_set<std::uint64_t> lower_, upper_;
};

// The grids of write_vdb, in the order written.
openvdb::GridCPtrVec build_grids(const volume::Volume& vol, const VdbOptions& options) {
  const Dims d = vol.dims();
  const State common = common_state(volume::volume_stats(vol));
  const int state_background = static_cast<int>(common);
  const double voxel = vol.voxel_size_m();

  // Each thread fills its own trees over whole slabs of 8 z-planes, so no
  // two threads touch one leaf; the trees are merged afterwards (a merge of
  // disjoint leaves moves pointers). The surface's background is set once
  // the band is known.
  tbb::enumerable_thread_specific<Trees> per_thread([&] { return Trees(state_background, 1.0f); });
  const int slabs = (d.z + kLeafDim - 1) / kLeafDim;
  tbb::parallel_for(tbb::blocked_range<int>(0, slabs), [&](const tbb::blocked_range<int>& range) {
    Trees& t = per_thread.local();
    Accessor<openvdb::Int32Tree> state(t.state);
    Accessor<openvdb::FloatTree> surface(t.surface), weight(t.weight);
    Accessor<openvdb::Vec3STree> normal(t.normal);
    std::vector<Element> line(static_cast<std::size_t>(d.x));
    for (int z = range.begin() * kLeafDim; z < std::min(d.z, range.end() * kLeafDim); ++z)
      for (int y = 0; y < d.y; ++y) {
        Element constant;
        // A line of the common state adds nothing, unless SEEN (values).
        if (common != State::kSeen && vol.line_is_constant(y, z, &constant) && constant.state == common) continue;
        vol.read_line(y, z, line);
        for (int x = 0; x < d.x; ++x) {
          const Element& e = line[static_cast<std::size_t>(x)];
          const openvdb::Coord ijk(x, y, z);
          if (e.state != common) state.setValueOn(ijk, static_cast<int>(e.state));
          if (e.state != State::kSeen) continue;
          t.max_abs_distance_voxels = std::max(t.max_abs_distance_voxels, std::abs(e.distance_voxels()));
          surface.setValueOn(ijk, static_cast<float>(static_cast<double>(e.distance_voxels()) * voxel));
          weight.setValueOn(ijk, e.weight());
          if (e.has_normal()) {
            const Vec3f n = e.normal();
            normal.setValueOn(ijk, openvdb::Vec3s(n.x, n.y, n.z));
            t.has_normals = true;
          }
        }
      }
  });

  auto state = openvdb::Int32Grid::create(state_background);
  auto surface = openvdb::FloatGrid::create(1.0f);
  auto weight = openvdb::FloatGrid::create(0.0f);
  auto normal = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
  float max_abs = 0;
  bool has_normals = false;
  for (Trees& t : per_thread) {
    state->tree().merge(t.state, openvdb::MERGE_ACTIVE_STATES);
    surface->tree().merge(t.surface, openvdb::MERGE_ACTIVE_STATES);
    weight->tree().merge(t.weight, openvdb::MERGE_ACTIVE_STATES);
    normal->tree().merge(t.normal, openvdb::MERGE_ACTIVE_STATES);
    max_abs = std::max(max_abs, t.max_abs_distance_voxels);
    has_normals = has_normals || t.has_normals;
  }
  // Uniform 8^3 blocks of one state (the inside of an object, say) become
  // tiles, and so on up the tree.
  openvdb::tools::prune(state->tree());

  // Level-set conventions: the background is the half band width, and the
  // inactive voxels take its sign from their side of the surface.
  const float half_band_m = static_cast<float>(std::max(1.0f, std::ceil(max_abs)) * voxel);
  surface->tree().root().setBackground(half_band_m, /*updateChildNodes=*/true);
  openvdb::tools::signedFloodFill(surface->tree());

  const openvdb::math::Transform::Ptr transform = transform_of(vol);
  const std::array<double, 3> origin = vol.origin_m();
  surface->setName(std::string(kSurfaceGrid));
  surface->setGridClass(openvdb::GRID_LEVEL_SET);
  surface->setIsInWorldSpace(true);
  surface->setSaveFloatAsHalf(options.half_float);
  state->setName(std::string(kStateGrid));
  state->insertMeta("holefill_dims", openvdb::Vec3IMetadata(openvdb::Vec3i(d.x, d.y, d.z)));
  state->insertMeta("holefill_voxel_size_m", openvdb::DoubleMetadata(voxel));
  state->insertMeta("holefill_origin_m", openvdb::Vec3DMetadata(openvdb::Vec3d(origin[0], origin[1], origin[2])));
  state->insertMeta("holefill_format", openvdb::Int32Metadata(kFormat));
  weight->setName(std::string(kWeightGrid));
  normal->setName(std::string(kNormalGrid));
  normal->setVectorType(openvdb::VEC_COVARIANT_NORMALIZE);
  normal->setIsInWorldSpace(true);
  // Half floats keep 11 bits: a component k/127 comes back within 2^-12 of
  // itself, far inside half of holefill's step, so normals stay exact at
  // half the size.
  normal->setSaveFloatAsHalf(true);

  openvdb::GridCPtrVec grids = {surface, state, weight};
  if (has_normals) grids.push_back(normal);
  // One transform for all: Transform::copy() goes through the constructor
  // that "simplifies" a map by measuring it, which turns 0.00037 into
  // 0.00037000000000000054.
  for (const openvdb::GridBase::ConstPtr& g : grids) {
    openvdb::GridBase::Ptr grid = openvdb::ConstPtrCast<openvdb::GridBase>(g);
    grid->setTransform(transform);
    grid->setCreator("holefill");
  }
  return grids;
}

// ---------------------------------------------------------------------------
// Reading

[[noreturn]] void fail(const std::filesystem::path& path, const std::string& what) {
  throw InputError(path.string() + ": " + what);
}

// A seekable stream buffer over the file's bytes in memory.
class MemoryBuffer : public std::streambuf {
 public:
  explicit MemoryBuffer(std::span<char> bytes) { setg(bytes.data(), bytes.data(), bytes.data() + bytes.size()); }

 protected:
  pos_type seekoff(off_type off, std::ios_base::seekdir dir, std::ios_base::openmode which) override {
    const off_type size = egptr() - eback();
    const off_type base = dir == std::ios_base::beg ? 0 : (dir == std::ios_base::cur ? gptr() - eback() : size);
    if (!(which & std::ios_base::in) || base + off < 0 || base + off > size) return pos_type(off_type(-1));
    setg(eback(), eback() + base + off, egptr());
    return pos_type(base + off);
  }
  pos_type seekpos(pos_type pos, std::ios_base::openmode which) override {
    return seekoff(off_type(pos), std::ios_base::beg, which);
  }
};

struct Named {
  std::string name;
  openvdb::GridBase::Ptr grid;
};

// The chosen grids of a scanned file (detail::scan_vdb checked every byte
// OpenVDB reads of them), read as io::Stream reads grids.
class StreamReader : public openvdb::io::Archive {
 public:
  std::vector<Named> read(std::istream& in, const std::vector<const detail::GridRecord*>& chosen) {
    readHeader(in);
    // The stream's metadata must outlive every read that consults it.
    metadata_ = std::make_shared<openvdb::io::StreamMetadata>();
    openvdb::io::setStreamMetadataPtr(in, metadata_, /*transfer=*/false);
    openvdb::io::setVersion(in, libraryVersion(), fileVersion());
    openvdb::io::setDataCompression(in, compression());
    openvdb::MetaMap file_metadata;
    file_metadata.readMeta(in);
    std::vector<Named> grids;
    for (const detail::GridRecord* record : chosen) {
      in.seekg(static_cast<std::streamoff>(record->descriptor_at));
      openvdb::io::GridDescriptor descriptor;
      openvdb::GridBase::Ptr grid = descriptor.read(in);
      read_grid(grid, descriptor, in);
      grids.push_back({record->name, grid});
    }
    return grids;
  }

 private:
  // A tree whose read stopped halfway has child masks whose pointers were
  // never set, and its destructor would free them. The scan leaves nothing
  // for a read to stop at; should one stop all the same, its grid is kept
  // for the life of the process rather than destroyed (a leak of what that
  // read had allocated).
  static void read_grid(const openvdb::GridBase::Ptr& grid, const openvdb::io::GridDescriptor& descriptor,
                        std::istream& in) {
    try {
      Archive::readGrid(grid, descriptor, in);
    } catch (...) {
      static std::mutex mutex;
      static auto* const kept = new std::vector<openvdb::GridBase::Ptr>;
      const std::lock_guard lock(mutex);
      kept->push_back(grid);
      throw;
    }
  }

  openvdb::io::StreamMetadata::Ptr metadata_;
};

// Voxel size and origin of a grid's transform, which must map index (i, j,
// k) to origin + size * (i, j, k): linear, uniform scale, no rotation.
struct Frame {
  double voxel_size_m = 0;
  std::array<double, 3> origin_m{};
};

Frame frame_of(const openvdb::GridBase& grid, const std::string& where) {
  const openvdb::math::Transform& t = grid.constTransform();
  if (!t.isLinear()) throw InputError(where + ": transform is not linear (" + t.mapType() + ")");
  const openvdb::math::MapBase* map = t.baseMap().get();
  // The numbers as the map stores them: a matrix (and OpenVDB's own
  // voxelSize()) is computed from them, and 0.0005 comes back as
  // 0.0005000000000000004. Only rotations and shears need the matrix, and
  // building one from a damaged map throws (a singular matrix).
  openvdb::Vec3d scale(1.0), translation(0.0);
  bool is_diagonal = true;
  if (const auto* st = dynamic_cast<const openvdb::math::ScaleTranslateMap*>(map)) {
    scale = st->getScale();
    translation = st->getTranslation();
  } else if (const auto* sc = dynamic_cast<const openvdb::math::ScaleMap*>(map)) {
    scale = sc->getScale();
  } else if (const auto* tr = dynamic_cast<const openvdb::math::TranslationMap*>(map)) {
    translation = tr->getTranslation();
  } else {
    openvdb::Mat4d m;
    try {
      m = map->getAffineMap()->getMat4();
    } catch (const openvdb::Exception& e) {
      throw InputError(where + ": transform " + t.mapType() + " not usable: " + e.what());
    }
    scale = openvdb::Vec3d(m(0, 0), m(1, 1), m(2, 2));
    translation = m.getTranslation();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        if (r != c && !(std::abs(m(r, c)) <= 1e-9 * std::abs(m(0, 0)))) is_diagonal = false;
  }
  const double s = scale[0];
  if (!is_diagonal || !(std::abs(scale[1] - s) <= 1e-9 * std::abs(s)) ||
      !(std::abs(scale[2] - s) <= 1e-9 * std::abs(s)))
    throw InputError(where + ": transform is not a uniform scale without rotation (" + t.mapType() + ")");
  if (!(s > 0) || !std::isfinite(s)) throw InputError(where + ": voxel size " + std::to_string(s) + " is not positive");
  return {s, {translation.x(), translation.y(), translation.z()}};
}

std::int16_t quantise_distance(double voxels) {
  return static_cast<std::int16_t>(std::clamp(std::round(voxels * volume::kDistanceUnitsPerVoxel), -32768.0, 32767.0));
}
std::uint16_t quantise_weight(float w) {
  return static_cast<std::uint16_t>(std::clamp(std::round(w * volume::kWeightUnitsPerOne), 0.0f, 65535.0f));
}
std::int8_t quantise_normal(float c) {
  return static_cast<std::int8_t>(std::round(std::clamp(c, -1.0f, 1.0f) * volume::kNormalUnits));
}

std::string coord_text(const openvdb::Coord& c) {
  return "(" + std::to_string(c.x()) + ", " + std::to_string(c.y()) + ", " + std::to_string(c.z()) + ")";
}

void check_memory_for(Dims dims, std::uint64_t seen, const VdbReadOptions& options, const std::filesystem::path& path) {
  const std::uint64_t lines = static_cast<std::uint64_t>(dims.y) * static_cast<std::uint64_t>(dims.z);
  const std::uint64_t estimate = lines * sizeof(volume::EncodedLine) + seen * sizeof(Element);
  check_memory(estimate, options.max_memory_bytes, path.string() + ": the volume",
               std::to_string(dims.x) + " x " + std::to_string(dims.y) + " x " + std::to_string(dims.z) + " voxels");
}

const openvdb::GridBase::Ptr* find(const std::vector<Named>& grids, std::string_view name) {
  for (const Named& g : grids)
    if (g.name == name) return &g.grid;
  return nullptr;
}

// The grid of type GridT named `name` (its type was checked when it was
// chosen), or null if there is none; InputError if its transform is not
// `frame_grid`'s.
template <typename GridT>
typename GridT::ConstPtr typed(const std::vector<Named>& grids, std::string_view name,
                               const openvdb::GridBase* frame_grid, const std::filesystem::path& path) {
  const openvdb::GridBase::Ptr* g = find(grids, name);
  if (g == nullptr) return nullptr;
  typename GridT::ConstPtr grid = openvdb::GridBase::constGrid<GridT>(*g);
  if (!grid) fail(path, "grid \"" + std::string(name) + "\" is a " + (*g)->type());
  if (frame_grid != nullptr && !(grid->constTransform() == frame_grid->constTransform()))
    fail(path, "grid \"" + std::string(name) + "\": transform differs from grid \"" + frame_grid->getName() + "\"'s");
  return grid;
}

// The depth getValueDepth gives a leaf's voxels in a 5-4-3 tree (-1 is the
// background, 0 a root tile, 1 and 2 the tiles of internal nodes).
constexpr int kLeafDepth = 3;

// How far, from global index x, the tile or background region that holds a
// value at `depth` (< kLeafDepth) extends along x: to the end of its node's
// span (4096 voxels for the background and root tiles, 128, 8; a leaf's
// row is depth 2's span).
int span_of(int depth, int x) {
  const int dim = depth <= 0 ? 4096 : (depth == 1 ? 128 : 8);
  return dim - (x & (dim - 1));
}

// A line as runs, committed with EncodedLine::encode(runs): O(runs), so a
// line across tiles costs nothing per voxel (a tiny file can describe
// 65536 EMPTY voxels a line).
class LineRuns {
 public:
  void clear() { runs_.clear(); }
  void add(const Element& e, int count) {
    if (!runs_.empty() && runs_.back().element == e)
      runs_.back().count += static_cast<std::uint32_t>(count);
    else
      runs_.push_back({e, static_cast<std::uint32_t>(count)});
  }
  void commit(volume::Volume& vol, int y, int z) const {
    volume::EncodedLine line = volume::EncodedLine::encode(runs_);
    vol.exchange_line(y, z, line);
  }

 private:
  std::vector<volume::EncodedLine::Run> runs_;
};

// The volume of write_vdb's grids.
volume::Volume from_state_grid(const std::vector<Named>& grids, const VdbReadOptions& options,
                               const std::filesystem::path& path) {
  const auto state = typed<openvdb::Int32Grid>(grids, kStateGrid, nullptr, path);
  const auto surface = typed<openvdb::FloatGrid>(grids, kSurfaceGrid, state.get(), path);
  const auto weight = typed<openvdb::FloatGrid>(grids, kWeightGrid, state.get(), path);
  const auto normal = typed<openvdb::Vec3SGrid>(grids, kNormalGrid, state.get(), path);
  const Frame frame = frame_of(*state, path.string() + ": grid \"state\"");

  const openvdb::Metadata::ConstPtr dims_meta = (*state)["holefill_dims"];
  if (!dims_meta) fail(path, "grid \"state\" has no holefill_dims metadata");
  const auto* dims_vec = dynamic_cast<const openvdb::Vec3IMetadata*>(dims_meta.get());
  if (dims_vec == nullptr)
    fail(path, "grid \"state\": holefill_dims is a " + dims_meta->typeName() + ", expected vec3i");
  const openvdb::Vec3i dv = dims_vec->value();
  const Dims dims{dv.x(), dv.y(), dv.z()};
  if (const std::string problem = volume::grid_problem(dims, frame.voxel_size_m, frame.origin_m); !problem.empty())
    fail(path, "grid \"state\": " + problem);

  const openvdb::CoordBBox inside(openvdb::Coord(0, 0, 0), openvdb::Coord(dims.x - 1, dims.y - 1, dims.z - 1));
  for (const openvdb::GridBase* g :
       std::initializer_list<const openvdb::GridBase*>{state.get(), surface.get(), weight.get(), normal.get()}) {
    if (g == nullptr) continue;
    const openvdb::CoordBBox box = g->evalActiveVoxelBoundingBox();
    if (!box.empty() && !inside.isInside(box))
      fail(path, "grid \"" + g->getName() + "\": active voxels from " + coord_text(box.min()) + " to " +
                     coord_text(box.max()) + " reach outside holefill_dims " + std::to_string(dims.x) + " x " +
                     std::to_string(dims.y) + " x " + std::to_string(dims.z));
  }
  const int background = state->background();
  if (background < 0 || background > 2)
    fail(path, "grid \"state\": background " + std::to_string(background) + " is not a state (0, 1, 2)");
  check_memory_for(dims, surface ? surface->activeVoxelCount() : 0, options, path);
  volume::Volume vol(dims, frame.voxel_size_m, frame.origin_m);

  const double voxel = frame.voxel_size_m;
  // Lines are independent and a const tree may be read from many threads,
  // each with its own accessors.
  tbb::parallel_for(tbb::blocked_range<int>(0, dims.z), [&](const tbb::blocked_range<int>& range) {
    Accessor<const openvdb::Int32Tree> states(state->tree());
    std::optional<Accessor<const openvdb::FloatTree>> distances, weights;
    std::optional<Accessor<const openvdb::Vec3STree>> normals;
    if (surface) distances.emplace(surface->tree());
    if (weight) weights.emplace(weight->tree());
    if (normal) normals.emplace(normal->tree());
    auto seen = [&](const openvdb::Coord& ijk) {
      float d = 0;
      if (!distances || !distances->probeValue(ijk, d))
        fail(path,
             "voxel " + coord_text(ijk) + " is SEEN in grid \"state\" but has no active value in grid \"surface\"");
      if (!std::isfinite(d)) fail(path, "grid \"surface\": voxel " + coord_text(ijk) + ": distance not finite");
      Element e{State::kSeen, {0, 0, 0}, quantise_distance(static_cast<double>(d) / voxel), 0};
      const float w = weights ? weights->getValue(ijk) : 1.0f;
      if (std::isnan(w)) fail(path, "grid \"weight\": voxel " + coord_text(ijk) + ": weight is NaN");
      e.weight_q = quantise_weight(w);
      if (normals) {
        const openvdb::Vec3s n = normals->getValue(ijk);
        if (std::isnan(n.x()) || std::isnan(n.y()) || std::isnan(n.z()))
          fail(path, "grid \"normal\": voxel " + coord_text(ijk) + ": normal is NaN");
        e.normal_q = {quantise_normal(n.x()), quantise_normal(n.y()), quantise_normal(n.z())};
      }
      return e;
    };
    LineRuns runs;
    for (int z = range.begin(); z < range.end(); ++z)
      for (int y = 0; y < dims.y; ++y) {
        runs.clear();
        // n voxels from ijk of state s (SEEN ones each with their values).
        auto add = [&](const openvdb::Coord& ijk, int s, int n) {
          if (s == static_cast<int>(State::kEmpty)) {
            runs.add(Element::empty(), n);
          } else if (s == static_cast<int>(State::kUnseen)) {
            runs.add(Element::unseen(), n);
          } else if (s == static_cast<int>(State::kSeen)) {
            for (int i = 0; i < n; ++i) runs.add(seen(ijk.offsetBy(i, 0, 0)), 1);
          } else {
            fail(path, "grid \"state\": voxel " + coord_text(ijk) + ": value " + std::to_string(s) +
                           " is not a state (0 EMPTY, 1 UNSEEN, 2 SEEN)");
          }
        };
        for (int x = 0; x < dims.x;) {
          const openvdb::Coord ijk(x, y, z);
          // A leaf's row voxel by voxel; a tile (or the background) holds
          // its value over its whole span.
          if (const openvdb::Int32Tree::LeafNodeType* leaf = states.probeConstLeaf(ijk)) {
            const int end = std::min(x + span_of(2, x), dims.x);
            for (; x < end; ++x) add(openvdb::Coord(x, y, z), leaf->getValue(openvdb::Coord(x, y, z)), 1);
            continue;
          }
          const int n = std::min(span_of(states.getValueDepth(ijk), x), dims.x - x);
          add(ijk, states.getValue(ijk), n);
          x += n;
        }
        runs.commit(vol, y, z);
      }
  });
  return vol;
}

// The volume of a level set without holefill's other grids.
volume::Volume from_level_set(const Named& grid, const VdbReadOptions& options, const std::filesystem::path& path) {
  const openvdb::FloatGrid& surface = *openvdb::GridBase::constGrid<openvdb::FloatGrid>(grid.grid);
  const std::string where = path.string() + ": grid \"" + grid.name + "\"";
  const Frame f = frame_of(surface, where);
  const openvdb::CoordBBox box = surface.evalActiveVoxelBoundingBox();
  if (box.empty()) throw InputError(where + ": no active voxels");
  // One voxel more on every side, so that the band is enclosed.
  const openvdb::Coord lo = box.min().offsetBy(-1);
  const std::array<std::int64_t, 3> extent = {std::int64_t{box.max().x()} - lo.x() + 2,
                                              std::int64_t{box.max().y()} - lo.y() + 2,
                                              std::int64_t{box.max().z()} - lo.z() + 2};
  for (int i = 0; i < 3; ++i)
    if (extent[i] > volume::kMaxDimension)
      throw InputError(where + ": active voxels span " + std::to_string(extent[i]) + " voxels along " + "xyz"[i] +
                       ", more than " + std::to_string(volume::kMaxDimension));
  const Dims dims{static_cast<int>(extent[0]), static_cast<int>(extent[1]), static_cast<int>(extent[2])};
  const std::array<double, 3> origin = {f.origin_m[0] + f.voxel_size_m * lo.x(),
                                        f.origin_m[1] + f.voxel_size_m * lo.y(),
                                        f.origin_m[2] + f.voxel_size_m * lo.z()};
  if (const std::string problem = volume::grid_problem(dims, f.voxel_size_m, origin); !problem.empty())
    throw InputError(where + ": " + problem);
  check_memory_for(dims, surface.activeVoxelCount(), options, path);
  volume::Volume vol(dims, f.voxel_size_m, origin);
  tbb::parallel_for(tbb::blocked_range<int>(0, dims.z), [&](const tbb::blocked_range<int>& range) {
    Accessor<const openvdb::FloatTree> acc(surface.tree());
    LineRuns runs;
    for (int z = range.begin(); z < range.end(); ++z)
      for (int y = 0; y < dims.y; ++y) {
        runs.clear();
        for (int x = 0; x < dims.x;) {
          const openvdb::Coord ijk(lo.x() + x, lo.y() + y, lo.z() + z);
          const int depth = acc.getValueDepth(ijk);
          const int n = std::min(depth == kLeafDepth ? 1 : span_of(depth, ijk.x()), dims.x - x);
          float d = 0;  // (a leaf's voxels one by one: level sets from elsewhere are read once)
          if (!acc.probeValue(ijk, d)) {
            runs.add(d < 0 ? Element::unseen() : Element::empty(), n);
          } else {
            if (!std::isfinite(d)) throw InputError(where + ": voxel " + coord_text(ijk) + ": distance not finite");
            runs.add(Element{State::kSeen,
                             {0, 0, 0},
                             quantise_distance(static_cast<double>(d) / f.voxel_size_m),
                             quantise_weight(1.0f)},
                     n);
          }
          x += n;
        }
        runs.commit(vol, y, z);
      }
  });
  return vol;
}

}  // namespace

std::uint64_t estimate_write_memory(const volume::Volume& vol) {
  const Dims d = vol.dims();
  const State common = common_state(volume::volume_stats(vol));
  const std::size_t blocks = static_cast<std::size_t>(d.x + kLeafDim - 1) / kLeafDim;
  std::vector<std::uint64_t> seen_bits((blocks + 63) / 64), state_bits((blocks + 63) / 64);
  std::vector<volume::SideRun> runs;
  NodeCounter seen_nodes, state_nodes;
  for (int zg = 0; zg * kLeafDim < d.z; ++zg)
    for (int yg = 0; yg * kLeafDim < d.y; ++yg) {
      std::fill(seen_bits.begin(), seen_bits.end(), 0);
      std::fill(state_bits.begin(), state_bits.end(), 0);
      for (int z = zg * kLeafDim; z < std::min(d.z, (zg + 1) * kLeafDim); ++z)
        for (int y = yg * kLeafDim; y < std::min(d.y, (yg + 1) * kLeafDim); ++y) {
          runs.clear();
          vol.encoded_line(y, z).side_runs(runs);
          for (std::size_t k = 0; k < runs.size(); ++k) {
            const std::int32_t begin = runs[k].begin, end = k + 1 < runs.size() ? runs[k + 1].begin : d.x;
            const volume::Side side = runs[k].side;
            const State state = side == volume::Side::kEmpty    ? State::kEmpty
                                : side == volume::Side::kUnseen ? State::kUnseen
                                                                : State::kSeen;
            const std::size_t b0 = static_cast<std::size_t>(begin) / kLeafDim,
                              b1 = static_cast<std::size_t>(end - 1) / kLeafDim;
            if (state == State::kSeen) mark(seen_bits, b0, b1);
            if (state != common) mark(state_bits, b0, b1);
          }
        }
      seen_nodes.add_group(seen_bits, yg, zg);
      state_nodes.add_group(state_bits, yg, zg);
    }
  using FloatLeaf = openvdb::FloatTree::LeafNodeType;
  using FloatLower = openvdb::FloatTree::RootNodeType::ChildNodeType::ChildNodeType;
  using FloatUpper = openvdb::FloatTree::RootNodeType::ChildNodeType;
  using IntLeaf = openvdb::Int32Tree::LeafNodeType;
  using IntLower = openvdb::Int32Tree::RootNodeType::ChildNodeType::ChildNodeType;
  using IntUpper = openvdb::Int32Tree::RootNodeType::ChildNodeType;
  using VecLeaf = openvdb::Vec3STree::LeafNodeType;
  using VecLower = openvdb::Vec3STree::RootNodeType::ChildNodeType::ChildNodeType;
  using VecUpper = openvdb::Vec3STree::RootNodeType::ChildNodeType;
  // Each thread builds its own trees over slabs of 8 z-planes, so until
  // they are merged an internal node may exist once per thread (a lower
  // node spans 16 slabs, an upper one 512).
  const auto threads = static_cast<std::uint64_t>(std::max(1, tbb::this_task_arena::max_concurrency()));
  const std::uint64_t lower_copies = std::min<std::uint64_t>(threads, 16),
                      upper_copies = std::min<std::uint64_t>(threads, 512);
  auto tree = [&](const NodeCounts& n, std::uint64_t leaf, std::uint64_t lower, std::uint64_t upper) {
    return n.leaves * leaf + n.lower * lower_copies * lower + n.upper * upper_copies * upper;
  };
  constexpr std::uint64_t kVoxels = 512;  // a leaf's values are on the heap (its LeafBuffer)
  const NodeCounts seen = seen_nodes.counts(), state = state_nodes.counts();
  // "surface" and "weight" at the SEEN voxels, "normal" at most there too.
  return 2 * tree(seen, sizeof(FloatLeaf) + kVoxels * sizeof(float), sizeof(FloatLower), sizeof(FloatUpper)) +
         tree(seen, sizeof(VecLeaf) + kVoxels * sizeof(openvdb::Vec3s), sizeof(VecLower), sizeof(VecUpper)) +
         tree(state, sizeof(IntLeaf) + kVoxels * sizeof(std::int32_t), sizeof(IntLower), sizeof(IntUpper)) +
         threads * static_cast<std::uint64_t>(d.x) * sizeof(Element);
}

void write_vdb(const volume::Volume& vol, const std::filesystem::path& path, const VdbOptions& options) {
  initialize_openvdb();
  const double voxel = vol.voxel_size_m();
  if (voxel * voxel * voxel < kMinScaleDeterminant) {
    char text[160];
    std::snprintf(text, sizeof text, ": voxel size %g m is below OpenVDB's smallest, %.6g m", voxel, kMinVoxelSizeM);
    throw InputError(path.string() + text);
  }
  const openvdb::GridCPtrVec grids = build_grids(vol, options);
  write_file_atomically(path, [&](std::ostream& out) {
    StreamWriter writer;
    writer.setCompression(compression_flags(options.compression));
    try {
      writer.write_to(out, grids);
    } catch (const openvdb::Exception& e) {
      throw IoError(path.string() + ": " + e.what());
    }
  });
}

volume::Volume read_vdb(const std::filesystem::path& path, const VdbReadOptions& options) {
  const std::vector<char> bytes = read_file_bytes(path);
  return parse_vdb(bytes, path.string(), options);
}

volume::Volume parse_vdb(std::span<const char> bytes, std::string_view name, const VdbReadOptions& options) {
  initialize_openvdb();
  const std::filesystem::path path(name);
  if (bytes.size() < kMagic.size() || std::memcmp(bytes.data(), kMagic.data(), kMagic.size()) != 0)
    fail(path, "not a VDB file (its first 8 bytes are not OpenVDB's magic number)");
  const std::vector<detail::GridRecord> records = detail::scan_vdb(bytes, name);

  // The grids to read, chosen from the scan: nothing else is parsed.
  auto named = [&](std::string_view name) -> const detail::GridRecord* {
    for (const detail::GridRecord& r : records)
      if (r.name == name) return &r;
    return nullptr;
  };
  auto check = [&](const detail::GridRecord& r, std::string_view type, const char* type_name) {
    if (r.type != type)
      fail(path, "grid \"" + r.name + "\" is a " + r.type + ", expected " + type_name + " (" + std::string(type) + ")");
    if (r.is_instance) fail(path, "grid \"" + r.name + "\" shares another grid's tree (an instance): not supported");
  };
  std::vector<const detail::GridRecord*> chosen;
  const bool has_state = named(kStateGrid) != nullptr;
  if (has_state) {
    const std::array<std::tuple<std::string_view, std::string_view, const char*>, 4> kOurs = {{
        {kStateGrid, detail::kInt32Tree, "Int32Grid"},
        {kSurfaceGrid, detail::kFloatTree, "FloatGrid"},
        {kWeightGrid, detail::kFloatTree, "FloatGrid"},
        {kNormalGrid, detail::kVec3sTree, "Vec3SGrid"},
    }};
    for (const auto& [name, type, type_name] : kOurs)
      if (const detail::GridRecord* r = named(name)) {
        check(*r, type, type_name);
        chosen.push_back(r);
      }
  } else {
    const detail::GridRecord* level_set = named(kSurfaceGrid);
    if (level_set == nullptr || level_set->type != detail::kFloatTree) {
      level_set = nullptr;
      for (const detail::GridRecord& r : records)
        if (r.type == detail::kFloatTree && r.grid_class == "level set") {
          level_set = &r;
          break;
        }
    }
    if (level_set == nullptr)
      fail(path, "no grid named \"state\" (holefill's states) and no FloatGrid level set to derive them from");
    check(*level_set, detail::kFloatTree, "FloatGrid");
    chosen.push_back(level_set);
  }
  std::uint64_t tree_bytes = 0;
  for (const detail::GridRecord* r : chosen) tree_bytes += r->tree_bytes;
  check_memory(bytes.size() + tree_bytes, options.max_memory_bytes, path.string() + ": reading its grids",
               "the file and " + std::to_string(chosen.size()) + " OpenVDB trees");

  // The stream only reads: its get area may point into const bytes.
  MemoryBuffer buffer(std::span(const_cast<char*>(bytes.data()), bytes.size()));
  std::istream in(&buffer);
  in.exceptions(std::ios::failbit | std::ios::badbit);
  std::vector<Named> grids;
  try {
    grids = StreamReader().read(in, chosen);
  } catch (const std::ios_base::failure&) {
    fail(path, "truncated: a read ran past the end of the file");
  } catch (const std::bad_alloc&) {
    fail(path, "cannot allocate the memory its grids need");
  } catch (const std::exception& e) {
    // openvdb::Exception (a singular matrix, metadata of two types under one
    // name) and the std exceptions of sizes.
    fail(path, std::string("not readable by OpenVDB ") + openvdb::getLibraryVersionString() + ": " + e.what());
  }
  try {
    if (has_state) return from_state_grid(grids, options, path);
    return from_level_set(grids.front(), options, path);
  } catch (const openvdb::Exception& e) {
    // What the grids' own methods throw on values a damaged file left
    // (none is known to: a last line of defence).
    fail(path, std::string("grids not usable: ") + e.what());
  }
}

}  // namespace holefill::vdb
