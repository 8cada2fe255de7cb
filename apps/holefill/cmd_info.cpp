// holefill info: what a volume file holds.
#include <fmt/format.h>

#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "cli.h"
#include "volume/volume.h"

namespace holefill {
namespace {

struct InfoArgs {
  std::string volume;
  bool json = false;
};

const bool kRegistered = cli::register_command(
    {"info", "Dimensions, voxel counts by state, runs and bytes of a volume (.hfv)", [](CLI::App& app) -> cli::RunFn {
       auto args = std::make_shared<InfoArgs>();
       app.add_option("VOL", args->volume, "input volume (.hfv, or VRIP's .vri)")->required();
       app.add_flag("--json", args->json, "print one JSON object instead of text");
       return [args] {
         const volume::Volume vol = volume::read_volume(args->volume);
         const volume::VolumeStats stats = volume::volume_stats(vol);
         const Dims d = vol.dims();
         const auto origin = vol.origin_m();
         std::error_code ec;
         const auto file_bytes = std::filesystem::file_size(args->volume, ec);
         const double voxels = static_cast<double>(d.count());
         // The evidence masks a version 2 file carries (volume::Evidence), by
         // the voxels each marks.
         auto marked = [](const std::optional<volume::Volume>& mask) -> std::optional<std::int64_t> {
           if (!mask) return std::nullopt;
           return volume::volume_stats(*mask).unseen;
         };
         const auto weak = marked(vol.evidence().weak);
         const auto before_fill = marked(vol.evidence().unseen_before_fill);
         if (args->json) {
           const nlohmann::json j = {
               {"file", args->volume},
               {"dims", {d.x, d.y, d.z}},
               {"voxel_size_m", vol.voxel_size_m()},
               {"origin_m", {origin[0], origin[1], origin[2]}},
               {"voxels", {{"empty", stats.empty}, {"unseen", stats.unseen}, {"seen", stats.seen}}},
               {"runs", stats.runs},
               {"memory_bytes", stats.memory_bytes},
               {"file_bytes", ec ? 0 : file_bytes},
               {"evidence",
                {{"weak_voxels", weak ? nlohmann::json(*weak) : nlohmann::json()},
                 {"unseen_before_fill_voxels", before_fill ? nlohmann::json(*before_fill) : nlohmann::json()},
                 {"scan_disagreement_m", vol.evidence().scan_disagreement_m},
                 {"scan_spacing_m", vol.evidence().scan_spacing_m}}},
           };
           fmt::print("{}\n", j.dump(2));
           return 0;
         }
         auto share = [&](std::int64_t n) { return 100.0 * static_cast<double>(n) / voxels; };
         fmt::print("{}\n", args->volume);
         fmt::print("  dims        {} x {} x {} voxels ({} in all)\n", d.x, d.y, d.z, d.count());
         fmt::print("  voxel size  {} m\n", vol.voxel_size_m());
         fmt::print("  origin      {}, {}, {} m\n", origin[0], origin[1], origin[2]);
         fmt::print("  EMPTY       {} ({:.2f}%)\n", stats.empty, share(stats.empty));
         fmt::print("  UNSEEN      {} ({:.2f}%)\n", stats.unseen, share(stats.unseen));
         fmt::print("  SEEN        {} ({:.2f}%)\n", stats.seen, share(stats.seen));
         fmt::print("  runs        {} ({:.2f} per scanline)\n", stats.runs,
                    static_cast<double>(stats.runs) / (static_cast<double>(d.y) * d.z));
         fmt::print("  in memory   {} bytes ({:.3f} per voxel)\n", stats.memory_bytes,
                    static_cast<double>(stats.memory_bytes) / voxels);
         fmt::print("  on disk     {} bytes\n", ec ? 0 : file_bytes);
         std::string masks;
         if (weak) masks += fmt::format("weak-evidence mask ({} voxels)", *weak);
         if (before_fill)
           masks += fmt::format("{}unseen before the fill ({} voxels: a filled volume)", masks.empty() ? "" : ", ",
                                *before_fill);
         fmt::print("  evidence    {}\n",
                    masks.empty() ? "no masks (every carved voxel counts as strong evidence)" : masks);
         const volume::Evidence& e = vol.evidence();
         if (e.scan_disagreement_m > 0 || e.scan_spacing_m > 0)
           fmt::print("  scans       disagree by {:.4f} mm (median), sample spacing {:.4f} mm\n",
                      e.scan_disagreement_m * 1e3, e.scan_spacing_m * 1e3);
         return 0;
       };
     }});

}  // namespace
}  // namespace holefill
