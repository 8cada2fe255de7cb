// Raw interchange: dense arrays in, dense arrays out, exact quantisation.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <random>

#include "volume/random_volume.h"
#include "volume/temp_dir.h"
#include "volume/volume.h"

namespace holefill::volume {
namespace {

template <typename T>
void write_array(const std::filesystem::path& p, const std::vector<T>& values) {
  std::ofstream out(p, std::ios::binary);
  out.write(reinterpret_cast<const char*>(values.data()), static_cast<std::streamsize>(values.size() * sizeof(T)));
}
template <typename T>
std::vector<T> read_array(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::vector<char> bytes{std::istreambuf_iterator<char>(in), {}};
  std::vector<T> values(bytes.size() / sizeof(T));
  std::memcpy(values.data(), bytes.data(), values.size() * sizeof(T));
  return values;
}

RawFiles all_files(const test::TempDir& dir, const std::string& stem) {
  return {dir / (stem + ".u8"), dir / (stem + "_d.f32"), dir / (stem + "_w.f32"), dir / (stem + "_n.f32")};
}

TEST(VolumeRaw, ExportThenImportGivesTheSameVolume) {
  test::TempDir dir;
  const Volume vol = test::random_volume({31, 17, 12}, 9);
  export_raw(vol, all_files(dir, "a"));
  const Volume back = import_raw(all_files(dir, "a"), vol.dims(), vol.voxel_size_m(), vol.origin_m());
  EXPECT_EQ(test::dense_elements(back), test::dense_elements(vol));
  export_raw(back, all_files(dir, "b"));
  for (const char* suffix : {".u8", "_d.f32", "_w.f32", "_n.f32"})
    EXPECT_EQ(read_array<char>(dir / (std::string("a") + suffix)), read_array<char>(dir / (std::string("b") + suffix)))
        << suffix;
}

TEST(VolumeRaw, ImportQuantisesAndExportGivesTheQuantisedValues) {
  test::TempDir dir;
  const Dims dims{7, 5, 3};
  const auto n = static_cast<std::size_t>(dims.count());
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-40.0f, 40.0f);
  std::vector<std::uint8_t> states(n);
  std::vector<float> distance(n), weight(n), normals(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    states[i] = static_cast<std::uint8_t>(rng() % 3);
    distance[i] = u(rng);
    weight[i] = u(rng) * 8.0f;
    for (int c = 0; c < 3; ++c) normals[3 * i + c] = u(rng) / 30.0f;
  }
  const RawFiles in = all_files(dir, "in");
  write_array(in.states, states);
  write_array(*in.distance, distance);
  write_array(*in.weight, weight);
  write_array(*in.normals, normals);
  const Volume vol = import_raw(in, dims, 0.001, {0, 0, 0});
  const RawFiles out = all_files(dir, "out");
  export_raw(vol, out);
  const auto s = read_array<std::uint8_t>(out.states);
  const auto d = read_array<float>(*out.distance);
  const auto w = read_array<float>(*out.weight);
  const auto nn = read_array<float>(*out.normals);
  ASSERT_EQ(s, states);
  ASSERT_EQ(d.size(), n);
  for (std::size_t i = 0; i < n; ++i) {
    const bool seen = states[i] == 2;
    const float qd = std::clamp(std::round(distance[i] * 1024.0f), -32768.0f, 32767.0f) / 1024.0f;
    const float qw = std::clamp(std::round(weight[i] * 256.0f), 0.0f, 65535.0f) / 256.0f;
    EXPECT_EQ(d[i], seen ? qd : 0.0f) << i;
    EXPECT_EQ(w[i], seen ? qw : 0.0f) << i;
    for (int c = 0; c < 3; ++c) {
      const float qn = std::round(std::clamp(normals[3 * i + c], -1.0f, 1.0f) * 127.0f) / 127.0f;
      EXPECT_EQ(nn[3 * i + c], seen ? qn : 0.0f) << i;
    }
  }
  // And once more: the exported values import to the same volume.
  const Volume again = import_raw(out, dims, 0.001, {0, 0, 0});
  EXPECT_EQ(test::dense_elements(again), test::dense_elements(vol));
}

TEST(VolumeRaw, StatesOnlyImportGivesZeroValues) {
  test::TempDir dir;
  write_array(dir / "s.u8", std::vector<std::uint8_t>{0, 1, 2, 2, 1, 0, 0, 0});
  const Volume vol = import_raw({.states = dir / "s.u8"}, {2, 2, 2}, 0.001, {0, 0, 0});
  const auto all = test::dense_elements(vol);
  EXPECT_EQ(all[1], Element::unseen());
  EXPECT_EQ(all[2], (Element{State::kSeen, {0, 0, 0}, 0, 0}));
}

std::string import_error(const RawFiles& files, Dims dims) {
  try {
    (void)import_raw(files, dims, 0.001, {0, 0, 0});
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(VolumeRaw, BadStateNamesTheFileAndTheVoxel) {
  test::TempDir dir;
  write_array(dir / "s.u8", std::vector<std::uint8_t>{0, 1, 2, 2, 1, 3, 0, 0});
  const std::string what = import_error({.states = dir / "s.u8"}, {2, 2, 2});
  EXPECT_NE(what.find("s.u8"), std::string::npos) << what;
  EXPECT_NE(what.find("voxel 5 (x=1 y=0 z=1)"), std::string::npos) << what;
  EXPECT_NE(what.find("state 3"), std::string::npos) << what;
}

TEST(VolumeRaw, WrongFileSizeSaysExpectedAndActual) {
  test::TempDir dir;
  write_array(dir / "s.u8", std::vector<std::uint8_t>(8, 0));
  write_array(dir / "d.f32", std::vector<float>(7, 0.0f));
  const std::string what = import_error({.states = dir / "s.u8", .distance = dir / "d.f32"}, {2, 2, 2});
  EXPECT_NE(what.find("d.f32: 28 bytes, expected 32"), std::string::npos) << what;
  const std::string states = import_error({.states = dir / "s.u8"}, {3, 2, 2});
  EXPECT_NE(states.find("s.u8: 8 bytes, expected 12"), std::string::npos) << states;
}

TEST(VolumeRaw, NaNDistanceOfASeenVoxelNamesTheVoxel) {
  test::TempDir dir;
  write_array(dir / "s.u8", std::vector<std::uint8_t>{0, 2});
  write_array(dir / "d.f32", std::vector<float>{std::nanf(""), std::nanf("")});
  const std::string what = import_error({.states = dir / "s.u8", .distance = dir / "d.f32"}, {2, 1, 1});
  EXPECT_NE(what.find("d.f32: voxel 1"), std::string::npos) << what;
}

}  // namespace
}  // namespace holefill::volume
