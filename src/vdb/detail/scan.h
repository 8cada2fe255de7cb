#pragma once
// Internal to holefill::vdb: a walk over the bytes of a .vdb that checks,
// before OpenVDB parses anything, every size and count its reader would
// trust. OpenVDB 10's reader reads a chunk marked uncompressed into a
// buffer sized by the tree before comparing the two sizes (a heap overflow
// on a damaged size field), frees child pointers it never set when a read
// throws halfway through a node, and allocates and loops on counts as
// read. So the walk mirrors, byte for byte, what io::Archive::readGrid
// consumes for the three tree types holefill reads (float, int32 and vec3s,
// 5-4-3): header, metadata (every value's size against its type), the
// transform (linear maps only), the root's tiles and children (aligned,
// unique), each node's masks and compressed values (each chunk's size
// against the size its mask implies, Blosc headers against the chunk), and
// each leaf's buffer. Grids of other types are only located, by their
// offsets; a file without offsets may hold no other types.
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace holefill::vdb::detail {

// Tree types walked in full.
inline constexpr std::string_view kFloatTree = "Tree_float_5_4_3";
inline constexpr std::string_view kInt32Tree = "Tree_int32_5_4_3";
inline constexpr std::string_view kVec3sTree = "Tree_vec3s_5_4_3";

struct GridRecord {
  std::string name;                 // as GridDescriptor::gridName(): the unique name without its "[N]"
  std::string type;                 // the tree type, without "_HalfFloat"
  std::string grid_class;           // metadata "class" ("level set", "fog volume"), or empty
  bool is_half = false;             // stored as half floats ("_HalfFloat")
  bool is_instance = false;         // shares another grid's tree (none of its own)
  bool is_checked = false;          // of a type walked in full, so OpenVDB may read it
  std::uint64_t descriptor_at = 0;  // byte offset of its descriptor
  std::uint64_t end_at = 0;         // byte offset just past the grid
  std::uint64_t tree_bytes = 0;     // memory its tree takes once read, estimated
};

// The grids of the .vdb in `bytes`, in file order. InputError "NAME: byte N:
// WHAT" for anything OpenVDB could not read safely or at all: not a VDB
// file, a format version outside [222, 224] (OpenVDB 3 to 10 and later),
// a truncated structure, a size or count that does not fit the file, a
// metadata value whose size is not its type's, an unsupported map type, a
// chunk whose size does not match its mask, misaligned or repeated nodes,
// a grid that does not end where its descriptor says.
std::vector<GridRecord> scan_vdb(std::span<const char> bytes, std::string_view name);

}  // namespace holefill::vdb::detail
