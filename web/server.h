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
// everything else gets 403 (an HTML page saying to open the printed URL for
// a path outside /api/, JSON for the API). Static files come only from the
// embedded table (web/assets.h). Every answer carries the header
// X-Holefill-Version: the session's revision (view::Session::revision) as it
// answered, so that a page can see when another client changed the volume.
// The JSON API (all answers JSON unless said; errors are {"error": MESSAGE}
// with 400 for bad input, 404 unknown path, 409 for work cancelled
// ({"cancelled": true}), an undo or redo whose revision is not the
// session's ({"conflict": true}) or a save onto existing files without
// "overwrite" ({"exists": true}), 413 a body over
// ServerOptions::max_body_bytes, 500 a failed write, 507 work whose memory
// estimate exceeds the machine's default limit):
//   GET  /api/info                          Summary: dims, voxel size, counts, log, undo/redo depth, revision, unsaved
//   GET  /api/operators                     {"operators": [{name, kind: "sweep" | "diffusion", max_count, help}]}:
//                                           the operator table (ops.h), which the page's buttons come from
//   GET  /api/slice?axis=x|y|z&index=N&view=types|normals|weights|distance   image/png, 1 px a voxel
//   GET  /api/voxel?x=&y=&z=                the voxel: state, distance, weight, normal, world mm
//   POST /api/apply {"op": NAME, "sweeps": N, "box": [x0,x1,y0,y1,z0,z1] | null, "job": NAME?}
//                                           {"applied", "summary"}; a box not wholly inside the volume gets
//                                           400 (refused, never clipped); a step that changed nothing is
//                                           not logged (applied.voxels_changed 0)
//   POST /api/undo, /api/redo {"revision": N?}  {"done": bool, "step": the step undone/redone | null, "summary"};
//                                           with "revision", 409 unless the session is at that revision
//   GET  /api/holes?limit=N&job=NAME        {"holes": [{id, box, center_mm, area_mm2, rim_voxels}], "total",
//                                           "revision"}: the holes a min-cut of the volume closes, largest
//                                           first, the first N (default 100) of "total"
//   GET  /api/recipe                        text/plain: the log as a recipe file (holefill ops --recipe)
//   POST /api/save {"path": "rel/out.hfv", "overwrite": bool}  the volume, atomically, below the start folder
//   POST /api/save-slices {"path": "rel/folder", "axis": "z", "view": "types", "overwrite": bool, "job": NAME?}
//   GET  /api/progress                      {"jobs": [{job, what, stage, fraction, cancelling}], "stage",
//                                           "fraction"}: the work in flight, and the last report of any
//   POST /api/cancel {"job": NAME}          {"cancelling": bool}: stops that job at its next progress report
//   POST /api/mesh {"fill": "reconstruct"|"cut"|"vrip"|"none", "job": NAME?}  extracts (default reconstruct:
//                                           the default pipeline's mesh); {"report", "seconds", "fill",
//                                           "handles_removed": [{repair, box, position_mm, loop_mm, voxels}],
//                                           "handles_kept": [the same for each handle left (its cheaper repair),
//                                                            with "reason": why it was kept],
//                                           "revision"}
//   GET  /api/mesh.bin                      the last mesh: u32 V, F, B, then V*3 f32 (mm), F*3 u32, B*2 u32
// Long work (POST /api/mesh, GET /api/holes, diffusion in /api/apply,
// save-slices) is named by the client's "job" so that /api/progress and
// /api/cancel can refer to it.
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
