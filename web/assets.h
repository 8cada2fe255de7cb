#pragma once
// The viewer page's files, embedded at build time (web/embed.cmake writes
// the table from the list in web/CMakeLists.txt): the only files the
// server ever sends, so no request path can reach the file system.
#include <span>
#include <string_view>

namespace holefill::web {

struct Asset {
  std::string_view path;          // as requested, e.g. "/app.js"; "/" is the page
  std::string_view content_type;
  std::span<const unsigned char> bytes;
};

std::span<const Asset> assets();

}  // namespace holefill::web
