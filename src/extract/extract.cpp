#include "extract/extract.h"

#include <limits>
#include <string>
#include <vector>

#include "mesh/mesh.h"

namespace holefill::extract {

namespace {

constexpr float kNoData = std::numeric_limits<float>::quiet_NaN();

// Streams the volume to marching cubes one decoded scanline at a time. The
// contouring asks each row a bounded number of times from several threads;
// each thread decodes into its own buffer, and a constant line (the common
// case away from the surface) is filled from its single run without decoding.
class VolumeSampler final : public mesh::ScalarSampler {
 public:
  VolumeSampler(const volume::Volume& volume, Fill fill) : volume_(volume), fill_(fill) {}

  Dims dims() const override { return volume_.dims(); }

  void sample_row(int y, int z, std::span<float> out) const override {
    volume::Element constant;
    if (volume_.line_is_constant(y, z, &constant)) {
      const float value = sample_value(constant, fill_);
      for (float& v : out) v = value;
      return;
    }
    thread_local std::vector<volume::Element> line;
    line.resize(static_cast<std::size_t>(volume_.dims().x));
    volume_.read_line(y, z, line);
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = sample_value(line[i], fill_);
  }

 private:
  const volume::Volume& volume_;
  Fill fill_;
};

}  // namespace

Fill parse_fill(std::string_view text, std::string_view option) {
  if (text == "none") return Fill::kNone;
  if (text == "vrip") return Fill::kVrip;
  throw InputError(std::string(option) + ": '" + std::string(text) + "' is not one of none, vrip");
}

float sample_value(const volume::Element& element, Fill fill) {
  switch (element.state) {
    case volume::State::kSeen: return element.distance_voxels();
    case volume::State::kEmpty: return fill == Fill::kVrip ? kHoleFillDistanceVoxels : kNoData;
    case volume::State::kUnseen: return fill == Fill::kVrip ? -kHoleFillDistanceVoxels : kNoData;
  }
  return kNoData;
}

Mesh extract_mesh(const volume::Volume& volume, const ExtractOptions& opts) {
  if (opts.threads < 0) throw InputError("extract: threads " + std::to_string(opts.threads) + " is negative");
  const VolumeSampler sampler(volume, opts.fill);
  const auto origin = volume.origin_m();
  mesh::MarchingCubesOptions mc;
  mc.iso = 0.0f;
  mc.origin = {static_cast<float>(origin[0]), static_cast<float>(origin[1]), static_cast<float>(origin[2])};
  mc.voxel_size = static_cast<float>(volume.voxel_size_m());
  mc.threads = opts.threads;
  mc.progress = opts.progress;
  return mesh::marching_cubes(sampler, mc);
}

}  // namespace holefill::extract
