#pragma once
// holefill::web: the HTTP server of `holefill view` (cpp-httplib), a thin
// layer over view::Session. It listens on a loopback address only and
// answers a request only when
//   - its Host header names a loopback host (127.0.0.1, localhost, [::1],
//     any port), against DNS rebinding, and
//   - it carries the session's random token: the query parameter
//     `token`, the header `X-Holefill-Token`, or the cookie the page gets
//     when it is opened with the token (HttpOnly, SameSite=Strict, so a
//     page of another site cannot use it);
// everything else gets 403. Static files come only from the embedded table
// (web/assets.h). The JSON API (all answers JSON unless said; errors are
// {"error": MESSAGE} with 400 for bad input, 404 unknown path, 413 a body
// over ServerOptions::max_body_bytes, 500 a failed write):
//   GET  /api/info                          Summary: dims, voxel size, counts, log, undo/redo depth
//   GET  /api/slice?axis=x|y|z&index=N&view=types|normals|weights|distance   image/png, 1 px a voxel
//   GET  /api/voxel?x=&y=&z=                the voxel: state, distance, weight, normal, world mm
//   POST /api/apply {"op": NAME, "sweeps": N, "box": [x0,x1,y0,y1,z0,z1] | null}
//   POST /api/undo, /api/redo               {"done": bool, "summary": ...}
//   GET  /api/holes                         {"holes": [{id, box, center_mm, area_mm2, rim_voxels}]}: the holes
//                                           a min-cut of the volume closes, largest first (at most 100)
//   GET  /api/recipe                        text/plain: the log as a recipe file (holefill ops --recipe)
//   POST /api/save {"path": "rel/out.hfv"}  the volume, atomically, below the start folder
//   POST /api/save-slices {"path": "rel/folder", "axis": "z", "view": "types"}
//   GET  /api/progress                      {"stage", "fraction"} of a save-slices in flight
//   POST /api/mesh {"fill": "none"|"vrip"|"cut"}  extracts; topology report and counts
//   GET  /api/mesh.bin                      the last mesh: u32 V, F, B, then V*3 f32 (mm), F*3 u32, B*2 u32
#include <memory>
#include <string>

#include "view/view.h"

namespace holefill::web {

struct ServerOptions {
  std::string host = "127.0.0.1";        // a loopback address; anything else is refused (InputError)
  int port = 0;                          // [0, 65535]; 0 = a free port
  std::string token = {};                // empty = 32 random hex digits
  std::size_t max_body_bytes = 1 << 16;  // larger request bodies get 413
  int threads = 32;                      // request threads, >= 1; a browser keeps ~6 connections open per tab
};

class Server {
 public:
  // Binds the port (IoError if it cannot: in use, no permission).
  Server(view::Session& session, ServerOptions opts = {});
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  int port() const;
  const std::string& token() const;
  // http://127.0.0.1:PORT/?token=TOKEN
  std::string url() const;

  // Serves until stop(); returns then. Call once.
  void run();
  // Stops run() (from any thread; not from a signal handler).
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace holefill::web
