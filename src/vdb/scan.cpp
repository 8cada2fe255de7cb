// The walk of detail/scan.h. It follows OpenVDB 10's readers (io::Archive,
// GridDescriptor, MetaMap, Transform, RootNode, InternalNode, LeafNode and
// io::readCompressedValues, file format 222 to 224) field by field; a
// change there that adds or moves a byte makes this refuse valid files,
// which the round-trip tests would show.
#include <openvdb/Metadata.h>

#include <algorithm>
#include <array>
#include <bit>
#include <climits>
#include <cstring>
#include <map>
#include <set>
#include <string>
#include <tuple>

#include "core/core.h"
#include "vdb/detail/scan.h"

namespace holefill::vdb::detail {

namespace {

constexpr std::int64_t kMagic = 0x56444220;  // "VDB "
constexpr std::uint32_t kMinVersion = 222;   // OPENVDB_FILE_VERSION_NODE_MASK_COMPRESSION
constexpr std::uint32_t kMaxVersion = 224;   // OPENVDB_FILE_VERSION_MULTIPASS_IO (OpenVDB 10)
constexpr std::uint32_t kZip = 0x1, kActiveMask = 0x2, kBlosc = 0x4;
constexpr std::string_view kHalfSuffix = "_HalfFloat";
constexpr char kUniqueSeparator = '\x1e';  // GridDescriptor: "name" + SEP + index
constexpr int kRootChildDim = 1 << 12;     // a root child (InternalNode<.., 5>) spans 4096 voxels
constexpr std::size_t kBloscHeaderBytes = 16;
constexpr std::uint8_t kBloscMemcpyed = 0x2;
constexpr std::uint64_t kBloscPadBytes = 128;

// readCompressedValues's per-chunk metadata byte.
constexpr std::int8_t kNoMaskAndOneInactiveVal = 2, kMaskAndNoInactiveVals = 3, kMaskAndOneInactiveVal = 4,
                      kMaskAndTwoInactiveVals = 5, kNoMaskAndAllVals = 6;

// A value type of a tree: bytes in the file, as a half float, in memory.
struct ValueKind {
  std::size_t bytes = 0;
  std::size_t half_bytes = 0;        // 0: not a real type (no half storage)
  std::size_t node_union_bytes = 0;  // an InternalNode table entry (child pointer or value)
};

ValueKind value_kind(std::string_view type) {
  if (type == kFloatTree) return {4, 2, 8};
  if (type == kInt32Tree) return {4, 0, 8};
  if (type == kVec3sTree) return {12, 6, 16};
  return {};
}

std::size_t fixed_metadata_bytes(std::string_view type) {
  static const std::map<std::string_view, std::size_t> kSizes = {
      {"bool", 1},   {"int32", 4},  {"int64", 8},  {"float", 4},   {"double", 8}, {"vec2i", 8},
      {"vec2s", 8},  {"vec2d", 16}, {"vec3i", 12}, {"vec3s", 12},  {"vec3d", 24}, {"vec4i", 16},
      {"vec4s", 16}, {"vec4d", 32}, {"mat4s", 64}, {"mat4d", 128},
  };
  const auto it = kSizes.find(type);
  return it == kSizes.end() ? 0 : it->second;
}

// Bytes each linear map's read() consumes (math/Maps.h).
std::size_t map_bytes(std::string_view type) {
  if (type == "AffineMap" || type == "UnitaryMap") return 16 * 8;      // Mat4d
  if (type == "ScaleMap" || type == "UniformScaleMap") return 5 * 24;  // 5 Vec3d
  if (type == "ScaleTranslateMap" || type == "UniformScaleTranslateMap") return 6 * 24;
  if (type == "TranslationMap") return 24;
  return 0;
}

class Scanner {
 public:
  Scanner(std::span<const char> bytes, std::string_view name)
      : data_(reinterpret_cast<const std::uint8_t*>(bytes.data())), size_(bytes.size()), name_(name) {}

  std::vector<GridRecord> scan() {
    if (get<std::int64_t>("magic") != kMagic) fail(0, "not a VDB file (bad magic number)");
    const std::uint64_t version_at = pos_;
    version_ = get<std::uint32_t>("format version");
    if (version_ < kMinVersion || version_ > kMaxVersion)
      fail(version_at, "VDB file format version " + std::to_string(version_) + " not supported (only " +
                           std::to_string(kMinVersion) + " to " + std::to_string(kMaxVersion) + ")");
    skip(8, "library version");
    const bool has_offsets = get<std::uint8_t>("grid offsets flag") != 0;
    skip(36, "UUID");
    meta_map("file metadata", nullptr);
    const std::uint64_t count_at = pos_;
    const std::int32_t count = get<std::int32_t>("grid count");
    if (count < 0 || static_cast<std::uint64_t>(count) > remaining() / 36)
      fail(count_at, "grid count " + std::to_string(count) + " does not fit the file");
    std::vector<GridRecord> grids;
    for (std::int32_t i = 0; i < count; ++i) grids.push_back(grid(has_offsets));
    return grids;
  }

 private:
  [[noreturn]] void fail(std::uint64_t at, const std::string& what) const {
    throw InputError(std::string(name_) + ": byte " + std::to_string(at) + ": " + where_ + what);
  }
  std::uint64_t remaining() const { return size_ - pos_; }
  void need(std::uint64_t bytes, const char* what) const {
    if (bytes > remaining())
      fail(pos_, std::string("truncated: ") + what + " needs " + std::to_string(bytes) + " bytes, the file has " +
                     std::to_string(remaining()) + " left");
  }
  void skip(std::uint64_t bytes, const char* what) {
    need(bytes, what);
    pos_ += bytes;
  }
  template <typename T>
  T get(const char* what) {
    need(sizeof(T), what);
    T value;
    std::memcpy(&value, data_ + pos_, sizeof(T));
    pos_ += sizeof(T);
    return value;
  }
  std::string string(const char* what) {
    const std::uint32_t length = get<std::uint32_t>(what);
    need(length, what);
    std::string text(reinterpret_cast<const char*>(data_ + pos_), length);
    pos_ += length;
    return text;
  }

  // MetaMap::readMeta. Records the grid class where `grid_class` is given.
  void meta_map(const char* what, std::string* grid_class) {
    const std::uint64_t count_at = pos_;
    const std::uint32_t count = get<std::uint32_t>(what);
    if (count > remaining() / 12)
      fail(count_at, std::string(what) + ": " + std::to_string(count) + " entries do not fit the file");
    for (std::uint32_t i = 0; i < count; ++i) {
      const std::string key = string("metadata name");
      const std::string type = string("metadata type");
      const std::uint64_t size_at = pos_;
      const std::uint32_t size = get<std::uint32_t>("metadata size");
      need(size, "metadata value");
      const std::string entry = "metadata \"" + key + "\" (" + type + ")";
      if (type == "string") {
        if (grid_class != nullptr && key == "class")
          *grid_class = std::string(reinterpret_cast<const char*>(data_ + pos_), size);
        pos_ += size;
      } else if (const std::size_t expected = fixed_metadata_bytes(type); expected != 0) {
        // TypedMetadata reads sizeof(T) whatever the stored size says.
        if (size != expected)
          fail(size_at, entry + ": " + std::to_string(size) + " bytes, expected " + std::to_string(expected));
        if (type == "bool" && data_[pos_] > 1)
          fail(pos_, entry + ": " + std::to_string(data_[pos_]) + " is not a bool");
        pos_ += size;
      } else if (type == "__delayedload") {
        delayed_load(size, entry);
      } else if (openvdb::Metadata::isRegisteredType(type)) {
        fail(size_at, entry + ": a registered type holefill does not check");
      } else {
        pos_ += size;  // UnknownMetadata: the raw bytes
      }
    }
  }

  // DelayedLoadMetadata::readValue: a count, then the leaves' mask bytes and
  // their compressed sizes, each raw or Blosc-compressed.
  void delayed_load(std::uint32_t size, const std::string& entry) {
    if (size == 0) return;
    const std::uint64_t end = pos_ + size;
    const std::uint64_t count_at = pos_;
    const std::uint32_t count = get<std::uint32_t>("delayed-load count");
    // One entry per leaf, and a leaf takes at least 64 bytes of the file.
    if (count > size_ / 64) fail(count_at, entry + ": " + std::to_string(count) + " leaves do not fit the file");
    auto part = [&](std::uint32_t bytes, std::uint64_t raw_bytes) {
      if (bytes > 0) {
        // Blosc pads what it compresses to at least 128 bytes here
        // (points/StreamCompression), and the reader sizes its buffer from
        // the chunk's header: bounded, not exact.
        blosc_header(bytes, std::max<std::uint64_t>(raw_bytes, kBloscPadBytes), entry, /*is_exact=*/false);
        skip(bytes, "delayed-load data");
      } else {
        skip(raw_bytes, "delayed-load data");
      }
    };
    part(get<std::uint32_t>("delayed-load mask bytes"), count * std::uint64_t{1});
    const std::uint32_t sizes_bytes = get<std::uint32_t>("delayed-load size bytes");
    if (sizes_bytes != 0xFFFFFFFFu) part(sizes_bytes, count * std::uint64_t{8});
    if (pos_ > end) fail(count_at, entry + ": its parts take more than its " + std::to_string(size) + " bytes");
    pos_ = end;
  }

  // The 16-byte header at pos_ of a Blosc chunk of `chunk` bytes, which must
  // decompress to `expected` bytes: blosc_decompress_ctx trusts it.
  // (`is_exact` false: at most `expected` bytes.)
  void blosc_header(std::uint64_t chunk, std::uint64_t expected, const std::string& what, bool is_exact = true) const {
    if (chunk < kBloscHeaderBytes)
      fail(pos_, what + ": Blosc chunk of " + std::to_string(chunk) + " bytes, shorter than its header");
    need(chunk, "Blosc chunk");
    std::uint32_t nbytes = 0, cbytes = 0;
    std::memcpy(&nbytes, data_ + pos_ + 4, 4);
    std::memcpy(&cbytes, data_ + pos_ + 12, 4);
    const std::uint8_t flags = data_[pos_ + 2];
    if (is_exact ? nbytes != expected : nbytes > expected)
      fail(pos_, what + ": Blosc chunk holds " + std::to_string(nbytes) + " bytes, expected " +
                     (is_exact ? "" : "at most ") + std::to_string(expected));
    if (cbytes != chunk)
      fail(pos_, what + ": Blosc chunk says " + std::to_string(cbytes) + " bytes, stored as " + std::to_string(chunk));
    if ((flags & kBloscMemcpyed) && cbytes != nbytes + kBloscHeaderBytes)
      fail(pos_, what + ": Blosc copied chunk of " + std::to_string(cbytes) + " bytes for " + std::to_string(nbytes));
  }

  GridRecord grid(bool has_offsets) {
    GridRecord g;
    g.descriptor_at = pos_;
    where_.clear();
    const std::string unique = string("grid name");
    g.name = unique.substr(0, unique.find(kUniqueSeparator));
    where_ = "grid \"" + g.name + "\": ";
    g.type = string("grid type");
    if (g.type.size() > kHalfSuffix.size() && g.type.ends_with(kHalfSuffix)) {
      g.is_half = true;
      g.type.resize(g.type.size() - kHalfSuffix.size());
    }
    g.is_instance = !string("instance parent name").empty();
    const std::uint64_t offsets_at = pos_;
    const auto grid_pos = get<std::int64_t>("grid offset");
    const auto block_pos = get<std::int64_t>("block offset");
    const auto end_pos = get<std::int64_t>("end offset");
    if (has_offsets) {
      if (grid_pos != static_cast<std::int64_t>(pos_) || end_pos < grid_pos)
        fail(offsets_at, "offsets " + std::to_string(grid_pos) + " to " + std::to_string(end_pos) +
                             " do not frame a grid after its descriptor (at byte " + std::to_string(pos_) + ")");
      if (static_cast<std::uint64_t>(end_pos) > size_)
        fail(offsets_at, "truncated: the grid ends at byte " + std::to_string(end_pos) + ", the file has " +
                             std::to_string(size_) + " bytes");
      g.end_at = static_cast<std::uint64_t>(end_pos);
    }
    const ValueKind kind = value_kind(g.type);
    if (kind.bytes == 0) {
      if (!has_offsets) fail(offsets_at, "type " + g.type + " in a file without grid offsets: not supported");
      pos_ = g.end_at;  // never parsed: holefill reads only the types it checks
      return g;
    }
    g.is_checked = true;
    const std::uint32_t compression = get<std::uint32_t>("grid compression");
    meta_map("grid metadata", &g.grid_class);
    const std::uint64_t map_at = pos_;
    const std::string map = string("map type");
    const std::size_t bytes = map_bytes(map);
    if (bytes == 0) fail(map_at, "transform " + map + " not supported (holefill needs a linear one)");
    skip(bytes, "map");
    if (!g.is_instance) {
      const bool half = g.is_half && kind.half_bytes != 0;
      Tree tree{kind, half, compression};
      topology(tree);
      if (has_offsets && block_pos != static_cast<std::int64_t>(pos_))
        fail(pos_, "its values begin here, its descriptor says at byte " + std::to_string(block_pos));
      for (std::uint64_t leaf = 0; leaf < tree.leaves; ++leaf) {
        std::array<std::uint8_t, 64> mask{};
        need(mask.size(), "leaf mask");
        std::memcpy(mask.data(), data_ + pos_, mask.size());
        pos_ += mask.size();
        values(tree, 512, mask, "leaf values");
      }
      g.tree_bytes = tree.memory_bytes();
    }
    if (has_offsets && pos_ != g.end_at)
      fail(pos_, "ends here, its descriptor says at byte " + std::to_string(g.end_at));
    g.end_at = pos_;
    return g;
  }

  struct Tree {
    ValueKind kind;
    bool half = false;
    std::uint32_t compression = 0;
    std::uint64_t upper = 0, lower = 0, leaves = 0;  // InternalNode<5>, InternalNode<4>, LeafNode counts
    std::uint64_t memory_bytes() const {
      return upper * (32768 * kind.node_union_bytes + 2 * 4096 + 64) +
             lower * (4096 * kind.node_union_bytes + 2 * 512 + 64) + leaves * (512 * kind.bytes + 64 + 64);
    }
  };

  // Tree::readTopology and RootNode::readTopology (current format).
  void topology(Tree& tree) {
    // Always 1 since OpenVDB 3; other counts only make it print a warning.
    const std::uint64_t buffers_at = pos_;
    if (const std::int32_t buffers = get<std::int32_t>("buffer count"); buffers != 1)
      fail(buffers_at, "buffer count " + std::to_string(buffers) + ", expected 1");
    skip(tree.kind.bytes, "background");
    const std::uint64_t counts_at = pos_;
    const std::uint32_t tiles = get<std::uint32_t>("tile count");
    const std::uint32_t children = get<std::uint32_t>("child count");
    const std::uint64_t tile_bytes = 12 + tree.kind.bytes + 1;
    if (tiles > remaining() / tile_bytes || children > remaining() / (12 + 2 * 4096))
      fail(counts_at,
           std::to_string(tiles) + " tiles and " + std::to_string(children) + " child nodes do not fit the file");
    std::set<std::tuple<std::int32_t, std::int32_t, std::int32_t>> keys;
    auto origin = [&](const char* what) {
      const std::uint64_t at = pos_;
      std::array<std::int32_t, 3> c{};
      for (std::int32_t& v : c) v = get<std::int32_t>(what);
      for (const std::int32_t v : c)
        if (v % kRootChildDim != 0)
          fail(at, std::string(what) + " (" + std::to_string(c[0]) + ", " + std::to_string(c[1]) + ", " +
                       std::to_string(c[2]) + ") is not a multiple of 4096");
      if (!keys.insert({c[0], c[1], c[2]}).second)
        fail(at, std::string(what) + " (" + std::to_string(c[0]) + ", " + std::to_string(c[1]) + ", " +
                     std::to_string(c[2]) + ") appears twice");
    };
    for (std::uint32_t i = 0; i < tiles; ++i) {
      origin("root tile origin");
      skip(tree.kind.bytes, "root tile value");
      const std::uint64_t at = pos_;
      if (get<std::uint8_t>("root tile state") > 1) fail(at, "root tile state is not a bool");
    }
    for (std::uint32_t i = 0; i < children; ++i) {
      origin("root child origin");
      internal(tree, 5);
    }
  }

  // InternalNode::readTopology (format >= 222): child and value masks, all
  // 8^log2 values compressed, then the children.
  void internal(Tree& tree, int log2) {
    (log2 == 5 ? tree.upper : tree.lower) += 1;
    const std::size_t values_count = std::size_t{1} << (3 * log2);
    const std::size_t mask_bytes = values_count / 8;
    need(2 * mask_bytes, "node masks");
    const std::uint8_t* child_mask = data_ + pos_;
    const std::uint8_t* value_mask = data_ + pos_ + mask_bytes;
    for (std::size_t i = 0; i < mask_bytes; ++i)
      if (child_mask[i] & value_mask[i])
        fail(pos_ + mask_bytes + i, "node has a child and an active tile in one place");
    pos_ += 2 * mask_bytes;
    values(tree, values_count, std::span(value_mask, mask_bytes), "node values");
    std::uint64_t child_count = 0;
    for (std::size_t i = 0; i < mask_bytes; ++i)
      child_count += static_cast<std::uint64_t>(std::popcount(child_mask[i]));
    for (std::uint64_t i = 0; i < child_count; ++i) {
      if (log2 == 5) {
        internal(tree, 4);
      } else {
        skip(64, "leaf mask");  // LeafNode::readTopology
        ++tree.leaves;
      }
    }
  }

  // io::readCompressedValues: what it reads for `count` values under `mask`.
  void values(const Tree& tree, std::size_t count, std::span<const std::uint8_t> mask, const char* what) {
    const std::int8_t meta = get<std::int8_t>("value chunk flag");
    if (meta == kNoMaskAndOneInactiveVal || meta == kMaskAndOneInactiveVal || meta == kMaskAndTwoInactiveVals)
      skip(tree.kind.bytes, "inactive value");
    if (meta == kMaskAndTwoInactiveVals) skip(tree.kind.bytes, "inactive value");
    if (meta == kMaskAndNoInactiveVals || meta == kMaskAndOneInactiveVal || meta == kMaskAndTwoInactiveVals)
      skip(mask.size(), "selection mask");
    std::uint64_t stored = count;
    if ((tree.compression & kActiveMask) && meta != kNoMaskAndAllVals) {
      stored = 0;
      for (const std::uint8_t b : mask) stored += static_cast<std::uint64_t>(std::popcount(b));
    }
    if (tree.half && stored == 0) return;  // HalfReader reads nothing for no values
    const std::uint64_t bytes = stored * (tree.half ? tree.kind.half_bytes : tree.kind.bytes);
    if (!(tree.compression & (kBlosc | kZip))) {
      skip(bytes, what);
      return;
    }
    const std::uint64_t size_at = pos_;
    const std::int64_t n = get<std::int64_t>("chunk size");
    if (n <= 0) {
      // The chunk is stored raw: OpenVDB 10 reads -n bytes into a buffer of
      // `bytes` before it compares the two.
      const std::uint64_t raw = n == INT64_MIN ? std::uint64_t{1} << 63 : static_cast<std::uint64_t>(-n);
      if (raw != bytes)
        fail(size_at,
             std::string(what) + ": raw chunk of " + std::to_string(raw) + " bytes, expected " + std::to_string(bytes));
      skip(bytes, what);
      return;
    }
    if (tree.compression & kBlosc) blosc_header(static_cast<std::uint64_t>(n), bytes, what);
    skip(static_cast<std::uint64_t>(n), what);
  }

  const std::uint8_t* data_;
  std::uint64_t size_;
  std::uint64_t pos_ = 0;
  std::string_view name_;
  std::uint32_t version_ = 0;
  std::string where_;  // "grid \"state\": " while inside a grid
};

}  // namespace

std::vector<GridRecord> scan_vdb(std::span<const char> bytes, std::string_view name) {
  return Scanner(bytes, name).scan();
}

}  // namespace holefill::vdb::detail
