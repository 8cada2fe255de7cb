#pragma once
// holefill::volume: the three-state run-length-encoded volume of DESIGN.md.
//
// Every voxel is EMPTY (carved along a line of sight), UNSEEN (never
// observed) or SEEN (within the ramp of an observed surface: a signed
// distance, a weight and a normal). Scanlines run along x; each is a list of
// runs, either constant (one element for many voxels, a few bytes whatever
// the length) or varying (one element per voxel). Lines are independent, so
// different lines may be read and written from different threads at once.
//
// Frames: voxel index (i, j, k) has its centre at origin_m + voxel_size_m *
// (i, j, k) in world metres. Distances are in voxel units, positive outside
// (toward the scanner).
#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/core.h"

namespace holefill::volume {

enum class State : std::uint8_t { kEmpty = 0, kUnseen = 1, kSeen = 2 };

// Quantisation of a stored element (8 bytes in all).
inline constexpr float kDistanceUnitsPerVoxel = 1024.0f;  // int16: +-32 voxels
inline constexpr float kWeightUnitsPerOne = 256.0f;       // uint16: 0 .. 255.996
inline constexpr float kNormalUnits = 127.0f;             // int8 per component

// One voxel as stored. Only SEEN voxels carry meaningful distance, weight
// and normal; EMPTY and UNSEEN elements have them zero. A zero normal means
// "no normal". A SEEN voxel of weight 0 holds a distance derived by the fill
// (ops::diffuse), not observed: it counts as SEEN for extraction and the
// cut, and as the weakest evidence everywhere else.
struct Element {
  State state = State::kUnseen;
  std::array<std::int8_t, 3> normal_q{0, 0, 0};
  std::int16_t distance_q = 0;
  std::uint16_t weight_q = 0;

  float distance_voxels() const { return distance_q / kDistanceUnitsPerVoxel; }
  float weight() const { return weight_q / kWeightUnitsPerOne; }
  Vec3f normal() const { return {normal_q[0] / kNormalUnits, normal_q[1] / kNormalUnits, normal_q[2] / kNormalUnits}; }
  bool has_normal() const { return normal_q[0] != 0 || normal_q[1] != 0 || normal_q[2] != 0; }

  static Element empty() { return {State::kEmpty, {0, 0, 0}, 0, 0}; }
  static Element unseen() { return {State::kUnseen, {0, 0, 0}, 0, 0}; }
  // A SEEN element; distance is clamped to the storable range, weight to
  // [0, 255.99], the normal is normalized and quantised (zero stays zero).
  // Each value is rounded to the nearest step. Throws NumericError if any
  // argument is NaN or the normal is not finite.
  static Element seen(float distance_voxels, float weight, Vec3f normal);

  friend bool operator==(const Element&, const Element&) = default;
};
static_assert(sizeof(Element) == 8);

// Whether the voxel is inside the surface that extraction with the VRIP
// rule contours (extract::Fill::kVrip: UNSEEN inside, EMPTY outside, SEEN by
// the sign of its distance, 0 being outside): the side of a filled volume's
// voxels for every stage that must agree with the extracted mesh.
inline bool inside_when_filled(const Element& e) {
  return e.state == State::kUnseen || (e.state == State::kSeen && e.distance_q < 0);
}

// Where a voxel lies relative to the observed surface, as the minimum cut
// sees it: carved, never observed, SEEN in front of the surface (distance
// > 0), or SEEN on or behind it.
enum class Side : std::uint8_t { kEmpty, kUnseen, kFront, kBehind };
struct SideRun {
  std::int32_t begin = 0;  // first voxel; the run ends where the next begins
  Side side = Side::kEmpty;
};

// Largest extent of a volume along any axis, in voxels.
inline constexpr int kMaxDimension = 1 << 16;

// Bit of `state` in a state mask (EncodedLine::state_mask()).
constexpr std::uint8_t state_bit(State state) { return static_cast<std::uint8_t>(1u << static_cast<unsigned>(state)); }

// One run-length-encoded scanline (the in-memory encoding of
// docs/hfv-format.md): a sequence of runs, each a one-byte header (kind and
// length, longer lengths in a following LEB128 varint) and its payload:
// constant EMPTY and UNSEEN runs have none, a constant SEEN run one 7-byte
// element body, a varying run (SEEN voxels only) one body per voxel. So a
// constant run costs 1 to 6 bytes whatever its length and a SEEN voxel at
// most 8. Encodings are canonical: equal lines have equal bytes. Lines of
// up to 8 bytes are held inline (no heap allocation). A value type; an
// EncodedLine is only ever built by encode() or by Volume, so it is valid.
class EncodedLine {
 public:
  EncodedLine() = default;  // zero voxels
  EncodedLine(const EncodedLine& other);
  EncodedLine(EncodedLine&& other) noexcept;
  EncodedLine& operator=(const EncodedLine& other);
  EncodedLine& operator=(EncodedLine&& other) noexcept;
  ~EncodedLine();

  // The encoding of `voxels` (at least one). EMPTY and UNSEEN elements are
  // stored as Element::empty() / Element::unseen() (their other fields are
  // dropped); InputError naming the index for a state that is not one of
  // the three, or more than kMaxDimension voxels.
  static EncodedLine encode(std::span<const Element> voxels);
  // `count` voxels equal to `element` (building lines from run-length data).
  struct Run {
    Element element;
    std::uint32_t count = 0;
  };
  // The encoding of the voxels the runs spell out in order, equal to
  // encode() of those voxels expanded, at a cost of O(runs) whatever their
  // lengths. InputError as encode(), and for a run of count 0.
  static EncodedLine encode(std::span<const Run> runs);
  // Decodes into out[0 .. voxel_count()); out must be at least that long.
  void decode(std::span<Element> out) const;
  // Decodes only the states into out[0 .. voxel_count()): reads run headers,
  // skips the element bodies.
  void decode_states(std::span<State> out) const;

  // Decodes the states into states[0 .. voxel_count()) and only the SEEN
  // elements into `seen` (entries of other voxels are left as they were),
  // and replaces `seen_spans` with the [begin, end) x-ranges of the SEEN
  // runs, in order. For sweeps that read SEEN elements only: cost is
  // O(runs + SEEN voxels) plus a byte fill of the states.
  void decode_seen(std::span<State> states, std::span<Element> seen, std::vector<std::array<int, 2>>& seen_spans) const;

  // Appends to `out` the maximal runs of voxels on one Side, in order.
  // O(runs + voxels of varying SEEN runs): no element is decoded.
  void side_runs(std::vector<SideRun>& out) const;

  // The element of voxel x (0 <= x < voxel_count(), asserted): O(runs),
  // headers only up to x, so a slice across lines needs no full decodes.
  Element at(int x) const;

  // Sum of the run lengths. O(runs).
  int voxel_count() const;
  // Number of runs. O(runs).
  int run_count() const;
  // OR of state_bit() over the states that occur. O(runs), headers only.
  std::uint8_t state_mask() const;
  // True if the line is one constant run; then *value (if not null) is its
  // element. O(1): reads the first run header.
  bool is_constant(Element* value) const;

  // The encoded bytes.
  std::span<const std::uint8_t> bytes() const { return {data(), size_}; }
  // Bytes held: this object plus its heap buffer.
  std::size_t memory_bytes() const { return sizeof(EncodedLine) + capacity_; }

  friend bool operator==(const EncodedLine& a, const EncodedLine& b);

 private:
  static constexpr std::uint32_t kInlineBytes = 8;
  const std::uint8_t* data() const { return capacity_ ? heap_ : inline_; }
  void assign(std::span<const std::uint8_t> bytes);
  friend class Volume;

  std::uint32_t size_ = 0;      // encoded bytes
  std::uint32_t capacity_ = 0;  // heap bytes; 0 = inline_
  union {
    std::uint8_t inline_[kInlineBytes] = {};
    std::uint8_t* heap_;
  };
};

// Voxel sizes a volume may have, metres: a micrometre to a kilometre.
inline constexpr double kMinVoxelSizeM = 1e-6, kMaxVoxelSizeM = 1e3;
// How far from the world's origin a volume may reach, in its own voxels:
// mesh vertices are single-precision floats, which resolve a 64th of a
// voxel up to 2^18 voxels from 0.
inline constexpr double kMaxReachVoxels = 1 << 18;

// What makes a grid unfit for a volume, in words ("voxel size 1e-300 m not
// in [1e-06, 1000] m"), or empty if nothing does: a dimension outside
// [1, kMaxDimension], a voxel size outside [kMinVoxelSizeM,
// kMaxVoxelSizeM] (or not finite), or an origin not finite or farther than
// kMaxReachVoxels from 0 (with the grid's extent). Readers prefix the file.
std::string grid_problem(Dims dims, double voxel_size_m, std::array<double, 3> origin_m);

struct Evidence;

class Volume {
 public:
  // A volume of `dims` voxels, every voxel set to `fill`. InputError with
  // grid_problem()'s words for a grid unfit for a volume.
  Volume(Dims dims, double voxel_size_m, std::array<double, 3> origin_m, Element fill = Element::unseen());

  Dims dims() const { return dims_; }
  double voxel_size_m() const { return voxel_size_m_; }
  std::array<double, 3> origin_m() const { return origin_m_; }

  // Decodes line (y, z) into out[0 .. dims().x).
  void read_line(int y, int z, std::span<Element> out) const;
  // Replaces line (y, z) with the run-length encoding of in[0 .. dims().x).
  // EMPTY and UNSEEN elements are stored canonically (see EncodedLine).
  void write_line(int y, int z, std::span<const Element> in);
  // True if line (y, z) is a single constant run; then *value is its element.
  bool line_is_constant(int y, int z, Element* value) const;
  // (All line accessors throw InputError for (y, z) outside the volume or a
  // span shorter than dims().x. Different lines may be read and written from
  // different threads at once; one line is not synchronised.)

  // The encoded line (y, z), valid until that line is next written.
  const EncodedLine& encoded_line(int y, int z) const;
  // Swaps line (y, z) with `line`, which must hold dims().x voxels
  // (InputError otherwise): afterwards `line` holds the old line. O(runs);
  // this is how sweeps commit their results and undo them.
  void exchange_line(int y, int z, EncodedLine& line);

  // Bytes held in memory by the encoded lines and their index (not the
  // evidence).
  std::size_t memory_bytes() const;

  // What the scans said of the voxels beyond their states (Evidence below),
  // or an Evidence with no mask when that is not known (a volume not made by
  // a merge, a version 1 file). Copies of a volume share it (it is
  // immutable); operators and fills leave it as it is, since it records the
  // observations, not the current states. O(1).
  const Evidence& evidence() const;
  // Replaces the evidence. InputError if a mask's dims differ from the
  // volume's, a mask holds a SEEN voxel, or scan_disagreement_m or
  // scan_spacing_m is not in [0, 1) m.
  void set_evidence(Evidence evidence);

 private:
  std::size_t line_index(int y, int z) const;
  Dims dims_;
  double voxel_size_m_;
  std::array<double, 3> origin_m_;
  std::vector<EncodedLine> lines_;            // one encoded line per (y, z), index y + dims_.y * z
  std::shared_ptr<const Evidence> evidence_;  // null = no mask
};

// Masks of a volume's grid that the handle stage and the caps read, each
// UNSEEN where its property holds and EMPTY elsewhere (a few bytes a line).
// Saved in .hfv files from version 2 (docs/hfv-format.md).
struct Evidence {
  // Weak evidence (merge::MergeResult::weak_evidence): EMPTY voxels carved
  // by one scan grazing its surface, SEEN voxels whose scans disagree about
  // their side. The handle stage may flip these (handles::EvidenceRule).
  std::optional<Volume> weak{};
  // The voxels that were UNSEEN before the volume was filled
  // (handles::unseen_mask of the volume before its cut): set on a filled
  // volume, e.g. reconstruct's kept volume, whose UNSEEN voxels then say
  // only "inside". A volume that has it is filled.
  std::optional<Volume> unseen_before_fill{};
  // How far apart the scans put one surface: the median point-to-plane
  // residual between overlapping scans after alignment (align.h), metres;
  // 0 = not measured. A SEEN voxel whose surface passes closer than this
  // is on a side the scans do not agree on (handles::evidence_rule_for).
  double scan_disagreement_m = 0;
  // The scans' sample spacing (the median of their grid spacings), metres;
  // 0 = not known. No scan resolves a tunnel narrower than this.
  double scan_spacing_m = 0;
  bool empty() const { return !weak && !unseen_before_fill && scan_disagreement_m == 0 && scan_spacing_m == 0; }
};

// `volume` with `low` and `high` voxels of `pad` added before and after its
// grid along each axis, the origin moved so that every voxel keeps its world
// position. Its evidence grows with it: the weak-evidence mask by EMPTY
// (nothing weak), the unseen-before-fill mask by UNSEEN (never observed).
// InputError if the grown grid is unfit (grid_problem). O(lines + runs).
Volume grown_grid(const Volume& volume, std::array<int, 3> low, std::array<int, 3> high,
                  Element pad = Element::empty());

// Writes every voxel of `part` into `into`, part's voxel (0, 0, 0) at
// into's voxel `at` (how a campaign's bricks make one volume again); only
// part's planes z_first..z_last if given, so that several threads may paste
// different planes at once. Only the voxels: neither grid's origin nor
// evidence is read or changed. InputError if part does not fit inside into
// at `at`, or their voxel sizes differ. O(runs of the lines touched, and
// the SEEN voxels of their varying runs).
void paste(Volume& into, const Volume& part, std::array<int, 3> at, int z_first = 0, int z_last = -1);

// Counts of a volume, for `holefill info` and tests.
struct VolumeStats {
  std::int64_t empty = 0, unseen = 0, seen = 0;  // voxels by state
  std::int64_t runs = 0;                         // runs over all lines
  std::size_t memory_bytes = 0;                  // as Volume::memory_bytes()
};
VolumeStats volume_stats(const Volume& volume);

// The native .hfv file (documented in docs/hfv-format.md): read_volume
// throws InputError naming the file and the place for damaged, truncated or
// foreign files, IoError if it cannot be read; write_volume is atomic.
// Memory while reading is bounded by a small multiple of the file size.
// A path ending in .vri (any case) is read as VRIP's volume (read_vri,
// default options), so every command that takes a volume takes those too.
Volume read_volume(const std::filesystem::path& path);
void write_volume(const Volume& volume, const std::filesystem::path& path);

// VRIP's run-length volumes (.vri, as vripnew writes them; docs/formats.md).
// Big-endian: a 44-byte header (xdim ydim zdim axis flip int32, origin xyz
// and resolution float32, run-code bytes and element bytes int32), then
// ydim * zdim scanlines (z outer) of uint16 run codes (0xFFFF ends a line,
// the top bit marks a varying run, the low 15 bits are its length) each
// followed by its 4-byte elements (uint16 value, uint16 weight).
//
// Mapping: weight > 0 is SEEN with weight (weight & 0x7FFF) / 255 (VRIP
// sums confidence * 255; holefill sums confidence) and distance
// (0.5 - value / 65535) * ramp width, VRIP's linear ramp from value 0 in
// front of the surface to 65535 behind it; no normals. A weight with only
// the top bit (VRIP's "false data": set by hole filling, not observed) is
// SEEN of weight 0. Weight 0 is EMPTY where value < 32768 (carved: VRIP's
// carving drives the value to 0) and UNSEEN otherwise (VRIP's initial
// 65535). The origin is the world position of voxel (0,0,0), as in Volume.
//
// Only axis 2 and flip 0 (the layout VRIP writes files in) are accepted.
// InputError "FILE: byte N: ..." naming the offset at fault for a damaged
// header (dims not in [1, kMaxDimension], more scanlines than the file can
// hold, resolution or origin not finite, resolution <= 0, run-code bytes
// that do not match the scanlines, elements beyond the header's element
// bytes), a run past xdim, lengths that do not add up to xdim, a file that
// ends early or has bytes after the last scanline. Nothing large is
// allocated before the header was checked against the file size.
// vripnew's ramp at 0.5, 1 and 2 mm voxels is 6 voxels wide (0.003 m at
// 0.5 mm, measured on ../shared/data/vrip's bunny: the value changes by at
// most 65535 / 6 per voxel).
inline constexpr double kDefaultRampWidthVoxels = 6.0;
inline constexpr std::uint16_t kVriSurfaceValue = 32768;
struct VriOptions {
  double ramp_width_m = 0;  // full width of VRIP's value ramp, metres; 0 = kDefaultRampWidthVoxels voxels
};
Volume read_vri(const std::filesystem::path& path, const VriOptions& options = {});
// The same from bytes in memory; `name` is used in messages only.
Volume parse_vri(std::span<const char> bytes, std::string_view name, const VriOptions& options = {});
// Whether `path` ends in .vri (case-insensitive).
bool is_vri_path(const std::filesystem::path& path);

// Dense arrays of a volume's voxels, x fastest, then y, then z (voxel index
// x + dims.x * (y + dims.y * z)). Non-SEEN voxels have zero distance, weight
// and normal.
struct DenseArrays {
  std::vector<std::uint8_t> states;    // 0 EMPTY, 1 UNSEEN, 2 SEEN
  std::vector<float> distance_voxels;  // voxel units, positive outside
  std::vector<float> weight;           // >= 0
  std::vector<float> normals;          // three per voxel; zero = no normal
};
// The dequantised contents of `volume` (exactly the stored values).
DenseArrays to_dense(const Volume& volume);

// Raw interchange files (docs/hfv-format.md): dense little-endian arrays,
// x fastest, then y, then z. states: uint8 per voxel (0 EMPTY, 1 UNSEEN,
// 2 SEEN); distance, weight: float32 per voxel; normals: three float32 per
// voxel. Only the states file is required.
struct RawFiles {
  std::filesystem::path states;
  std::optional<std::filesystem::path> distance = {}, weight = {}, normals = {};
};
// Builds a volume from raw files. SEEN voxels take the given distance
// (voxel units, rounded to 1/1024, clamped to +-32), weight (rounded to
// 1/256, clamped to [0, 255.996]) and normal (each component clamped to
// [-1, 1] and rounded to 1/127, not re-normalised, so that export then
// import is exact); missing files give zeros. Values of other voxels are
// ignored. InputError naming the file for a size that does not match dims
// (expected vs actual bytes), a state other than 0, 1, 2 or a NaN value of
// a SEEN voxel (naming the voxel index); IoError if a file cannot be read.
Volume import_raw(const RawFiles& files, Dims dims, double voxel_size_m, std::array<double, 3> origin_m);
// Writes the files named in `files` from to_dense(volume), all together or
// none (an OutputBatch: a failure on any file leaves none of them).
void export_raw(const Volume& volume, const RawFiles& files);

}  // namespace holefill::volume
