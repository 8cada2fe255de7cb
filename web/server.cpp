#include "web/server.h"

#include <httplib.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <charconv>
#include <cstring>
#include <deque>
#include <mutex>
#include <nlohmann/json.hpp>
#include <random>
#include <string_view>

#include "web/assets.h"

namespace holefill::web {

namespace {

using nlohmann::json;

// An error the client caused, with its HTTP status.
struct HttpError : std::runtime_error {
  int status;
  HttpError(int s, const std::string& message) : std::runtime_error(message), status(s) {}
};

std::string random_token() {
  std::random_device device;
  std::string token;
  static constexpr char kHex[] = "0123456789abcdef";
  for (int i = 0; i < 32; ++i) token += kHex[device() % 16];
  return token;
}

// Compares without an early exit, so the time taken says nothing about
// how much of a guess was right.
bool same_secret(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  unsigned char diff = 0;
  for (std::size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i]);
  return diff == 0;
}

bool is_loopback_host(std::string_view host) {
  std::string_view name = host;
  std::string_view port;
  if (host.starts_with('[')) {
    const std::size_t close = host.find(']');
    if (close == std::string_view::npos) return false;
    name = host.substr(0, close + 1);
    port = host.substr(close + 1);
  } else if (const std::size_t colon = host.find(':'); colon != std::string_view::npos) {
    name = host.substr(0, colon);
    port = host.substr(colon);
  }
  if (!port.empty()) {
    if (port.size() < 2 || port[0] != ':') return false;
    for (char c : port.substr(1))
      if (c < '0' || c > '9') return false;
  }
  return name == "127.0.0.1" || name == "localhost" || name == "[::1]";
}

bool is_loopback_address(std::string_view host) {
  return host == "127.0.0.1" || host == "::1" || host == "localhost" || host.starts_with("127.");
}

void send_json(httplib::Response& res, const json& body, int status = 200) {
  res.status = status;
  // Messages may quote a client's bytes, which need not be UTF-8.
  res.set_content(body.dump(-1, ' ', false, json::error_handler_t::replace), "application/json");
}

void send_error(httplib::Response& res, int status, const std::string& message) {
  send_json(res, json{{"error", message}}, status);
}

int int_param(const httplib::Request& req, const char* name) {
  if (!req.has_param(name)) throw HttpError(400, std::string("missing query parameter '") + name + "'");
  const std::string text = req.get_param_value(name);
  int value = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || ec != std::errc{} || ptr != text.data() + text.size())
    throw HttpError(400, std::string("query parameter '") + name + "': '" + text + "' is not an integer");
  return value;
}

std::string string_param(const httplib::Request& req, const char* name, const char* fallback) {
  return req.has_param(name) ? req.get_param_value(name) : std::string(fallback);
}

json parse_body(const httplib::Request& req) {
  json body;
  try {
    body = json::parse(req.body.empty() ? std::string("{}") : req.body);
  } catch (const json::parse_error& e) {
    throw HttpError(400, std::string("request body is not JSON: ") + e.what());
  }
  if (!body.is_object()) throw HttpError(400, "request body must be a JSON object");
  return body;
}

std::string string_field(const json& body, const char* name, std::optional<std::string> fallback = {}) {
  if (!body.contains(name)) {
    if (fallback) return *fallback;
    throw HttpError(400, std::string("field '") + name + "' is missing");
  }
  if (!body[name].is_string()) throw HttpError(400, std::string("field '") + name + "' must be a string");
  return body[name].get<std::string>();
}

int int_field(const json& body, const char* name, int fallback) {
  if (!body.contains(name)) return fallback;
  const json& v = body[name];
  if (!v.is_number_integer()) throw HttpError(400, std::string("field '") + name + "' must be an integer");
  const auto value = v.get<std::int64_t>();
  if (value < -(1LL << 30) || value > (1LL << 30))
    throw HttpError(400, std::string("field '") + name + "' is out of range");
  return static_cast<int>(value);
}

bool bool_field(const json& body, const char* name, bool fallback) {
  if (!body.contains(name)) return fallback;
  if (!body[name].is_boolean()) throw HttpError(400, std::string("field '") + name + "' must be true or false");
  return body[name].get<bool>();
}

std::optional<std::uint64_t> revision_field(const json& body) {
  if (!body.contains("revision") || body["revision"].is_null()) return std::nullopt;
  if (!body["revision"].is_number_unsigned()) throw HttpError(400, "field 'revision' must be an integer >= 0");
  return body["revision"].get<std::uint64_t>();
}

// A job's name, chosen by the page so that it can ask for the job's
// progress and cancel it: 1 to 64 letters, digits, '-' or '_'.
std::string job_name(std::string name) {
  if (name.empty() || name.size() > 64 || !std::all_of(name.begin(), name.end(), [](char c) {
        return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_';
      }))
    throw HttpError(400, "job: give 1 to 64 letters, digits, '-' or '_'");
  return name;
}

// What a browser without the token sees: a page in words, not JSON.
constexpr const char* kNoTokenPage = R"(<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>holefill view: open the printed URL</title></head>
<body style="font: 15px system-ui, sans-serif; margin: 3em; max-width: 40em">
<h1>holefill view needs its token</h1>
<p>This is the volume viewer of <code>holefill view</code>. It answers only the address it printed in its
terminal when it started, which ends in <code>?token=</code> and 32 letters and digits.</p>
<p>Open that address (copy it from the terminal). If the viewer was restarted, its old address no longer
works: use the new one it printed.</p>
</body></html>
)";

std::optional<Box> box_field(const json& body) {
  if (!body.contains("box") || body["box"].is_null()) return std::nullopt;
  const json& b = body["box"];
  if (!b.is_array() || b.size() != 6)
    throw HttpError(400, "field 'box' must be null or [x0, x1, y0, y1, z0, z1] (six integers)");
  int v[6];
  for (int i = 0; i < 6; ++i) {
    if (!b[i].is_number_integer())
      throw HttpError(400, "field 'box': entry " + std::to_string(i) + " is not an integer");
    const auto x = b[i].get<std::int64_t>();
    if (x < -(1LL << 30) || x > (1LL << 30))
      throw HttpError(400, "field 'box': entry " + std::to_string(i) + " is out of range");
    v[i] = static_cast<int>(x);
  }
  const Box box{v[0], v[1], v[2], v[3], v[4], v[5]};
  if (box.is_empty()) throw HttpError(400, "field 'box': a lower bound is above its upper bound");
  return box;
}

ops::Operator parse_operator(const std::string& name) {
  if (const ops::OperatorInfo* info = ops::find_operator(name)) return info->op;
  throw HttpError(400, "unknown operator '" + name + "' (" + ops::operator_names() + ")");
}

// The operator table (ops.h), which the page makes its buttons from.
json operators_json() {
  json rows = json::array();
  for (const ops::OperatorInfo& row : ops::kOperatorTable)
    rows.push_back({{"name", row.name},
                    {"kind", row.kind == ops::OperatorKind::kDiffusion ? "diffusion" : "sweep"},
                    {"max_count", row.max_count},
                    {"help", row.help}});
  return {{"operators", rows}};
}

json box_json(const std::optional<Box>& box) {
  if (!box) return nullptr;
  return json::array({box->x0, box->x1, box->y0, box->y1, box->z0, box->z1});
}

json entry_json(const view::LogEntry& e) {
  return {{"op", ops::operator_name(e.step.step.op)},
          {"sweeps", e.step.step.sweeps},
          {"box", box_json(e.step.box)},
          {"voxels_changed", e.voxels_changed}};
}

json site_json(const handles::RepairSite& site) {
  const Box& b = site.box;
  return {{"repair", site.repair == handles::Repair::kFill ? "fill" : "cut"},
          {"box", {b.x0, b.x1, b.y0, b.y1, b.z0, b.z1}},
          {"position_mm", {site.position_m.x * 1e3, site.position_m.y * 1e3, site.position_m.z * 1e3}},
          {"loop_mm", site.loop_m * 1e3},
          {"voxels", site.voxels}};
}

json summary_json(const view::Summary& s) {
  json log = json::array();
  for (const view::LogEntry& e : s.log) log.push_back(entry_json(e));
  return {{"dims", {s.dims.x, s.dims.y, s.dims.z}},
          {"voxel_size_mm", s.voxel_size_m * 1e3},
          {"origin_mm", {s.origin_m[0] * 1e3, s.origin_m[1] * 1e3, s.origin_m[2] * 1e3}},
          {"counts", {{"empty", s.empty}, {"unseen", s.unseen}, {"seen", s.seen}}},
          {"max_weight", s.max_weight},
          {"log", log},
          {"undo_depth", s.undo_depth},
          {"redo_depth", s.redo_depth},
          {"redo_next", s.redo_next ? entry_json(*s.redo_next) : json(nullptr)},
          {"revision", s.revision},
          {"unsaved", s.unsaved}};
}

// The topology report with the command line's keys (mesh::report_fields).
json report_json(const mesh::TopologyReport& r) {
  json j = json::object();
  mesh::write_report_fields(j, r);
  return j;
}

std::vector<std::uint8_t> mesh_binary(const view::MeshResult& m) {
  const auto nv = static_cast<std::uint32_t>(m.mesh.positions.size());
  const auto nf = static_cast<std::uint32_t>(m.mesh.triangles.size());
  const auto nb = static_cast<std::uint32_t>(m.boundary_edges.size());
  std::vector<std::uint8_t> out(12 + std::size_t{nv} * 12 + std::size_t{nf} * 12 + std::size_t{nb} * 8);
  std::uint8_t* p = out.data();
  auto put = [&p](const void* src, std::size_t n) {
    std::memcpy(p, src, n);
    p += n;
  };
  put(&nv, 4);
  put(&nf, 4);
  put(&nb, 4);
  for (const Vec3f& v : m.mesh.positions) {
    const float mm[3] = {v.x * 1e3f, v.y * 1e3f, v.z * 1e3f};
    put(mm, 12);
  }
  for (const auto& t : m.mesh.triangles) put(t.data(), 12);
  for (const auto& e : m.boundary_edges) put(e.data(), 8);
  return out;
}

// One piece of long work in flight, as /api/progress shows it.
struct Job {
  std::string name;
  std::string what;  // "mesh", "holes", "diffuse", "slices"
  std::atomic<bool> cancel{false};
  std::mutex mutex;  // guards stage and fraction
  std::string stage;
  double fraction = 0;
};

}  // namespace

struct Server::Impl {
  view::Session& session;
  ServerOptions opts;
  httplib::Server http;
  int port = 0;
  std::string token;
  std::string cookie_name;
  std::atomic<bool> stop_requested{false};

  std::mutex mesh_mutex;  // one extraction at a time; guards mesh_bin
  std::shared_ptr<const std::vector<std::uint8_t>> mesh_bin;

  std::mutex jobs_mutex;  // guards jobs and the last report
  std::vector<std::shared_ptr<Job>> jobs;
  std::string last_stage;
  double last_fraction = 0;
  std::deque<std::string> cancelled;  // names cancelled, the newest kCancelledKept
  static constexpr std::size_t kCancelledKept = 256;

  Impl(view::Session& s, ServerOptions o) : session(s), opts(std::move(o)) {}

  bool has_token(const httplib::Request& req) const {
    if (req.has_param("token") && same_secret(req.get_param_value("token"), token)) return true;
    if (req.has_header("X-Holefill-Token") && same_secret(req.get_header_value("X-Holefill-Token"), token)) return true;
    const std::string cookies = req.get_header_value("Cookie");
    const std::string key = cookie_name + "=";
    for (std::size_t at = 0; at < cookies.size();) {
      std::size_t end = cookies.find(';', at);
      if (end == std::string::npos) end = cookies.size();
      std::string_view item(cookies.data() + at, end - at);
      while (item.starts_with(' ')) item.remove_prefix(1);
      if (item.starts_with(key) && same_secret(item.substr(key.size()), token)) return true;
      at = end + 1;
    }
    return false;
  }

  // Runs a handler, turning every exception into an answer with a message:
  // the server must survive whatever a request holds.
  httplib::Server::Handler guarded(std::function<void(const httplib::Request&, httplib::Response&)> fn) {
    return [fn = std::move(fn)](const httplib::Request& req, httplib::Response& res) {
      try {
        fn(req, res);
      } catch (const HttpError& e) {
        send_error(res, e.status, e.what());
      } catch (const view::Cancelled& e) {
        send_json(res, {{"error", e.what()}, {"cancelled", true}}, 409);
      } catch (const view::Conflict& e) {
        send_json(res, {{"error", e.what()}, {"conflict", true}}, 409);
      } catch (const view::Exists& e) {
        send_json(res, {{"error", e.what()}, {"exists", true}}, 409);
      } catch (const ResourceError& e) {
        send_error(res, 507, e.what());
      } catch (const InputError& e) {
        send_error(res, 400, e.what());
      } catch (const json::exception& e) {
        send_error(res, 400, std::string("bad request: ") + e.what());
      } catch (const IoError& e) {
        send_error(res, 500, e.what());
      } catch (const std::exception& e) {
        send_error(res, 500, std::string("internal error: ") + e.what());
      }
    };
  }

  // Registers a job for its lifetime, named by the request (field or
  // parameter "job") or by the server.
  struct JobScope {
    Impl& impl;
    std::shared_ptr<Job> job;
    JobScope(Impl& i, std::string name, std::string what) : impl(i), job(std::make_shared<Job>()) {
      static std::atomic<std::uint64_t> counter{0};
      job->name = name.empty() ? "server-" + std::to_string(++counter) : job_name(std::move(name));
      job->what = std::move(what);
      std::lock_guard lock(impl.jobs_mutex);
      if (std::find(impl.cancelled.begin(), impl.cancelled.end(), job->name) != impl.cancelled.end())
        job->cancel = true;
      impl.jobs.push_back(job);
    }
    ~JobScope() {
      std::lock_guard lock(impl.jobs_mutex);
      std::erase(impl.jobs, job);
    }
    JobScope(const JobScope&) = delete;
    JobScope& operator=(const JobScope&) = delete;
    view::Work work() const {
      return {.progress =
                  [&impl = impl, job = job](std::string_view stage, double fraction) {
                    {
                      std::lock_guard lock(job->mutex);
                      job->stage = stage;
                      job->fraction = fraction;
                    }
                    std::lock_guard lock(impl.jobs_mutex);
                    impl.last_stage = stage;
                    impl.last_fraction = fraction;
                  },
              .cancel = &job->cancel};
    }
  };

  void routes();
};

void Server::Impl::routes() {
  http.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
    if (!is_loopback_host(req.get_header_value("Host"))) {
      send_error(res, 403, "the Host header must name a loopback address (127.0.0.1, localhost or [::1])");
      return httplib::Server::HandlerResponse::Handled;
    }
    if (!has_token(req)) {
      if (req.path.starts_with("/api/")) {
        send_error(res, 403, "missing or wrong token: open the URL that `holefill view` printed");
      } else {
        res.status = 403;
        res.set_content(kNoTokenPage, "text/html; charset=utf-8");
        res.set_header("Content-Security-Policy", "default-src 'none'; style-src 'unsafe-inline'");
      }
      return httplib::Server::HandlerResponse::Handled;
    }
    return httplib::Server::HandlerResponse::Unhandled;
  });
  // Every answer says which version of the volume it saw, so that a page
  // can tell when another tab changed it.
  http.set_post_routing_handler([this](const httplib::Request&, httplib::Response& res) {
    res.set_header("X-Holefill-Version", std::to_string(session.revision()));
  });
  http.set_error_handler([](const httplib::Request&, httplib::Response& res) {
    if (!res.body.empty()) return;
    if (res.status == 413)
      send_error(res, 413, "request body too large");
    else if (res.status == 404)
      send_error(res, 404, "no such path");
    else
      send_error(res, res.status, "request refused (HTTP " + std::to_string(res.status) + ")");
  });
  http.set_exception_handler([](const httplib::Request&, httplib::Response& res, const std::exception_ptr&) {
    send_error(res, 500, "internal error");
  });

  for (const Asset& asset : assets()) {
    // httplib's patterns are regular expressions: match the name literally.
    std::string pattern;
    for (char c : asset.path) {
      if (c == '.') pattern += '\\';
      pattern += c;
    }
    http.Get(pattern, [this, &asset](const httplib::Request&, httplib::Response& res) {
      const std::string type = std::string(asset.content_type) + "; charset=utf-8";
      res.set_content(reinterpret_cast<const char*>(asset.bytes.data()), asset.bytes.size(), type.c_str());
      res.set_header("Cache-Control", "no-store");
      res.set_header("X-Content-Type-Options", "nosniff");
      if (asset.path == "/") {
        res.set_header("Set-Cookie", cookie_name + "=" + token + "; Path=/; HttpOnly; SameSite=Strict");
        res.set_header("Content-Security-Policy",
                       "default-src 'self'; img-src 'self' blob:; script-src 'self'; style-src 'self'; "
                       "connect-src 'self'; frame-ancestors 'none'");
      }
    });
  }

  // Browsers ask for it unprompted; no icon, and no 404 in the console.
  http.Get("/favicon\\.ico", [](const httplib::Request&, httplib::Response& res) { res.status = 204; });

  http.Get("/api/info", guarded([this](const httplib::Request&, httplib::Response& res) {
             send_json(res, summary_json(session.summary()));
           }));

  http.Get("/api/operators",
           guarded([](const httplib::Request&, httplib::Response& res) { send_json(res, operators_json()); }));

  http.Get("/api/slice", guarded([this](const httplib::Request& req, httplib::Response& res) {
             const slice::Axis axis = slice::parse_axis(string_param(req, "axis", "z"), "axis");
             const slice::SliceView view = slice::parse_view(string_param(req, "view", "types"), "view");
             const int index = int_param(req, "index");
             const std::vector<std::uint8_t> png = session.slice_png(axis, index, view);
             res.set_content(reinterpret_cast<const char*>(png.data()), png.size(), "image/png");
             res.set_header("Cache-Control", "no-store");
           }));

  http.Get("/api/voxel", guarded([this](const httplib::Request& req, httplib::Response& res) {
             const view::Probe p = session.probe(int_param(req, "x"), int_param(req, "y"), int_param(req, "z"));
             static constexpr const char* kStates[] = {"EMPTY", "UNSEEN", "SEEN"};
             const Vec3f n = p.element.normal();
             json j = {{"index", {p.x, p.y, p.z}},
                       {"world_mm", p.world_mm},
                       {"state", kStates[static_cast<int>(p.element.state)]}};
             if (p.element.state == volume::State::kSeen) {
               j["distance_voxels"] = p.element.distance_voxels();
               j["weight"] = p.element.weight();
               j["normal"] = p.element.has_normal() ? json::array({n.x, n.y, n.z}) : json(nullptr);
             }
             send_json(res, j);
           }));

  http.Post("/api/apply", guarded([this](const httplib::Request& req, httplib::Response& res) {
              const json body = parse_body(req);
              ops::BoxedStep step;
              step.step.op = parse_operator(string_field(body, "op"));
              step.step.sweeps = int_field(body, "sweeps", 1);
              step.box = box_field(body);
              const JobScope job(*this, string_field(body, "job", ""), std::string(ops::operator_name(step.step.op)));
              const view::LogEntry entry = session.apply(step, job.work());
              send_json(res, {{"applied", entry_json(entry)}, {"summary", summary_json(session.summary())}});
            }));

  for (const bool is_undo : {true, false}) {
    http.Post(is_undo ? "/api/undo" : "/api/redo",
              guarded([this, is_undo](const httplib::Request& req, httplib::Response& res) {
                const std::optional<std::uint64_t> revision = revision_field(parse_body(req));
                const std::optional<view::LogEntry> step = is_undo ? session.undo(revision) : session.redo(revision);
                send_json(res, {{"done", step.has_value()},
                                {"step", step ? entry_json(*step) : json(nullptr)},
                                {"summary", summary_json(session.summary())}});
              }));
  }

  // The holes the cut closes, largest first: the page offers each box as
  // the selection (per-hole work, as `holefill ops --per-hole`).
  http.Get("/api/holes", guarded([this](const httplib::Request& req, httplib::Response& res) {
             const int limit = req.has_param("limit") ? int_param(req, "limit") : 100;
             if (limit < 1 || limit > 100000)
               throw HttpError(400, "limit: " + std::to_string(limit) + " not in [1, 100000]");
             const JobScope job(*this, string_param(req, "job", ""), "holes");
             const view::HoleList found = session.holes(static_cast<std::size_t>(limit), job.work());
             json list = json::array();
             for (const fill::Hole& h : found.holes) {
               const Box& b = h.box;
               list.push_back({{"id", h.id},
                               {"box", {b.x0, b.x1, b.y0, b.y1, b.z0, b.z1}},
                               {"center_mm", {h.center_m.x * 1e3, h.center_m.y * 1e3, h.center_m.z * 1e3}},
                               {"area_mm2", h.area_m2 * 1e6},
                               {"rim_voxels", h.rim_voxels}});
             }
             send_json(res, {{"holes", list}, {"total", found.total}, {"revision", found.revision}});
           }));

  http.Get("/api/recipe", guarded([this](const httplib::Request&, httplib::Response& res) {
             res.set_content(session.recipe(), "text/plain; charset=utf-8");
             res.set_header("Content-Disposition", "attachment; filename=\"recipe.txt\"");
           }));

  http.Post("/api/save", guarded([this](const httplib::Request& req, httplib::Response& res) {
              const json body = parse_body(req);
              const std::filesystem::path path =
                  session.save_volume(string_field(body, "path"), bool_field(body, "overwrite", false));
              send_json(res, {{"saved", path.filename().string()}});
            }));

  http.Post("/api/save-slices", guarded([this](const httplib::Request& req, httplib::Response& res) {
              const json body = parse_body(req);
              const std::string path = string_field(body, "path");
              const slice::Axis axis = slice::parse_axis(string_field(body, "axis", "z"), "axis");
              const slice::SliceView view = slice::parse_view(string_field(body, "view", "types"), "view");
              const JobScope job(*this, string_field(body, "job", ""), "slices");
              const int files =
                  session.save_slices(path, axis, view, job.work().progress, bool_field(body, "overwrite", false));
              send_json(res, {{"files", files}, {"folder", path}});
            }));

  http.Get("/api/progress", guarded([this](const httplib::Request&, httplib::Response& res) {
             std::lock_guard lock(jobs_mutex);
             json list = json::array();
             for (const auto& job : jobs) {
               std::lock_guard job_lock(job->mutex);
               list.push_back({{"job", job->name},
                               {"what", job->what},
                               {"stage", job->stage},
                               {"fraction", job->fraction},
                               {"cancelling", job->cancel.load()}});
             }
             send_json(res, {{"jobs", list}, {"stage", last_stage}, {"fraction", last_fraction}});
           }));

  // Cancels the named job (cooperatively: it stops at its next progress
  // report, and its own request answers 409 {"cancelled": true}). The name
  // is kept: the page's cancel may arrive before the job's own request.
  http.Post("/api/cancel", guarded([this](const httplib::Request& req, httplib::Response& res) {
              const std::string name = job_name(string_field(parse_body(req), "job"));
              bool found = false;
              std::lock_guard lock(jobs_mutex);
              cancelled.push_back(name);
              if (cancelled.size() > kCancelledKept) cancelled.pop_front();
              for (const auto& job : jobs)
                if (job->name == name) {
                  job->cancel = true;
                  found = true;
                }
              send_json(res, {{"cancelling", found}});
            }));

  http.Post("/api/mesh", guarded([this](const httplib::Request& req, httplib::Response& res) {
              const json body = parse_body(req);
              const std::string fill_name = string_field(body, "fill", "reconstruct");
              const view::MeshChoice fill = view::parse_mesh_choice(fill_name, "fill");
              const JobScope job(*this, string_field(body, "job", ""), "mesh");
              std::lock_guard lock(mesh_mutex);
              const view::MeshResult m = session.extract(fill, job.work());
              mesh_bin = std::make_shared<const std::vector<std::uint8_t>>(mesh_binary(m));
              json sites = json::array();
              for (const handles::RepairSite& site : m.handles_removed) sites.push_back(site_json(site));
              json kept = json::array();
              for (const handles::KeptHandle& k : m.handles_kept) {
                json site = site_json(k.handle.cheaper());
                site["reason"] = std::string(handles::name(k.reason));
                kept.push_back(site);
              }
              send_json(res, {{"report", report_json(m.report)},
                              {"seconds", m.seconds},
                              {"fill", fill_name},
                              {"handles_removed", sites},
                              {"handles_kept", kept},
                              {"revision", m.revision}});
            }));

  http.Get("/api/mesh.bin", guarded([this](const httplib::Request&, httplib::Response& res) {
             std::shared_ptr<const std::vector<std::uint8_t>> bin;
             {
               std::lock_guard lock(mesh_mutex);
               bin = mesh_bin;
             }
             if (!bin) throw HttpError(404, "no mesh yet: POST /api/mesh first");
             res.set_content(reinterpret_cast<const char*>(bin->data()), bin->size(), "application/octet-stream");
           }));
}

Server::Server(view::Session& session, ServerOptions opts) : impl_(std::make_unique<Impl>(session, std::move(opts))) {
  Impl& s = *impl_;
  if (!is_loopback_address(s.opts.host))
    throw InputError("view: host '" + s.opts.host + "' is not a loopback address; the viewer serves this machine only");
  if (s.opts.port < 0 || s.opts.port > 65535)
    throw InputError("--port: " + std::to_string(s.opts.port) + " not in [0, 65535]");
  if (s.opts.threads < 1) throw InputError("view: threads " + std::to_string(s.opts.threads) + " < 1");
  s.token = s.opts.token.empty() ? random_token() : s.opts.token;
  // httplib's default sets SO_REUSEPORT, which would let a second server
  // share the port unnoticed; SO_REUSEADDR alone allows a quick restart.
  s.http.set_socket_options([](socket_t sock) {
    int yes = 1;
    setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  });
  // Small answers go out at once (Nagle plus delayed ACK cost 40 ms a slice).
  s.http.set_tcp_nodelay(true);
  s.http.set_payload_max_length(s.opts.max_body_bytes);
  s.http.set_read_timeout(5, 0);
  s.http.set_write_timeout(30, 0);
  const int threads = s.opts.threads;
  s.http.new_task_queue = [threads] { return new httplib::ThreadPool(static_cast<std::size_t>(threads)); };
  if (s.opts.port == 0) {
    s.port = s.http.bind_to_any_port(s.opts.host);
  } else {
    s.port = s.http.bind_to_port(s.opts.host, s.opts.port) ? s.opts.port : -1;
  }
  if (s.port <= 0)
    throw IoError("view: cannot listen on " + s.opts.host + ":" + std::to_string(s.opts.port) +
                  " (in use, or not permitted)");
  s.cookie_name = "holefill_token_" + std::to_string(s.port);
  s.routes();
}

Server::~Server() = default;

int Server::port() const { return impl_->port; }
const std::string& Server::token() const { return impl_->token; }
std::string Server::url() const {
  return "http://127.0.0.1:" + std::to_string(impl_->port) + "/?token=" + impl_->token;
}

void Server::run() {
  if (impl_->stop_requested) return;
  impl_->http.listen_after_bind();
}

void Server::stop() {
  impl_->stop_requested = true;
  impl_->http.stop();
}

}  // namespace holefill::web
