// holefill results-table: the results table of docs/results.md, from the
// JSON objects that `holefill reconstruct --json --evaluate` printed.
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli.h"

namespace holefill {
namespace {

struct Args {
  std::vector<std::string> inputs;
  std::string output;
  std::string title = "Results";
  std::string preamble;
};

nlohmann::json read_json(const std::string& path) {
  const std::vector<char> bytes = read_file_bytes(path);
  try {
    return nlohmann::json::parse(bytes.begin(), bytes.end());
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path + ": not JSON: " + e.what());
  }
}

std::string number_or_na(const nlohmann::json& v) { return v.is_null() ? "n/a" : v.dump(); }

// A field that must be there; InputError naming the file and the key.
const nlohmann::json& field(const nlohmann::json& j, const std::string& path, const char* key) {
  if (!j.contains(key)) throw InputError(path + ": missing key '" + key + "'");
  return j.at(key);
}

const bool kRegistered = cli::register_command(
    {"results-table", "Markdown table of reconstruct --json --evaluate outputs", [](CLI::App& app) -> cli::RunFn {
       auto args = std::make_shared<Args>();
       app.add_option("JSON", args->inputs, "outputs of holefill reconstruct --json --evaluate")->required();
       app.add_option("-o,--output", args->output, "the Markdown file to write")->required();
       app.add_option("--title", args->title, "heading of the file");
       app.add_option("--preamble", args->preamble, "a Markdown file whose text goes under the heading");
       return [args] {
         std::ostringstream md;
         md << "# " << args->title << "\n\n";
         if (!args->preamble.empty()) {
           const auto text = read_file_bytes(args->preamble);
           md << std::string(text.begin(), text.end()) << "\n";
         }
         md << "| model | voxel | ops | fill | vertices | faces | components | boundary loops | genus | "
               "largest comp. genus | handle repairs tried / removed by cut / by fill / genus kept | time (s) | "
               "peak memory (MB) | scan→mesh mean / p90 / p99 (mm) | invented area | picture |\n";
         md << "|---|---|---|---|--:|--:|--:|--:|--:|--:|--:|--:|--:|---|--:|---|\n";
         const auto base = std::filesystem::absolute(args->output).parent_path();
         for (const std::string& path : args->inputs) {
           const nlohmann::json j = read_json(path);
           const auto& topo = field(j, path, "topology");
           const auto& sec = field(j, path, "seconds");
           std::string fidelity = "-", invented = "-";
           if (j.contains("scan_to_mesh_m")) {
             const auto& d = j["scan_to_mesh_m"];
             fidelity = fmt::format("{:.3f} / {:.3f} / {:.3f}", d["mean"].get<double>() * 1e3,
                                    d["p90"].get<double>() * 1e3, d["p99"].get<double>() * 1e3);
           }
           if (j.contains("invented"))
             invented = fmt::format("{:.1f} %", j["invented"]["fraction"].get<double>() * 100);
           // The handle stage runs after the cut only; elsewhere every handle is kept.
           std::string handles = "- / - / - / " + number_or_na(topo["genus"]);
           if (j.contains("handles")) {
             const auto& h = j["handles"];
             handles = fmt::format("{} / {} / {} / {}", h["candidate_sites"].dump(), h["removed_by_cut"].dump(),
                                   h["removed_by_fill"].dump(), number_or_na(topo["genus"]));
           }
           std::string fill = j.value("fill", "?");
           if (fill == "cut" && !j.contains("handles")) fill = "cut, handles kept";
           std::string picture = "-";
           const std::string pic = j.value("picture", "");
           if (!pic.empty()) {
             const auto rel = std::filesystem::relative(std::filesystem::absolute(pic), base).string();
             picture = fmt::format("<img src=\"{}\" width=\"160\">", rel);
           }
           const std::string model = std::filesystem::path(field(j, path, "conf").get<std::string>()).stem().string();
           md << fmt::format(
               "| {} | {:.2f} mm | {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.1f} | {:.0f} | {} | {} | {} |\n",
               model, field(j, path, "voxel_m").get<double>() * 1e3, j.value("recipe", "?"), fill,
               field(topo, path, "vertices").dump(), topo["faces"].dump(), topo["components"].dump(),
               topo["boundary_loops"].dump(), number_or_na(topo["genus"]),
               number_or_na(topo["largest_component_genus"]), handles, field(sec, path, "total").get<double>(),
               field(j, path, "peak_rss_mb").get<double>(), fidelity, invented, picture);
         }
         const std::string text = md.str();
         write_file_atomically(args->output, [&](std::ostream& out) { out << text; });
         std::cout << "wrote " << args->output << " (" << args->inputs.size() << " rows)\n";
         return 0;
       };
     }});

}  // namespace
}  // namespace holefill
