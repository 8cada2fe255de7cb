// Recipes: "erode:2,dilate:2,expand".
#include <algorithm>
#include <charconv>
#include <string>

#include "ops/ops.h"

namespace holefill::ops {

namespace {

constexpr Operator kOperators[] = {Operator::kErode, Operator::kDilate, Operator::kExpand, Operator::kErodeAll,
                                   Operator::kDilateAll, Operator::kDiffuse};
// More sweeps than this move a boundary farther than any volume is wide.
constexpr int kMaxSweeps = 1 << 16;

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

}  // namespace

std::vector<Step> parse_recipe(std::string_view text) {
  std::vector<Step> steps;
  const std::string_view whole = trim(text);
  if (whole.empty() || whole == "none") return steps;
  std::size_t pos = 0;
  while (pos <= whole.size()) {
    const std::size_t comma = std::min(whole.find(',', pos), whole.size());
    const std::string_view token = trim(whole.substr(pos, comma - pos));
    auto fail = [&](const std::string& why) {
      throw InputError("recipe '" + std::string(text) + "': step '" + std::string(token) + "': " + why);
    };
    const std::size_t colon = token.find(':');
    const std::string_view name = trim(token.substr(0, colon));
    Step step;
    bool known = false;
    for (Operator op : kOperators)
      if (operator_name(op) == name) {
        step.op = op;
        known = true;
      }
    if (!known) fail("unknown operator (erode, dilate, expand, erode-all, dilate-all, diffuse)");
    if (colon != std::string_view::npos) {
      const std::string_view count = trim(token.substr(colon + 1));
      const auto [ptr, ec] = std::from_chars(count.data(), count.data() + count.size(), step.sweeps);
      if (ec != std::errc{} || ptr != count.data() + count.size() || count.empty())
        fail("sweep count is not an integer");
      if (step.sweeps < 1 || step.sweeps > kMaxSweeps)
        fail("sweep count " + std::to_string(step.sweeps) + " not in [1, " + std::to_string(kMaxSweeps) + "]");
      if (step.op == Operator::kDiffuse && step.sweeps > kMaxDiffuseReach)
        fail("reach " + std::to_string(step.sweeps) + " not in [1, " + std::to_string(kMaxDiffuseReach) + "]");
    }
    steps.push_back(step);
    pos = comma + 1;
  }
  return steps;
}

std::string format_recipe(std::span<const Step> steps) {
  if (steps.empty()) return "none";
  std::string text;
  for (const Step& step : steps) {
    if (!text.empty()) text += ',';
    text += operator_name(step.op);
    text += ':';
    text += std::to_string(step.sweeps);
  }
  return text;
}

}  // namespace holefill::ops
