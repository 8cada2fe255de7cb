#include <atomic>
#include <fstream>
#include <string>
#include <system_error>
#include <unistd.h>

#include "core/core.h"

namespace holefill {

namespace {

// What a path names, in words, for a message ("a directory", ...).
const char* kind_of(const std::filesystem::file_status& status) {
  namespace fs = std::filesystem;
  if (fs::is_directory(status)) return "a directory";
  if (fs::is_fifo(status)) return "a FIFO";
  if (fs::is_socket(status)) return "a socket";
  if (fs::is_block_file(status) || fs::is_character_file(status)) return "a device";
  return "something other than a regular file";
}

}  // namespace

std::filesystem::path output_target(const std::filesystem::path& path) {
  namespace fs = std::filesystem;
  constexpr int kMaxLinks = 40;  // as the kernel's ELOOP limit
  fs::path target = path;
  for (int hop = 0;; ++hop) {
    std::error_code ec;
    const fs::file_status status = fs::symlink_status(target, ec);
    if (ec || !fs::exists(status) || fs::is_regular_file(status)) return target;
    if (!fs::is_symlink(status))
      throw InputError(path.string() + ": is " + kind_of(status) + ", not a file that may be replaced");
    if (hop == kMaxLinks) throw InputError(path.string() + ": too many symbolic links (or a loop)");
    const fs::path link = fs::read_symlink(target, ec);
    if (ec) return target;
    target = link.is_absolute() ? link : target.parent_path() / link;
  }
}

void write_file_atomically(const std::filesystem::path& requested,
                           const std::function<void(std::ostream&)>& write) {
  // The temporary lives in the target's folder so the rename stays on one
  // file system and is atomic; pid and a counter keep concurrent writers apart.
  static std::atomic<unsigned> counter{0};
  const std::filesystem::path path = output_target(requested);
  std::filesystem::path tmp = path;
  tmp += ".tmp" + std::to_string(::getpid()) + "_" + std::to_string(counter++);
  try {
    {
      std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
      if (!out) throw IoError(path.string() + ": cannot open for writing");
      write(out);
      out.flush();
      if (!out) throw IoError(path.string() + ": write failed");
    }
    std::error_code ec;
    std::filesystem::rename(tmp, path, ec);
    if (ec) throw IoError(path.string() + ": cannot rename temporary file: " + ec.message());
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw;
  }
}

std::vector<char> read_file_bytes(const std::filesystem::path& path) {
  std::error_code ec;
  const std::filesystem::file_status status = std::filesystem::status(path, ec);  // follows symlinks
  if (!ec && std::filesystem::exists(status) && !std::filesystem::is_regular_file(status))
    throw InputError(path.string() + ": is " + kind_of(status) + ", not a file to read");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path.string() + ": cannot open for reading");
  std::vector<char> bytes;
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size < 0) throw IoError(path.string() + ": cannot determine file size");
  in.seekg(0, std::ios::beg);
  bytes.resize(static_cast<std::size_t>(size));
  if (size > 0 && !in.read(bytes.data(), size)) throw IoError(path.string() + ": read failed");
  return bytes;
}

}  // namespace holefill
