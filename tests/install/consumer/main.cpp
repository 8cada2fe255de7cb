// A program outside the holefill tree, built against the installed package
// (find_package(holefill) or pkg-config): a double torus seen from 26 views,
// reconstructed by the default pipeline; prints the genus of the mesh and
// whether it is closed, then whether its volume survives a round trip
// through OpenVDB (holefill::vdb, which links OpenVDB), where holefill was
// built with it (its header is installed). tests/install/run.sh checks the
// output.
#include <holefill/pipeline/pipeline.h>
#include <holefill/synth/synth.h>
#if __has_include(<holefill/vdb/vdb.h>)
#include <holefill/vdb/vdb.h>
#define CONSUMER_WITH_VDB 1
#endif

#include <unistd.h>
#include <cstdio>
#include <filesystem>
#include <string>

int main() {
  using namespace holefill;
  try {
    synth::SynthOptions shape;
    shape.shape = shapes::Kind::kDoubleTorus;
    shape.voxel = 0.04f;
    const volume::Volume volume = synth::synthesize(shape);
    const pipeline::ReconstructResult result = pipeline::reconstruct_volume(volume);
    std::printf("genus %lld closed %d", static_cast<long long>(result.report.genus.value_or(-1)),
                result.report.is_closed ? 1 : 0);
#ifdef CONSUMER_WITH_VDB
    const std::filesystem::path path =
        std::filesystem::temp_directory_path() / ("holefill_consumer_" + std::to_string(::getpid()) + ".vdb");
    vdb::write_vdb(volume, path);
    const volume::VolumeStats before = volume::volume_stats(volume), after = volume::volume_stats(vdb::read_vdb(path));
    std::filesystem::remove(path);
    const bool same = before.empty == after.empty && before.unseen == after.unseen && before.seen == after.seen;
    std::printf(" vdb %d", same ? 1 : 0);
#endif
    std::printf("\n");
    return 0;
  } catch (const InputError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
}
