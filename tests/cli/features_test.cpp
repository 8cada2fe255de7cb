// The optional parts of a build (cmake/features.cmake: HOLEFILL_WITH_VDB,
// HOLEFILL_WITH_VIEWER) as the command line shows them: `holefill --help`
// ends by naming the parts built in and left out, and in a build without a
// part its commands are still listed, with their options, but refuse to
// run: one line on stderr naming the command and the option to configure
// with, exit 1 (a usage error), nothing written, before any work. The
// refusals are compiled only into a build without the part (configure with
// -DHOLEFILL_WITH_VDB=OFF -DHOLEFILL_WITH_VIEWER=OFF to run them); the
// commands themselves are tested in cli_test.cpp where the part is built.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "cli_harness.h"

namespace holefill::test {
namespace {

using CliFeatures = Cli;

TEST_F(CliFeatures, HelpEndsWithThePartsOfTheBuild) {
  const RunResult r = run_ok({"--help"});
  const std::string vdb = "OpenVDB (export-vdb, import-vdb)", viewer = "the viewer (view, reconstruct --view)";
  std::string expected;
  if (HOLEFILL_WITH_VDB && HOLEFILL_WITH_VIEWER) expected = "Built with " + vdb + " and " + viewer + ".";
  if (HOLEFILL_WITH_VDB && !HOLEFILL_WITH_VIEWER) expected = "Built with " + vdb + ", without " + viewer + ".";
  if (!HOLEFILL_WITH_VDB && HOLEFILL_WITH_VIEWER) expected = "Built with " + viewer + ", without " + vdb + ".";
  if (!HOLEFILL_WITH_VDB && !HOLEFILL_WITH_VIEWER) expected = "Built without " + vdb + " and " + viewer + ".";
  EXPECT_TRUE(r.out.ends_with("\n" + expected + "\n")) << r.out;
  // Every command stays listed, whatever the build has.
  for (const char* command : {"export-vdb", "import-vdb", "view", "reconstruct"})
    EXPECT_NE(r.out.find("\n  " + std::string(command) + " "), std::string::npos) << command << " not in:\n" << r.out;
}

#if !HOLEFILL_WITH_VDB || !HOLEFILL_WITH_VIEWER
// The refusal: exit 1 and exactly this line on stderr, nothing on stdout.
void expect_refused(const RunResult& r, const std::string& line) {
  EXPECT_EQ(r.status, 1) << describe(r);
  EXPECT_EQ(r.err, "holefill: " + line + "\n") << describe(r);
  EXPECT_EQ(r.out, "") << describe(r);
}
#endif

#if !HOLEFILL_WITH_VDB
TEST_F(CliFeatures, VdbCommandsSayTheBuildHasNoOpenVdb) {
  run_ok({"synth", "sphere", "-o", arg("s.hfv"), "--voxel", "0.25", "--views", "6"});
  expect_refused(run({"export-vdb", arg("s.hfv"), "-o", arg("s.vdb"), "--compression", "zip"}),
                 "export-vdb: this build has no OpenVDB support (configure with -DHOLEFILL_WITH_VDB=ON)");
  expect_no_output(at("s.vdb"));
  // Refused before the input is read: it need not exist.
  expect_refused(run({"import-vdb", arg("missing.vdb"), "-o", arg("v.hfv")}),
                 "import-vdb: this build has no OpenVDB support (configure with -DHOLEFILL_WITH_VDB=ON)");
  expect_no_output(at("v.hfv"));
  // The options stay: --help lists them.
  const RunResult help = run_ok({"export-vdb", "--help"});
  for (const char* option : {"VOL", "--output", "--compression", "--half", "--max-memory"})
    EXPECT_NE(help.out.find(option), std::string::npos) << option << " not in:\n" << help.out;
}
#endif

#if !HOLEFILL_WITH_VIEWER
TEST_F(CliFeatures, ViewerCommandsSayTheBuildHasNoViewer) {
  // Refused before the merge a .conf would start, or the volume is read:
  // neither need exist.
  expect_refused(run({"view", arg("scans.conf"), "--voxel", "0.5mm"}),
                 "view: this build has no viewer (configure with -DHOLEFILL_WITH_VIEWER=ON)");
  expect_refused(run({"view", arg("missing.hfv"), "--port", "0"}),
                 "view: this build has no viewer (configure with -DHOLEFILL_WITH_VIEWER=ON)");
  // reconstruct --view, before the pipeline: nothing is written.
  expect_refused(run({"reconstruct", arg("scans.conf"), "--voxel", "0.5mm", "-o", arg("b.ply"), "--view"}),
                 "reconstruct --view: this build has no viewer (configure with -DHOLEFILL_WITH_VIEWER=ON)");
  expect_no_output(at("b.ply"));
  // The options stay: --help lists them.
  const RunResult help = run_ok({"view", "--help"});
  for (const char* option : {"VOLUME", "--port", "--open", "--voxel", "--threads"})
    EXPECT_NE(help.out.find(option), std::string::npos) << option << " not in:\n" << help.out;
}
#endif

}  // namespace
}  // namespace holefill::test
