// write_vdb and read_vdb: the round trip is exact, the grids are what
// Houdini and Blender expect (a level set, negative inside, in world
// metres, on holefill's voxel centres), and damaged or foreign files give
// errors naming the file.
#include <gtest/gtest.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/LevelSetSphere.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include "vdb/vdb.h"
#include "volume/random_volume.h"
#include "volume/temp_dir.h"
#include "volume/volume.h"

namespace holefill::test {
namespace {

namespace fs = std::filesystem;
using volume::Element;
using volume::State;
using volume::Volume;

// `vol`'s voxels on another grid frame (the random volumes sit at 0 with
// 1 mm voxels).
Volume with_frame(const Volume& vol, double voxel_size_m, std::array<double, 3> origin_m) {
  Volume out(vol.dims(), voxel_size_m, origin_m);
  std::vector<Element> line(static_cast<std::size_t>(vol.dims().x));
  for (int z = 0; z < vol.dims().z; ++z)
    for (int y = 0; y < vol.dims().y; ++y) {
      vol.read_line(y, z, line);
      out.write_line(y, z, line);
    }
  return out;
}

// A ball: SEEN within 3 voxels of the sphere of radius `radius` voxels about
// the centre of the grid (distance r - radius, positive outside, the radial
// normal), UNSEEN inside, EMPTY outside.
Volume ball(int n, float radius, double voxel_size_m = 0.001, std::array<double, 3> origin_m = {-0.01, 0.02, 0.003}) {
  Volume vol({n, n, n}, voxel_size_m, origin_m, Element::empty());
  const float c = (n - 1) / 2.0f;
  std::vector<Element> line(static_cast<std::size_t>(n));
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y) {
      for (int x = 0; x < n; ++x) {
        const Vec3f p{x - c, y - c, z - c};
        const float d = norm(p) - radius;
        Element& e = line[static_cast<std::size_t>(x)];
        if (std::abs(d) <= 3.0f)
          e = Element::seen(d, 2.0f, p);
        else
          e = d < 0 ? Element::unseen() : Element::empty();
      }
      vol.write_line(y, z, line);
    }
  return vol;
}

void expect_identical(const Volume& a, const Volume& b) {
  ASSERT_EQ(a.dims(), b.dims());
  EXPECT_EQ(a.voxel_size_m(), b.voxel_size_m());
  EXPECT_EQ(a.origin_m(), b.origin_m());
  const std::vector<Element> ea = dense_elements(a), eb = dense_elements(b);
  std::size_t differing = 0, first = ea.size();
  for (std::size_t i = 0; i < ea.size(); ++i)
    if (!(ea[i] == eb[i])) {
      if (differing++ == 0) first = i;
    }
  EXPECT_EQ(differing, 0u) << "first differing voxel index " << first;
}

Volume round_trip(const Volume& vol, const fs::path& path, const vdb::VdbOptions& options = {}) {
  vdb::write_vdb(vol, path, options);
  return vdb::read_vdb(path);
}

openvdb::GridPtrVec read_grids(const fs::path& path) {
  openvdb::io::File file(path.string());
  file.open(false);
  openvdb::GridPtrVec grids = *file.getGrids();
  file.close();
  return grids;
}

openvdb::GridBase::Ptr grid_named(const openvdb::GridPtrVec& grids, const std::string& name) {
  for (const openvdb::GridBase::Ptr& g : grids)
    if (g->getName() == name) return g;
  return nullptr;
}

void write_grids(const fs::path& path, const openvdb::GridPtrVec& grids) {
  openvdb::io::File(path.string()).write(grids);
}

std::string read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const fs::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// read_vdb must throw InputError whose message starts with the file's path
// and contains `part`.
void expect_input_error(const fs::path& path, const std::string& part) {
  try {
    vdb::read_vdb(path);
    ADD_FAILURE() << "no error for " << path;
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_TRUE(message.starts_with(path.string() + ": ")) << message;
    EXPECT_NE(message.find(part), std::string::npos) << "'" << part << "' not in: " << message;
  }
}

class VdbTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { openvdb::initialize(); }
  TempDir dir_;
};

// ---------------------------------------------------------------------------
// Round trip

using VdbRoundTrip = VdbTest;

TEST_F(VdbRoundTrip, RandomVolumesAreIdentical) {
  for (std::uint32_t seed : {1u, 2u, 3u}) {
    const Volume vol = with_frame(random_volume({37, 29, 23}, seed), 0.00037, {-0.0123, 0.5, 1e-3});
    expect_identical(round_trip(vol, dir_ / "v.vdb"), vol);
  }
}

// The ends of every quantised range, a weight-0 (derived) SEEN voxel and the
// smallest distances survive: re-quantising the float of a code gives the
// code back.
TEST_F(VdbRoundTrip, ExtremeElementsAreIdentical) {
  Volume vol({12, 2, 1}, 0.0005, {1.0, -2.0, 3.0});
  const std::vector<Element> line = {
      Element{State::kSeen, {127, -127, 0}, 32767, 65535},
      Element{State::kSeen, {0, 0, 0}, -32768, 0},
      Element{State::kSeen, {1, 0, 0}, 1, 1},
      Element{State::kSeen, {0, -1, 0}, -1, 256},
      Element{State::kSeen, {0, 0, 0}, 0, 0},
      Element::empty(),
      Element::unseen(),
      Element{State::kSeen, {-127, -127, -127}, 12345, 40000},
      Element{State::kSeen, {90, 90, 0}, -20000, 3},
      Element::seen(2.5f, 1.0f, {0, 0, 1}),
      Element::unseen(),
      Element::empty(),
  };
  vol.write_line(0, 0, line);
  const Volume back = round_trip(vol, dir_ / "extreme.vdb");
  expect_identical(back, vol);
  std::vector<Element> got(line.size());
  back.read_line(0, 0, got);
  EXPECT_EQ(got, line);
}

TEST_F(VdbRoundTrip, UniformVolumesAreIdentical) {
  for (const Element fill : {Element::empty(), Element::unseen(), Element::seen(-1.25f, 3.0f, {0, 1, 0})}) {
    const Volume vol({19, 17, 9}, 0.002, {0.0, 0.0, 0.0}, fill);
    expect_identical(round_trip(vol, dir_ / "uniform.vdb"), vol);
  }
}

TEST_F(VdbRoundTrip, EveryCompressionIsIdentical) {
  const Volume vol = ball(40, 12.0f);
  for (const vdb::Compression c : {vdb::Compression::kBlosc, vdb::Compression::kZip, vdb::Compression::kNone})
    expect_identical(round_trip(vol, dir_ / "c.vdb", {.compression = c}), vol);
}

// Half floats: states, weights and normals exact; each distance within
// 2^-11 of its value, plus the rounding to holefill's step.
TEST_F(VdbRoundTrip, HalfFloatKeepsStatesWeightsNormalsAndDistancesWithinHalfPrecision) {
  const Volume vol = with_frame(random_volume({33, 31, 29}, 7), 0.00025, {0.1, 0.2, 0.3});
  const Volume back = round_trip(vol, dir_ / "half.vdb", {.half_float = true});
  const std::vector<Element> a = dense_elements(vol), b = dense_elements(back);
  ASSERT_EQ(a.size(), b.size());
  int max_step_error = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].state, b[i].state) << i;
    ASSERT_EQ(a[i].weight_q, b[i].weight_q) << i;
    ASSERT_EQ(a[i].normal_q, b[i].normal_q) << i;
    const int error = std::abs(a[i].distance_q - b[i].distance_q);
    ASSERT_LE(error, std::abs(a[i].distance_q) / 2048 + 1) << i;
    max_step_error = std::max(max_step_error, error);
  }
  EXPECT_LE(max_step_error, 17);
  vdb::write_vdb(vol, dir_ / "full.vdb");
  EXPECT_LT(fs::file_size(dir_ / "half.vdb"), fs::file_size(dir_ / "full.vdb"));
}

TEST_F(VdbRoundTrip, VolumeWithoutNormalsWritesNoNormalGridAndReadsBackIdentical) {
  Volume vol({10, 10, 10}, 0.001, {0.0, 0.0, 0.0}, Element::empty());
  std::vector<Element> line(10, Element::seen(0.5f, 1.0f, {}));
  vol.write_line(4, 5, line);
  vdb::write_vdb(vol, dir_ / "plain.vdb");
  const openvdb::GridPtrVec grids = read_grids(dir_ / "plain.vdb");
  EXPECT_EQ(grid_named(grids, "normal"), nullptr);
  EXPECT_NE(grid_named(grids, "weight"), nullptr);
  expect_identical(vdb::read_vdb(dir_ / "plain.vdb"), vol);
}

TEST_F(VdbRoundTrip, WriteReplacesAnExistingFileAndLeavesNoTemporary) {
  vdb::write_vdb(ball(20, 5.0f), dir_ / "v.vdb");
  const Volume second = ball(24, 7.0f);
  vdb::write_vdb(second, dir_ / "v.vdb");
  expect_identical(vdb::read_vdb(dir_ / "v.vdb"), second);
  int files = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir_ / "")) ++files;
  EXPECT_EQ(files, 1);
  EXPECT_THROW(vdb::write_vdb(second, dir_ / "no_such_folder" / "v.vdb"), IoError);
}

TEST_F(VdbRoundTrip, VoxelBelowOpenVdbsSmallestIsRefusedNamingTheFile) {
  const Volume vol({4, 4, 4}, 1e-5, {0.0, 0.0, 0.0});
  try {
    vdb::write_vdb(vol, dir_ / "tiny.vdb");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("tiny.vdb: voxel size 1e-05 m is below OpenVDB's smallest"), std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(fs::exists(dir_ / "tiny.vdb"));
  // The smallest it takes is written and read back.
  const Volume smallest({4, 4, 4}, vdb::kMinVoxelSizeM, {0.0, 0.0, 0.0});
  expect_identical(round_trip(smallest, dir_ / "smallest.vdb"), smallest);
}

// ---------------------------------------------------------------------------
// The grids as other tools see them

using VdbGrids = VdbTest;

TEST_F(VdbGrids, TransformMapsAnIndexToHolefillsVoxelCentre) {
  const double voxel = 0.00037;
  const std::array<double, 3> origin = {-0.0123, 0.5, 1e-3};
  vdb::write_vdb(with_frame(random_volume({9, 8, 7}, 4), voxel, origin), dir_ / "t.vdb");
  for (const openvdb::GridBase::Ptr& grid : read_grids(dir_ / "t.vdb")) {
    EXPECT_TRUE(grid->transform().isLinear()) << grid->getName();
    EXPECT_DOUBLE_EQ(grid->voxelSize()[0], voxel);
    EXPECT_DOUBLE_EQ(grid->voxelSize()[2], voxel);
    for (const openvdb::Coord ijk : {openvdb::Coord(0, 0, 0), openvdb::Coord(8, 7, 6), openvdb::Coord(3, 1, 5)}) {
      const openvdb::Vec3d world = grid->indexToWorld(ijk);
      for (int a = 0; a < 3; ++a) EXPECT_DOUBLE_EQ(world[a], origin[a] + voxel * ijk[a]) << grid->getName();
    }
  }
}

TEST_F(VdbGrids, SurfaceIsALevelSetInMetresNegativeInside) {
  const int n = 40;
  const Volume vol = ball(n, 12.0f);
  vdb::write_vdb(vol, dir_ / "ball.vdb");
  const auto surface = openvdb::gridPtrCast<openvdb::FloatGrid>(grid_named(read_grids(dir_ / "ball.vdb"), "surface"));
  ASSERT_NE(surface, nullptr);
  EXPECT_EQ(surface->getGridClass(), openvdb::GRID_LEVEL_SET);
  // |distance| <= 3 voxels: the half band is 3 voxels, in metres.
  EXPECT_FLOAT_EQ(surface->background(), 0.003f);
  EXPECT_EQ(static_cast<std::int64_t>(surface->activeVoxelCount()), volume::volume_stats(vol).seen);
  const auto acc = surface->getConstAccessor();
  const int c = n / 2;
  EXPECT_FALSE(acc.isValueOn(openvdb::Coord(c, c, c)));
  EXPECT_FLOAT_EQ(acc.getValue(openvdb::Coord(c, c, c)), -0.003f);  // inside: negative
  EXPECT_FLOAT_EQ(acc.getValue(openvdb::Coord(0, 0, 0)), 0.003f);   // outside: positive
  // Voxels of the band hold distance * voxel size, with holefill's sign.
  std::vector<Element> line(n);
  vol.read_line(c, c, line);
  for (int x = 0; x < n; ++x) {
    const Element& e = line[static_cast<std::size_t>(x)];
    const openvdb::Coord ijk(x, c, c);
    ASSERT_EQ(acc.isValueOn(ijk), e.state == State::kSeen) << x;
    if (e.state == State::kSeen) {
      EXPECT_FLOAT_EQ(acc.getValue(ijk), e.distance_voxels() * 0.001f) << x;
    }
  }
  EXPECT_LT(acc.getValue(openvdb::Coord(c - 11, c, c)), 0.0f);  // just inside the sphere
  EXPECT_GT(acc.getValue(openvdb::Coord(c - 13, c, c)), 0.0f);  // just outside
}

TEST_F(VdbGrids, StateGridIsSparseWithTheCommonStateAsBackgroundAndNamesTheGrid) {
  const Volume vol = ball(48, 18.0f, 0.0005, {0.25, -0.5, 0.125});
  vdb::write_vdb(vol, dir_ / "ball.vdb");
  const openvdb::GridPtrVec grids = read_grids(dir_ / "ball.vdb");
  const auto state = openvdb::gridPtrCast<openvdb::Int32Grid>(grid_named(grids, "state"));
  ASSERT_NE(state, nullptr);
  EXPECT_EQ(state->background(), 0);  // EMPTY: most of the grid
  const volume::VolumeStats stats = volume::volume_stats(vol);
  EXPECT_EQ(static_cast<std::int64_t>(state->activeVoxelCount()), stats.unseen + stats.seen);
  // The inside of the ball holds whole UNSEEN 8^3 blocks: tiles, not leaves.
  EXPECT_GT(state->tree().activeTileCount(), 0u);
  const auto acc = state->getConstAccessor();
  EXPECT_EQ(acc.getValue(openvdb::Coord(24, 24, 24)), 1);  // UNSEEN
  EXPECT_EQ(state->metaValue<openvdb::Vec3i>("holefill_dims"), openvdb::Vec3i(48, 48, 48));
  EXPECT_EQ(state->metaValue<double>("holefill_voxel_size_m"), 0.0005);
  EXPECT_EQ(state->metaValue<openvdb::Vec3d>("holefill_origin_m"), openvdb::Vec3d(0.25, -0.5, 0.125));
  EXPECT_EQ(state->metaValue<std::int32_t>("holefill_format"), vdb::kFormat);
  const auto normal = openvdb::gridPtrCast<openvdb::Vec3SGrid>(grid_named(grids, "normal"));
  ASSERT_NE(normal, nullptr);
  EXPECT_EQ(normal->getVectorType(), openvdb::VEC_COVARIANT_NORMALIZE);
  EXPECT_TRUE(normal->saveFloatAsHalf());  // and still exact: VdbRoundTrip
  EXPECT_EQ(static_cast<std::int64_t>(normal->activeVoxelCount()), stats.seen);
  ASSERT_NE(openvdb::gridPtrCast<openvdb::FloatGrid>(grid_named(grids, "weight")), nullptr);
}

// Lines are read as runs across tiles: a state grid with a root tile, 128^3
// and 8^3 tiles, leaves and background reads as its voxels, checked against
// the grid voxel by voxel.
TEST_F(VdbGrids, StateTilesOfEveryLevelReadAsTheirVoxels) {
  const Dims dims{8300, 140, 20};
  vdb::write_vdb(Volume(dims, 0.001, {0.0, 0.0, 0.0}, Element::empty()), dir_ / "tiles.vdb");
  openvdb::GridPtrVec grids = read_grids(dir_ / "tiles.vdb");
  const auto state = openvdb::gridPtrCast<openvdb::Int32Grid>(grid_named(grids, "state"));
  ASSERT_NE(state, nullptr);
  // Inactive, so that tiles may reach past the dims; the values count.
  state->tree().fill(openvdb::CoordBBox({8192, 0, 0}, {12287, 4095, 4095}), 1, /*active=*/false);
  state->tree().fill(openvdb::CoordBBox({0, 0, 0}, {4095, 4095, 4095}), 1, false);
  state->tree().fill(openvdb::CoordBBox({128, 0, 0}, {255, 127, 127}), 0, false);
  state->tree().fill(openvdb::CoordBBox({16, 8, 8}, {23, 15, 15}), 0, false);
  state->tree().setValue(openvdb::Coord(4100, 5, 5), 1);
  state->tree().setValue(openvdb::Coord(4101, 5, 5), 1);
  state->tree().setValue(openvdb::Coord(7, 130, 19), 0);
  const auto acc = state->getConstAccessor();
  EXPECT_EQ(acc.getValueDepth(openvdb::Coord(8250, 50, 10)), 0);  // a root tile
  EXPECT_EQ(acc.getValueDepth(openvdb::Coord(200, 50, 10)), 1);   // a 128^3 tile
  EXPECT_EQ(acc.getValueDepth(openvdb::Coord(20, 10, 10)), 2);    // an 8^3 tile
  EXPECT_EQ(acc.getValueDepth(openvdb::Coord(4102, 5, 5)), 3);    // a leaf's voxel
  EXPECT_EQ(acc.getValueDepth(openvdb::Coord(5000, 50, 10)), 1);  // background in a node
  write_grids(dir_ / "tiles.vdb", grids);
  const Volume vol = vdb::read_vdb(dir_ / "tiles.vdb");
  ASSERT_EQ(vol.dims(), dims);
  std::vector<Element> line(static_cast<std::size_t>(dims.x));
  std::int64_t unseen = 0, wrong = 0;
  for (int z = 0; z < dims.z; ++z)
    for (int y = 0; y < dims.y; ++y) {
      vol.read_line(y, z, line);
      for (int x = 0; x < dims.x; ++x) {
        const int expected = acc.getValue(openvdb::Coord(x, y, z));
        wrong += static_cast<int>(line[static_cast<std::size_t>(x)].state) != expected;
        unseen += expected == 1;
      }
    }
  EXPECT_EQ(wrong, 0);
  EXPECT_EQ(volume::volume_stats(vol).unseen, unseen);
  EXPECT_EQ(unseen, std::int64_t{4096} * 140 * 20 - 128 * 128 * 20 - 8 * 8 * 8 - 1 + 2 + (8300 - 8192) * 140 * 20);
}

// ---------------------------------------------------------------------------
// Another tool's level set

TEST_F(VdbTest, ForeignLevelSetReadsAsABandUnseenInsideEmptyOutside) {
  openvdb::FloatGrid::Ptr sphere =
      openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(0.02f, openvdb::Vec3f(0.1f, 0.0f, -0.05f), 0.001f, 3.0f);
  sphere->setName("ls_sphere");
  auto density = openvdb::FloatGrid::create(0.0f);
  density->setName("density");
  density->tree().setValue(openvdb::Coord(1000, 0, 0), 1.0f);
  write_grids(dir_ / "sphere.vdb", {density, sphere});
  const Volume vol = vdb::read_vdb(dir_ / "sphere.vdb");
  const openvdb::CoordBBox box = sphere->evalActiveVoxelBoundingBox();
  EXPECT_EQ(vol.dims().x, box.dim().x() + 2);
  EXPECT_EQ(vol.voxel_size_m(), static_cast<double>(0.001f));
  EXPECT_NEAR(vol.origin_m()[0], static_cast<double>(0.001f) * (box.min().x() - 1), 1e-12);
  EXPECT_EQ(volume::volume_stats(vol).seen, static_cast<std::int64_t>(sphere->activeVoxelCount()));
  const auto acc = sphere->getConstAccessor();
  const Dims d = vol.dims();
  std::vector<Element> line(static_cast<std::size_t>(d.x));
  const int y = d.y / 2, z = d.z / 2;
  vol.read_line(y, z, line);
  EXPECT_EQ(line[0].state, State::kEmpty);
  EXPECT_EQ(line[static_cast<std::size_t>(d.x / 2)].state, State::kUnseen);
  for (int x = 0; x < d.x; ++x) {
    const openvdb::Coord ijk = box.min().offsetBy(-1) + openvdb::Coord(x, y, z);
    const Element& e = line[static_cast<std::size_t>(x)];
    if (e.state != State::kSeen) continue;
    EXPECT_NEAR(e.distance_voxels(), acc.getValue(ijk) / 0.001f, 0.5f / 1024 + 1e-4f) << x;
    EXPECT_EQ(e.weight(), 1.0f);
    EXPECT_FALSE(e.has_normal());
  }
}

// ---------------------------------------------------------------------------
// Errors, each naming the file

using VdbErrors = VdbTest;

TEST_F(VdbErrors, NotAVdbFile) {
  write_bytes(dir_ / "text.vdb", "solid cube\nendsolid\n");
  expect_input_error(dir_ / "text.vdb", "not a VDB file");
  write_bytes(dir_ / "empty.vdb", "");
  expect_input_error(dir_ / "empty.vdb", "not a VDB file");
  vdb::write_vdb(ball(12, 3.0f), dir_ / "v.vdb");
  std::string bytes = read_bytes(dir_ / "v.vdb");
  bytes[1] = 'X';
  write_bytes(dir_ / "magic.vdb", bytes);
  expect_input_error(dir_ / "magic.vdb", "not a VDB file");
}

TEST_F(VdbErrors, TruncatedFileNamesTheFile) {
  vdb::write_vdb(ball(24, 7.0f), dir_ / "v.vdb", {.compression = vdb::Compression::kZip});
  const std::string bytes = read_bytes(dir_ / "v.vdb");
  for (const std::size_t size :
       {std::size_t{8}, std::size_t{40}, std::size_t{200}, bytes.size() / 2, bytes.size() - 1}) {
    write_bytes(dir_ / "cut.vdb", bytes.substr(0, size));
    expect_input_error(dir_ / "cut.vdb", "");
  }
  write_bytes(dir_ / "cut.vdb", bytes.substr(0, bytes.size() - 1));
  expect_input_error(dir_ / "cut.vdb", "truncated");
}

TEST_F(VdbErrors, MissingFileIsAnIoErrorAndAFolderAnInputError) {
  try {
    vdb::read_vdb(dir_ / "missing.vdb");
    ADD_FAILURE() << "no error";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.vdb"), std::string::npos) << e.what();
  }
  fs::create_directories(dir_ / "folder.vdb");
  expect_input_error(dir_ / "folder.vdb", "is a directory");
}

TEST_F(VdbErrors, FileWithoutStateGridOrLevelSet) {
  auto density = openvdb::FloatGrid::create(0.0f);
  density->setName("density");
  density->setGridClass(openvdb::GRID_FOG_VOLUME);
  density->tree().setValue(openvdb::Coord(1, 2, 3), 0.5f);
  auto labels = openvdb::Int32Grid::create(0);
  labels->setName("labels");
  write_grids(dir_ / "fog.vdb", {density, labels});
  expect_input_error(dir_ / "fog.vdb", "no grid named \"state\"");
}

// The grids of a written ball, for tests that damage one of them.
class VdbDamagedGrids : public VdbTest {
 protected:
  void SetUp() override {
    vdb::write_vdb(ball(24, 7.0f), dir_ / "v.vdb");
    grids_ = read_grids(dir_ / "v.vdb");
  }
  openvdb::Int32Grid::Ptr state() { return openvdb::gridPtrCast<openvdb::Int32Grid>(grid_named(grids_, "state")); }
  fs::path write(const std::string& name) {
    write_grids(dir_ / name, grids_);
    return dir_ / name;
  }
  openvdb::GridPtrVec grids_;
};

TEST_F(VdbDamagedGrids, StateGridOfAnotherType) {
  openvdb::GridPtrVec others;
  for (const auto& g : grids_)
    if (g->getName() != "state") others.push_back(g);
  auto fake = openvdb::FloatGrid::create(0.0f);
  fake->setName("state");
  others.push_back(fake);
  grids_ = others;
  expect_input_error(write("type.vdb"), "grid \"state\" is a Tree_float_5_4_3, expected Int32Grid");
}

TEST_F(VdbDamagedGrids, StateGridWithoutDims) {
  state()->removeMeta("holefill_dims");
  expect_input_error(write("dims.vdb"), "grid \"state\" has no holefill_dims metadata");
  state()->insertMeta("holefill_dims", openvdb::Vec3IMetadata(openvdb::Vec3i(24, 0, 24)));
  expect_input_error(write("zero.vdb"), "grid \"state\": dims");
  state()->removeMeta("holefill_dims");
  state()->insertMeta("holefill_dims", openvdb::FloatMetadata(3.0f));
  expect_input_error(write("float.vdb"), "holefill_dims is a float, expected vec3i");
}

TEST_F(VdbDamagedGrids, StateValueThatIsNoState) {
  state()->tree().setValue(openvdb::Coord(3, 4, 5), 7);
  expect_input_error(write("value.vdb"), "grid \"state\": voxel (3, 4, 5): value 7 is not a state");
}

TEST_F(VdbDamagedGrids, ActiveVoxelsOutsideTheDims) {
  state()->tree().setValue(openvdb::Coord(30, 0, 0), 1);
  expect_input_error(write("outside.vdb"), "reach outside holefill_dims 24 x 24 x 24");
}

TEST_F(VdbDamagedGrids, SeenVoxelWithoutDistance) {
  state()->tree().setValue(openvdb::Coord(0, 0, 0), 2);
  expect_input_error(write("seen.vdb"), "voxel (0, 0, 0) is SEEN in grid \"state\" but has no active value");
}

TEST_F(VdbDamagedGrids, TransformsThatAreNotAUniformScale) {
  for (const auto& g : grids_) {
    openvdb::math::Transform::Ptr t = openvdb::math::Transform::createLinearTransform(0.001);
    t->preScale(openvdb::Vec3d(1.0, 2.0, 1.0));
    g->setTransform(t);
  }
  expect_input_error(write("scale.vdb"), "not a uniform scale without rotation");
  for (const auto& g : grids_) {
    openvdb::math::Transform::Ptr t = openvdb::math::Transform::createLinearTransform(0.001);
    t->postRotate(0.3, openvdb::math::Z_AXIS);
    g->setTransform(t);
  }
  expect_input_error(write("rotated.vdb"), "not a uniform scale without rotation");
}

TEST_F(VdbDamagedGrids, GridsWithDifferentTransforms) {
  grid_named(grids_, "weight")->setTransform(openvdb::math::Transform::createLinearTransform(0.5));
  expect_input_error(write("frames.vdb"), "grid \"weight\": transform differs from grid \"state\"'s");
}

TEST_F(VdbDamagedGrids, HugeDimsOverTheMemoryLimit) {
  state()->insertMeta("holefill_dims", openvdb::Vec3IMetadata(openvdb::Vec3i(65536, 65536, 65536)));
  const fs::path path = write("huge.vdb");
  try {
    vdb::read_vdb(path, {.max_memory_bytes = std::uint64_t{1} << 30});
    ADD_FAILURE() << "no error";
  } catch (const ResourceError& e) {
    EXPECT_NE(std::string(e.what()).find("huge.vdb"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("65536 x 65536 x 65536"), std::string::npos) << e.what();
  }
}

// A map with a zero scale (only a damaged file holds one: OpenVDB's
// constructors refuse it) cannot become an affine map; that must be bad
// input, not OpenVDB's ArithmeticError (found by fuzz_vdb).
TEST_F(VdbErrors, ZeroScaleTransformIsBadInput) {
  openvdb::FloatGrid::Ptr sphere =
      openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(1.0f, openvdb::Vec3f(2.0f, 2.0f, 2.0f), 0.125f, 3.0f);
  sphere->setName("ls");
  write_grids(dir_ / "zero.vdb", {sphere});
  std::string bytes = read_bytes(dir_ / "zero.vdb");
  const std::size_t map = bytes.find("UniformScaleMap");
  ASSERT_NE(map, std::string::npos);
  const double zero = 0.0;
  for (int i = 0; i < 3; ++i)  // the map's scale values, first of what it stores
    std::memcpy(bytes.data() + map + 15 + 8 * i, &zero, 8);
  write_bytes(dir_ / "zero.vdb", bytes);
  expect_input_error(dir_ / "zero.vdb", "grid \"ls\": voxel size 0");
}

// OpenVDB 10 reads a chunk marked raw (a negative size) into its buffer
// before it compares the sizes: a Blosc chunk's size turned into "raw, ten
// times the buffer" would overflow it. The scan refuses it first, naming
// the byte.
TEST_F(VdbErrors, RawChunkLargerThanItsBufferIsRefusedBeforeOpenVdbReadsIt) {
  vdb::write_vdb(ball(24, 7.0f), dir_ / "v.vdb", {.compression = vdb::Compression::kBlosc});
  const std::string bytes = read_bytes(dir_ / "v.vdb");
  int refused = 0;
  // A chunk: its int64 size n, then Blosc's header: format version 2, type
  // size 4 (OpenVDB's), the size decompressed (the buffer's) in bytes 4..7
  // and the chunk's, n again, in 12..15.
  for (std::size_t at = 0; at + 24 <= bytes.size() && refused < 3; ++at) {
    std::int64_t n = 0;
    std::uint32_t buffer = 0, chunk = 0;
    std::memcpy(&n, bytes.data() + at, 8);
    std::memcpy(&buffer, bytes.data() + at + 12, 4);
    std::memcpy(&chunk, bytes.data() + at + 20, 4);
    if (n <= 0 || n > 100000 || chunk != n || buffer == 0 || bytes[at + 8] != 2 || bytes[at + 11] != 4) continue;
    std::string damaged = bytes;
    const std::int64_t raw = -10 * static_cast<std::int64_t>(buffer);
    std::memcpy(damaged.data() + at, &raw, 8);
    write_bytes(dir_ / "raw.vdb", damaged);
    expect_input_error(dir_ / "raw.vdb", "byte " + std::to_string(at) + ": grid \"");
    expect_input_error(dir_ / "raw.vdb",
                       ": raw chunk of " + std::to_string(-raw) + " bytes, expected " + std::to_string(buffer));
    ++refused;
  }
  EXPECT_EQ(refused, 3) << "fewer than 3 Blosc chunks found in the file";
}

// Hostile bytes: every truncation and many random corruptions of a small
// file either read or throw one of holefill's errors; nothing else escapes
// (and nothing crashes).
TEST_F(VdbErrors, DamagedBytesGiveHolefillErrorsOnly) {
  for (const vdb::Compression c : {vdb::Compression::kBlosc, vdb::Compression::kZip}) {
    vdb::write_vdb(ball(16, 4.0f), dir_ / "v.vdb", {.compression = c});
    const std::string bytes = read_bytes(dir_ / "v.vdb");
    const fs::path damaged = dir_ / "damaged.vdb";
    auto expect_holefill_error_or_volume = [&](const std::string& what) {
      try {
        vdb::read_vdb(damaged, {.max_memory_bytes = std::uint64_t{1} << 30});
      } catch (const InputError&) {
      } catch (const IoError&) {
      } catch (const ResourceError&) {
      } catch (const std::exception& e) {
        ADD_FAILURE() << what << ": " << typeid(e).name() << ": " << e.what();
      }
    };
    for (std::size_t size = 0; size < bytes.size(); size += 7) {
      write_bytes(damaged, bytes.substr(0, size));
      expect_holefill_error_or_volume("cut at " + std::to_string(size));
    }
    std::mt19937 rng(12);
    for (int trial = 0; trial < 400; ++trial) {
      std::string copy = bytes;
      const int flips = 1 + static_cast<int>(rng() % 3);
      for (int f = 0; f < flips; ++f) copy[rng() % copy.size()] = static_cast<char>(rng());
      write_bytes(damaged, copy);
      expect_holefill_error_or_volume("trial " + std::to_string(trial));
    }
  }
}

}  // namespace
}  // namespace holefill::test
