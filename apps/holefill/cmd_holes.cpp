// holefill holes: the holes a fill closed, each with its box, area and rim.
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli.h"
#include "fill/fill.h"
#include "volume/volume.h"

namespace holefill {
namespace {

struct HolesArgs {
  std::string input;
  bool filled = false;
  bool json = false;
  double min_area_mm2 = 0;
  cli::MemoryLimit memory;  // --max-memory
};

const bool kRegistered = cli::register_command(
    {"holes", "The holes the fill closes: box (voxels and mm), centre, area, rim and surface voxels",
     [](CLI::App& app) -> cli::RunFn {
       auto args = std::make_shared<HolesArgs>();
       app.add_option("VOL", args->input, "a merged volume (.hfv or VRIP's .vri; the default cut fill runs first)")
           ->required();
       app.add_flag("--filled", args->filled,
                    "the volume is already filled (implied for one that reconstruct --keep-volume wrote)");
       app.add_option("--min-area", args->min_area_mm2, "list only holes of at least this area, mm^2")
           ->capture_default_str();
       app.add_flag("--json", args->json, "print one JSON object instead of the table");
       args->memory.add_to(app);
       return [args] {
         if (!(args->min_area_mm2 >= 0)) throw InputError(fmt::format("--min-area: {} < 0", args->min_area_mm2));
         volume::Volume vol = volume::read_volume(args->input);
         // A volume that records what was UNSEEN before its fill is filled.
         const bool filled = args->filled || vol.evidence().unseen_before_fill.has_value();
         if (!filled) cli::check_fill_memory(vol, args->memory, "holes");
         if (!filled) fill::fill_mincut(vol, {.progress = cli::terminal_progress()});
         const std::vector<fill::Hole> all = fill::find_holes(vol);
         std::vector<fill::Hole> holes;
         for (const fill::Hole& h : all)
           if (h.area_m2 * 1e6 >= args->min_area_mm2) holes.push_back(h);
         if (args->json) {
           nlohmann::json list = nlohmann::json::array();
           for (const fill::Hole& h : holes)
             list.push_back({{"id", h.id},
                             {"box_voxels", {h.box.x0, h.box.x1, h.box.y0, h.box.y1, h.box.z0, h.box.z1}},
                             {"box_mm",
                              {h.box_m[0].x * 1e3, h.box_m[0].y * 1e3, h.box_m[0].z * 1e3, h.box_m[1].x * 1e3,
                               h.box_m[1].y * 1e3, h.box_m[1].z * 1e3}},
                             {"center_mm", {h.center_m.x * 1e3, h.center_m.y * 1e3, h.center_m.z * 1e3}},
                             {"voxels", h.voxels},
                             {"faces", h.faces},
                             {"area_mm2", h.area_m2 * 1e6},
                             {"rim_voxels", h.rim_voxels}});
           std::cout << nlohmann::json{{"holes", list}, {"all", all.size()}}.dump(2) << "\n";
           return 0;
         }
         std::printf("%zu hole(s)", all.size());
         if (holes.size() != all.size()) std::printf(", %zu of at least %g mm^2", holes.size(), args->min_area_mm2);
         std::printf("\n%4s %-34s %-30s %10s %8s %8s\n", "id", "box (voxels)", "centre (mm)", "area mm2", "rim vox",
                     "voxels");
         for (const fill::Hole& h : holes) {
           const std::string box =
               fmt::format("{}:{},{}:{},{}:{}", h.box.x0, h.box.x1, h.box.y0, h.box.y1, h.box.z0, h.box.z1);
           const std::string center =
               fmt::format("{:.1f}, {:.1f}, {:.1f}", h.center_m.x * 1e3, h.center_m.y * 1e3, h.center_m.z * 1e3);
           std::printf("%4d %-34s %-30s %10.1f %8lld %8lld%s\n", h.id, box.c_str(), center.c_str(), h.area_m2 * 1e6,
                       static_cast<long long>(h.rim_voxels), static_cast<long long>(h.voxels),
                       h.rim_voxels == 0 ? "  (detached)" : "");
         }
         return 0;
       };
     }});

}  // namespace
}  // namespace holefill
