#include <atomic>
#include <fstream>
#include <string>
#include <system_error>
#include <unistd.h>

#include "core/core.h"

namespace holefill {

void write_file_atomically(const std::filesystem::path& path,
                           const std::function<void(std::ostream&)>& write) {
  // The temporary lives in the target's folder so the rename stays on one
  // file system and is atomic; pid and a counter keep concurrent writers apart.
  static std::atomic<unsigned> counter{0};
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
  if (!ec && std::filesystem::exists(status) && !std::filesystem::is_regular_file(status)) {
    const char* what = std::filesystem::is_directory(status) ? "a directory"
                       : std::filesystem::is_fifo(status)    ? "a FIFO"
                       : std::filesystem::is_socket(status)  ? "a socket"
                       : std::filesystem::is_block_file(status) || std::filesystem::is_character_file(status)
                           ? "a device"
                           : "something other than a regular file";
    throw InputError(path.string() + ": is " + std::string(what) + ", not a file to read");
  }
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
