// Latency of the viewer's server, through HTTP on loopback as the page sees
// it: a slice along each axis at the middle of the volume, one sweep of
// erode on a 64^3 box at the centre plus the refreshed slice, and a mesh
// extraction. The volume is $HOLEFILL_VIEW_VOLUME (e.g. the dragon merged at
// 0.35 mm: `holefill merge .../dragonStandRight.conf --voxel 0.35mm -o
// dragon.hfv`), or a synthetic torus without it. Not part of the tests.
#include <benchmark/benchmark.h>
#include <httplib.h>

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <thread>

#include "bench_util.h"
#include "synth/synth.h"
#include "view/view.h"
#include "web/server.h"

namespace holefill::bench {
namespace {

struct Fixture {
  std::unique_ptr<view::Session> session;
  std::unique_ptr<web::Server> server;
  std::thread thread;
  std::unique_ptr<httplib::Client> client;
  Dims dims;

  Fixture() {
    const char* path = std::getenv("HOLEFILL_VIEW_VOLUME");
    volume::Volume vol = path ? volume::read_volume(path)
                              : synth::synthesize({.shape = shapes::Kind::kTorus, .voxel = 0.01f, .views = 6});
    dims = vol.dims();
    session = std::make_unique<view::Session>(std::move(vol),
                                              view::SessionOptions{.root = std::filesystem::temp_directory_path()});
    server = std::make_unique<web::Server>(*session, web::ServerOptions{.token = "bench"});
    thread = std::thread([this] { server->run(); });
    client = std::make_unique<httplib::Client>("127.0.0.1", server->port());
    client->set_keep_alive(true);
    while (!client->Get("/api/info?token=bench")) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ~Fixture() {
    server->stop();
    thread.join();
  }
  std::string slice(char axis, int index) {
    const auto r = client->Get("/api/slice?token=bench&view=types&axis=" + std::string(1, axis) +
                               "&index=" + std::to_string(index));
    if (!r || r->status != 200) std::abort();
    return r->body;
  }
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

void BM_Slice(benchmark::State& state) {
  Fixture& f = fixture();
  const int axis = static_cast<int>(state.range(0));
  const int n[3] = {f.dims.x, f.dims.y, f.dims.z};
  std::size_t bytes = 0;
  for (auto _ : state) bytes = f.slice("xyz"[axis], n[axis] / 2).size();
  state.SetLabel(std::string("axis ") + "xyz"[axis] + ", " + std::to_string(f.dims.x) + "x" + std::to_string(f.dims.y) +
                 "x" + std::to_string(f.dims.z));
  state.counters["png_bytes"] = static_cast<double>(bytes);
}
BENCHMARK(BM_Slice)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// The same without HTTP: rendering the slice, and encoding it as PNG.
void BM_SliceParts(benchmark::State& state) {
  Fixture& f = fixture();
  const int axis = static_cast<int>(state.range(0));
  const int n[3] = {f.dims.x, f.dims.y, f.dims.z};
  for (auto _ : state)
    benchmark::DoNotOptimize(
        f.session->slice_png(static_cast<slice::Axis>(axis), n[axis] / 2, slice::SliceView::kTypes));
  state.SetLabel(std::string("session only, axis ") + "xyz"[axis]);
}
BENCHMARK(BM_SliceParts)->Arg(0)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_SliceRenderOnly(benchmark::State& state) {
  Fixture& f = fixture();
  static const volume::Volume vol = volume::read_volume(std::getenv("HOLEFILL_VIEW_VOLUME"));
  const int axis = static_cast<int>(state.range(0));
  const int n[3] = {f.dims.x, f.dims.y, f.dims.z};
  for (auto _ : state)
    benchmark::DoNotOptimize(slice::render_slice(vol, static_cast<slice::Axis>(axis), n[axis] / 2,
                                                 slice::SliceView::kTypes,
                                                 {.scale = 1, .max_weight = 1, .legend = false}));
}
BENCHMARK(BM_SliceRenderOnly)->Arg(0)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// One erode sweep on the 64^3 box at the centre, then the z slice through
// it, as the page does after a click; each is undone outside the timing.
void BM_SweepAndSlice(benchmark::State& state) {
  Fixture& f = fixture();
  const int cx = f.dims.x / 2, cy = f.dims.y / 2, cz = f.dims.z / 2;
  const std::string body = "{\"op\": \"" + std::string(state.range(0) ? "dilate" : "erode") + "\", \"box\": [" +
                           std::to_string(cx - 32) + "," + std::to_string(cx + 31) + "," + std::to_string(cy - 32) +
                           "," + std::to_string(cy + 31) + "," + std::to_string(cz - 32) + "," +
                           std::to_string(cz + 31) + "]}";
  for (auto _ : state) {
    const auto r = f.client->Post("/api/apply?token=bench", body, "application/json");
    if (!r || r->status != 200) std::abort();
    f.slice('z', cz);
    state.PauseTiming();
    f.client->Post("/api/undo?token=bench", "", "application/json");
    state.ResumeTiming();
  }
  state.SetLabel(state.range(0) ? "dilate 64^3 + slice" : "erode 64^3 + slice");
  state.counters["peak_rss_MiB"] = peak_rss_bytes() / (1024.0 * 1024.0);
}
BENCHMARK(BM_SweepAndSlice)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Mesh(benchmark::State& state) {
  Fixture& f = fixture();
  double faces = 0;
  for (auto _ : state) {
    const auto r = f.client->Post("/api/mesh?token=bench", "{\"fill\": \"vrip\"}", "application/json");
    if (!r || r->status != 200) std::abort();
    const auto bin = f.client->Get("/api/mesh.bin?token=bench");
    faces = static_cast<double>(bin->body.size());
  }
  state.counters["mesh_bytes"] = faces;
  state.counters["peak_rss_MiB"] = peak_rss_bytes() / (1024.0 * 1024.0);
}
BENCHMARK(BM_Mesh)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);

}  // namespace
}  // namespace holefill::bench

BENCHMARK_MAIN();
