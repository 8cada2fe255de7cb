#pragma once
// Helpers shared by the io tests: scratch files, hand-built binary PLY
// bytes, and an assertion on InputError messages.
#include <gtest/gtest.h>

#include <unistd.h>
#include <bit>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <iterator>
#include <span>
#include <string>
#include <string_view>
#include <system_error>

#include "io/io.h"

namespace holefill::io::test {

// This process's scratch folder, under the system temporary folder.
inline std::filesystem::path scratch_root() {
  return std::filesystem::temp_directory_path() / ("holefill_io_" + std::to_string(::getpid()));
}

// Removes the scratch folder once all tests ran.
class ScratchCleanup : public ::testing::Environment {
 public:
  void TearDown() override {
    std::error_code ignored;
    std::filesystem::remove_all(scratch_root(), ignored);
  }
};
inline ::testing::Environment* const kScratchCleanup = ::testing::AddGlobalTestEnvironment(new ScratchCleanup);

// A fresh empty folder for this test, removed and re-made on each call.
inline std::filesystem::path scratch_dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = std::string(info->test_suite_name()) + "_" + info->name();
  for (char& c : name) {
    if (c == '/') c = '_';
  }
  const auto dir = scratch_root() / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

inline std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

inline std::span<const char> as_bytes(const std::string& s) { return {s.data(), s.size()}; }

// Bytes of a binary PLY body, appended value by value in a chosen order.
struct Bytes {
  std::string data;

  template <typename T>
  Bytes& big(T value) {
    return put(value, std::endian::native == std::endian::little);
  }
  template <typename T>
  Bytes& little(T value) {
    return put(value, std::endian::native == std::endian::big);
  }
  Bytes& text(std::string_view s) {
    data.append(s);
    return *this;
  }

 private:
  template <typename T>
  Bytes& put(T value, bool reverse) {
    char b[sizeof(T)];
    std::memcpy(b, &value, sizeof(T));
    for (std::size_t i = 0; i < sizeof(T); ++i) data.push_back(b[reverse ? sizeof(T) - 1 - i : i]);
    return *this;
  }
};

// Asserts that `f` throws InputError whose message contains every part.
inline void expect_input_error(const std::function<void()>& f, std::initializer_list<std::string_view> parts) {
  try {
    f();
    ADD_FAILURE() << "no InputError thrown";
  } catch (const InputError& e) {
    const std::string message = e.what();
    for (const auto part : parts) {
      EXPECT_NE(message.find(part), std::string::npos) << "message '" << message << "' lacks '" << part << "'";
    }
  }
}

}  // namespace holefill::io::test
