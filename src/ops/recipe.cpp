// Recipes: "erode:2,dilate:2,expand".
#include <algorithm>
#include <charconv>
#include <string>

#include "volume/volume.h"

#include "ops/ops.h"

namespace holefill::ops {

namespace {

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
    const OperatorInfo* info = find_operator(name);
    if (!info) fail("unknown operator (" + operator_names() + ")");
    Step step{.op = info->op};
    if (colon != std::string_view::npos) {
      const std::string_view count = trim(token.substr(colon + 1));
      const auto [ptr, ec] = std::from_chars(count.data(), count.data() + count.size(), step.sweeps);
      if (ec != std::errc{} || ptr != count.data() + count.size() || count.empty())
        fail("sweep count is not an integer");
      if (step.sweeps < 1 || step.sweeps > info->max_count)
        fail((info->kind == OperatorKind::kDiffusion ? "reach " : "sweep count ") + std::to_string(step.sweeps) +
             " not in [1, " + std::to_string(info->max_count) + "]");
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

namespace {

// Built by appends: "'" + std::string(...) trips GCC 12's -Wrestrict.
std::string quote(std::string_view text) {
  std::string quoted;
  quoted.reserve(text.size() + 2);
  quoted += '\'';
  quoted += text;
  quoted += '\'';
  return quoted;
}

// "a:b" with a <= b, both integers; false otherwise.
bool parse_range(std::string_view text, int& lo, int& hi) {
  const std::size_t colon = text.find(':');
  if (colon == std::string_view::npos) return false;
  auto parse = [](std::string_view t, int& v) {
    const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    return !t.empty() && ec == std::errc{} && ptr == t.data() + t.size();
  };
  return parse(text.substr(0, colon), lo) && parse(text.substr(colon + 1), hi) && lo <= hi;
}

}  // namespace

std::vector<BoxedStep> parse_recipe_file(std::string_view text, std::string_view source) {
  std::vector<BoxedStep> steps;
  int line_number = 0;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t eol = text.find('\n', pos);
    if (eol == std::string_view::npos) eol = text.size();
    std::string_view line = text.substr(pos, eol - pos);
    pos = eol + 1;
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    line = trim(line);
    if (line.empty() || line.front() == '#') continue;
    auto fail = [&](const std::string& why) {
      throw InputError(std::string(source) + ":" + std::to_string(line_number) + ": " + why);
    };
    const std::size_t space = line.find_first_of(" \t");
    const std::string_view step_text = line.substr(0, space);
    const std::string_view rest = space == std::string_view::npos ? std::string_view{} : trim(line.substr(space));
    BoxedStep boxed;
    std::vector<Step> parsed;
    try {
      parsed = parse_recipe(step_text);
    } catch (const InputError& e) {
      fail(e.what());
    }
    if (parsed.size() != 1) fail(quote(step_text) + " is not one step (one step a line)");
    boxed.step = parsed[0];
    if (!rest.empty()) {
      constexpr std::string_view kKey = "box=";
      if (rest.substr(0, kKey.size()) != kKey) fail(quote(rest) + " is not box=x0:x1,y0:y1,z0:z1");
      const std::string_view spec = rest.substr(kKey.size());
      Box box;
      int* bounds[3][2] = {{&box.x0, &box.x1}, {&box.y0, &box.y1}, {&box.z0, &box.z1}};
      std::size_t at = 0;
      for (int axis = 0; axis < 3; ++axis) {
        const std::size_t comma = axis < 2 ? spec.find(',', at) : spec.size();
        if (comma == std::string_view::npos ||
            !parse_range(spec.substr(at, comma - at), *bounds[axis][0], *bounds[axis][1]))
          fail("box " + quote(spec) + " is not x0:x1,y0:y1,z0:z1 with each lower bound <= its upper");
        at = comma + 1;
      }
      boxed.box = box;
    }
    steps.push_back(boxed);
  }
  return steps;
}

std::string format_recipe_file(std::span<const BoxedStep> steps) {
  std::string text = "# holefill recipe: one step a line, OP:N [box=x0:x1,y0:y1,z0:z1]\n";
  for (const BoxedStep& s : steps) {
    text += format_recipe({&s.step, 1});
    if (s.box) {
      const Box& b = *s.box;
      text += " box=" + std::to_string(b.x0) + ":" + std::to_string(b.x1) + "," + std::to_string(b.y0) + ":" +
              std::to_string(b.y1) + "," + std::to_string(b.z0) + ":" + std::to_string(b.z1);
    }
    text += '\n';
  }
  return text;
}

std::int64_t apply_recipe(volume::Volume& volume, std::span<const BoxedStep> steps, const SweepOptions& opts) {
  std::int64_t changed = 0;
  for (const BoxedStep& s : steps) {
    SweepOptions one = opts;
    one.box = s.box;
    changed += apply_recipe(volume, std::span<const Step>(&s.step, 1), one);
  }
  return changed;
}

}  // namespace holefill::ops
