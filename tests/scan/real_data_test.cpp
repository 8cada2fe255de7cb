// The real Stanford scans: the .conf transforms align overlapping scans,
// and every dragon scan loads.
#include <gtest/gtest.h>

#include <string>

#include "scan/scan.h"
#include "scan_test_util.h"

namespace holefill::scan {
namespace {

const std::filesystem::path kBunnyConf = std::filesystem::path(HOLEFILL_DATA_DIR) / "bunny" / "scans" / "bun.conf";
const std::filesystem::path kDragonConf =
    std::filesystem::path(HOLEFILL_SHARED_DATA_DIR) / "stanford" / "dragon_stand" / "dragonStandRight.conf";

// The usual convention, p_world = R(q) p + t, written as the .conf one with
// the conjugate quaternion (R(q*) = R(q)^T).
RigidTransform usual_convention(const RigidTransform& x) { return {x.t, {-x.q[0], -x.q[1], -x.q[2], x.q[3]}}; }

struct Loaded {
  std::vector<RangeScan> scans;
  std::vector<RigidTransform> to_world;
};

const Loaded& bunny() {
  static const Loaded loaded = [] {
    Loaded l;
    for (const ConfEntry& e : read_conf(kBunnyConf)) {
      l.scans.push_back(read_range_scan(e.file));
      l.to_world.push_back(e.to_world);
    }
    return l;
  }();
  return loaded;
}

// For each scan, the fraction of its points (every 4th, for speed) that lie
// within 1 mm of a point of another scan, all mapped to the world with
// `convention`; the last entry is the fraction over all scans.
template <typename Convention>
std::vector<double> overlap(Convention convention) {
  const Loaded& l = bunny();
  testing::PointHash hash(0.001f);
  for (std::size_t s = 0; s < l.scans.size(); ++s) {
    const RigidTransform x = convention(l.to_world[s]);
    for (const Vec3f& p : l.scans[s].points) hash.insert(x.to_world(p), static_cast<int>(s));
  }
  std::vector<double> fractions;
  std::size_t all_near = 0, all_total = 0;
  for (std::size_t s = 0; s < l.scans.size(); ++s) {
    const RigidTransform x = convention(l.to_world[s]);
    std::size_t near = 0, total = 0;
    for (std::size_t i = 0; i < l.scans[s].points.size(); i += 4, ++total)
      near += hash.has_point_within(x.to_world(l.scans[s].points[i]), static_cast<int>(s));
    fractions.push_back(static_cast<double>(near) / total);
    all_near += near;
    all_total += total;
  }
  fractions.push_back(static_cast<double>(all_near) / all_total);
  return fractions;
}

const auto kConf = [](const RigidTransform& x) { return x; };

TEST(ScanBunny, ConfListsTenScans) {
  const auto entries = read_conf(kBunnyConf);
  ASSERT_EQ(entries.size(), 10u);
  EXPECT_EQ(entries[0].file.filename(), "bun000.ply");
  EXPECT_EQ(entries[0].line, 2);
}

TEST(ScanBunny, TransposedRotationAlignsOverlappingScans) {
  // Measured: 96% of all points (99% of each turntable scan's) lie within
  // 1 mm of another scan with R^T; with R, 2.5% overall and about 5% at most.
  const std::vector<double> with_transpose = overlap(kConf);
  const std::vector<double> with_usual = overlap(usual_convention);
  const Loaded& l = bunny();
  for (std::size_t s = 0; s < l.scans.size(); ++s) {
    // chin.ply sees the underside, which few other scans cover.
    if (l.scans[s].name != "chin.ply") {
      EXPECT_GT(with_transpose[s], 0.95) << l.scans[s].name;
    }
    EXPECT_LT(with_usual[s], 0.1) << l.scans[s].name;
  }
  EXPECT_GT(with_transpose.back(), 0.9);
  EXPECT_LT(with_usual.back(), 0.1);
}

TEST(ScanBunny, NeighbouringTurntableScansOverlapByAboutNinetyPercent) {
  const Loaded& l = bunny();
  const auto fraction = [&](const std::string& a, const std::string& b) {
    std::size_t ia = 0, ib = 0;
    for (std::size_t s = 0; s < l.scans.size(); ++s) {
      if (l.scans[s].name == a) ia = s;
      if (l.scans[s].name == b) ib = s;
    }
    testing::PointHash hash(0.001f);
    for (const Vec3f& p : l.scans[ib].points) hash.insert(l.to_world[ib].to_world(p));
    std::size_t near = 0, total = 0;
    for (std::size_t i = 0; i < l.scans[ia].points.size(); i += 4, ++total)
      near += hash.has_point_within(l.to_world[ia].to_world(l.scans[ia].points[i]));
    return static_cast<double>(near) / total;
  };
  EXPECT_GT(fraction("bun045.ply", "bun000.ply"), 0.9);
  EXPECT_GT(fraction("bun000.ply", "bun045.ply"), 0.85);
}

TEST(ScanBunny, LoadScansTriangulatesEveryScanWithItsTransform) {
  std::vector<double> fractions;
  const auto scans = load_scans(kBunnyConf, {}, [&](std::string_view, double f) { fractions.push_back(f); });
  ASSERT_EQ(scans.size(), 10u);
  ASSERT_FALSE(fractions.empty());
  EXPECT_EQ(fractions.back(), 1.0);
  const auto entries = read_conf(kBunnyConf);
  for (std::size_t i = 0; i < scans.size(); ++i) {
    EXPECT_EQ(scans[i].scan.name, entries[i].file.filename().string());
    EXPECT_EQ(scans[i].to_world.q, entries[i].to_world.q);
    EXPECT_GT(scans[i].mesh.mesh.face_count(), scans[i].scan.points.size());
    // Cyberware spacing is about half a millimetre.
    EXPECT_GT(scans[i].mesh.grid_spacing_m, 0.0003f);
    EXPECT_LT(scans[i].mesh.grid_spacing_m, 0.0012f);
    for (const Vec3f& n : scans[i].mesh.normals) ASSERT_GE(n.z, -1e-6f) << scans[i].scan.name;
  }
}

TEST(ScanDragon, AllFifteenScansLoad) {
  if (!std::filesystem::exists(kDragonConf)) GTEST_SKIP() << kDragonConf << " missing";
  const auto scans = load_scans(kDragonConf);
  ASSERT_EQ(scans.size(), 15u);
  for (const AlignedScan& s : scans) {
    EXPECT_GT(s.scan.points.size(), 10000u) << s.scan.name;
    EXPECT_GT(s.mesh.mesh.face_count(), s.scan.points.size()) << s.scan.name;
  }
}

TEST(ScanLoadScans, MissingScanNamesTheConfLine) {
  testing::TempDir dir("load");
  testing::write_text(dir / "scans.conf", "camera 0 0 0 0 0 0 1\n\nbmesh gone.ply 0 0 0 0 0 0 1\n");
  try {
    load_scans(dir / "scans.conf");
    FAIL() << "no error";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind("scans.conf:3: scan file '", 0), 0u) << what;
    EXPECT_NE(what.find("gone.ply' not found"), std::string::npos) << what;
  }
}

TEST(ScanLoadScans, MalformedScanErrorPropagates) {
  testing::TempDir dir("load");
  testing::write_text(dir / "scans.conf", "bmesh bad.ply 0 0 0 0 0 0 1\n");
  testing::write_text(dir / "bad.ply",
                      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                      "property float z\nelement range_grid 1\nproperty list uchar int vertex_indices\n"
                      "end_header\n0 0 0\n1 0\n");
  try {
    load_scans(dir / "scans.conf");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "bad.ply: obj_info num_cols missing");
  }
}

}  // namespace
}  // namespace holefill::scan
