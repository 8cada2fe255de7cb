#include <unistd.h>
#include <atomic>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <system_error>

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

// The temporary files that exist now, for remove_temporary_files(): a fixed
// table of C strings, so that a signal handler can walk it without locks or
// allocation. A slot is claimed with a compare-and-swap and released by
// exchanging in null; a full table only means the file is not listed.
constexpr int kTemporarySlots = 256;
std::atomic<char*> g_temporaries[kTemporarySlots];

int list_temporary(const std::filesystem::path& path) {
  const std::string text = path.string();
  char* copy = static_cast<char*>(std::malloc(text.size() + 1));
  if (copy == nullptr) return -1;
  std::memcpy(copy, text.c_str(), text.size() + 1);
  for (int i = 0; i < kTemporarySlots; ++i) {
    char* expected = nullptr;
    if (g_temporaries[i].compare_exchange_strong(expected, copy)) return i;
  }
  std::free(copy);
  return -1;
}

void unlist_temporary(int slot) {
  if (slot < 0) return;
  std::free(g_temporaries[slot].exchange(nullptr));
}

void remove_file(const std::filesystem::path& path, int slot) {
  std::error_code ignored;
  std::filesystem::remove(path, ignored);
  unlist_temporary(slot);
}

thread_local OutputBatch* t_batch = nullptr;

// The file `target` (an output_target) resolves to, for comparing outputs:
// its absolute path with ".", ".." and links of the folders resolved.
std::filesystem::path resolved(const std::filesystem::path& target) {
  // Absolute first: weakly_canonical leaves a relative path none of whose
  // parts exists ("a.raw") as it is.
  std::error_code ec;
  const std::filesystem::path absolute = std::filesystem::absolute(target, ec).lexically_normal();
  std::filesystem::path p = std::filesystem::weakly_canonical(absolute, ec);
  return ec ? absolute : p;
}

}  // namespace

bool is_same_output(const std::filesystem::path& a, const std::filesystem::path& b) {
  const std::filesystem::path ta = output_target(a), tb = output_target(b);
  if (resolved(ta) == resolved(tb)) return true;
  std::error_code ec;
  return std::filesystem::equivalent(ta, tb, ec) && !ec;
}

void remove_temporary_files() noexcept {
  for (auto& slot : g_temporaries)
    if (const char* path = slot.load()) ::unlink(path);
}

OutputBatch::OutputBatch() : outer_(t_batch) {
  if (outer_ == nullptr) t_batch = this;
}

OutputBatch::~OutputBatch() {
  if (outer_ != nullptr) return;
  t_batch = nullptr;
  for (const Staged& s : staged_) remove_file(s.temporary, s.slot);
}

void OutputBatch::commit() {
  if (outer_ != nullptr) return;
  t_batch = nullptr;
  for (std::size_t i = 0; i < staged_.size(); ++i) {
    std::error_code ec;
    std::filesystem::rename(staged_[i].temporary, staged_[i].target, ec);
    if (ec) {
      const std::string target = staged_[i].target.string();
      staged_.erase(staged_.begin(), staged_.begin() + static_cast<std::ptrdiff_t>(i));
      throw IoError(target + ": cannot rename temporary file: " + ec.message());
    }
    unlist_temporary(staged_[i].slot);
  }
  staged_.clear();
}

std::uint64_t available_memory_bytes() {
  std::uint64_t bytes = 0;
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGE_SIZE);
  if (pages > 0 && page > 0) bytes = static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(page);
  if (std::FILE* f = std::fopen("/sys/fs/cgroup/memory.max", "r")) {
    std::uint64_t limit = 0;
    if (std::fscanf(f, "%" SCNu64, &limit) == 1 && limit > 0 && (bytes == 0 || limit < bytes)) bytes = limit;
    std::fclose(f);
  }
  return bytes;
}

std::uint64_t default_memory_limit_bytes() { return available_memory_bytes() / 2; }

std::string format_bytes(std::uint64_t bytes) {
  const char* units[] = {"bytes", "kB", "MB", "GB", "TB", "PB", "EB"};
  double value = static_cast<double>(bytes);
  int unit = 0;
  while (value >= 1000 && unit < 6) {
    value /= 1000;
    ++unit;
  }
  char text[32];
  if (unit == 0)
    std::snprintf(text, sizeof text, "%" PRIu64 " bytes", bytes);
  else
    std::snprintf(text, sizeof text, value < 100 ? "%.1f %s" : "%.0f %s", value, units[unit]);
  return text;
}

void check_memory(std::uint64_t estimate_bytes, std::uint64_t limit_bytes, std::string_view what,
                  std::string_view detail, std::string_view field) {
  if (limit_bytes == 0 || estimate_bytes <= limit_bytes) return;
  throw ResourceError(std::string(what) + " needs about " + format_bytes(estimate_bytes) + " (" + std::string(detail) +
                      "), more than the limit of " + format_bytes(limit_bytes) + " (" + std::string(field) + ")");
}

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

void write_file_atomically(const std::filesystem::path& requested, const std::function<void(std::ostream&)>& write) {
  // The temporary lives in the target's folder so the rename stays on one
  // file system and is atomic; pid and a counter keep concurrent writers apart.
  static std::atomic<unsigned> counter{0};
  const std::filesystem::path path = output_target(requested);
  // Two outputs of one batch on one file: the later rename would drop the
  // earlier output without a word.
  if (t_batch != nullptr)
    for (const OutputBatch::Staged& s : t_batch->staged_)
      if (is_same_output(s.target, path))
        throw InputError(requested.string() + ": the same file as another output written with it (" +
                         s.target.string() + "); each output needs a file of its own");
  std::filesystem::path tmp = path;
  tmp += ".tmp" + std::to_string(::getpid()) + "_" + std::to_string(counter++);
  // Listed before it is created, so an interrupt at any point finds it.
  const int slot = list_temporary(tmp);
  try {
    {
      std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
      if (!out) throw IoError(path.string() + ": cannot open for writing");
      write(out);
      out.flush();
      if (!out) throw IoError(path.string() + ": write failed");
    }
    if (t_batch != nullptr) {
      t_batch->staged_.push_back({tmp, path, slot});
      return;
    }
    std::error_code ec;
    std::filesystem::rename(tmp, path, ec);
    if (ec) throw IoError(path.string() + ": cannot rename temporary file: " + ec.message());
    unlist_temporary(slot);
  } catch (...) {
    remove_file(tmp, slot);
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
