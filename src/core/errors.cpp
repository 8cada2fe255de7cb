#include "core/errors.h"

namespace holefill {

std::string rename_fields(std::string message, std::span<const std::pair<std::string_view, std::string_view>> names) {
  auto starts = [&](std::size_t at) { return at == 0 || message[at - 1] == ' ' || message[at - 1] == '('; };
  auto ends = [&](std::size_t end) {
    return end == message.size() || std::string_view(":), ").find(message[end]) != std::string_view::npos;
  };
  for (const auto& [field, name] : names)
    for (std::size_t at = message.find(field); at != std::string::npos;) {
      const bool alone = starts(at) && ends(at + field.size());
      if (alone) message.replace(at, field.size(), name);
      at = message.find(field, alone ? at + name.size() : at + 1);
    }
  return message;
}

}  // namespace holefill
