// A program outside the holefill tree, built against the installed package
// (find_package(holefill) or pkg-config): a double torus seen from 26 views,
// reconstructed by the default pipeline; prints the genus of the mesh and
// whether it is closed. tests/install/run.sh checks the output.
#include <holefill/pipeline/pipeline.h>
#include <holefill/synth/synth.h>

#include <cstdio>

int main() {
  using namespace holefill;
  try {
    synth::SynthOptions shape;
    shape.shape = shapes::Kind::kDoubleTorus;
    shape.voxel = 0.04f;
    const pipeline::ReconstructResult result = pipeline::reconstruct_volume(synth::synthesize(shape));
    std::printf("genus %lld closed %d\n", static_cast<long long>(result.report.genus.value_or(-1)),
                result.report.is_closed ? 1 : 0);
    return 0;
  } catch (const InputError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
}
