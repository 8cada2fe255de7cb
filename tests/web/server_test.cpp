// Every endpoint of the viewer's server (web/server.h), in process on a free
// port, through a real HTTP client: the token and Host checks, the fixed
// static set, each API call's answer and its errors, and a storm of
// malformed and oversized requests after which the server still answers
// and the volume is unchanged.
#include "web/server.h"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <httplib.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <random>
#include <thread>

#include "pipeline/pipeline.h"
#include "synth/synth.h"
#include "volume/temp_dir.h"

namespace holefill::web {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A server on a free port over a small torus, served from a thread.
class ServerTest : public ::testing::Test {
 protected:
  ServerTest()
      : original_(synth::synthesize({.shape = shapes::Kind::kTorus, .voxel = 0.08f, .views = 4})),
        session_(original_, {.root = root()}),
        server_(session_, {.token = "testtoken"}),
        thread_([this] { server_.run(); }),
        client_("127.0.0.1", server_.port()) {
    client_.set_read_timeout(30, 0);
    for (int i = 0; i < 200; ++i) {  // until it listens
      if (client_.Get("/api/info?token=testtoken")) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  ~ServerTest() override {
    server_.stop();
    thread_.join();
  }
  fs::path root() const { return (dir_ / "x").parent_path(); }

  httplib::Headers auth() const { return {{"X-Holefill-Token", "testtoken"}}; }
  httplib::Result get(const std::string& path) { return client_.Get(path, auth()); }
  httplib::Result post(const std::string& path, const std::string& body) {
    return client_.Post(path, auth(), body, "application/json");
  }
  static std::string error_of(const httplib::Result& r) {
    const json j = json::parse(r->body, nullptr, false);
    return j.is_object() && j.contains("error") ? j["error"].get<std::string>() : std::string();
  }
  void expect_4xx_with_message(const httplib::Result& r, const std::string& what) {
    ASSERT_TRUE(r) << what;
    EXPECT_GE(r->status, 400) << what;
    EXPECT_LT(r->status, 500) << what << ": " << r->body;
    EXPECT_FALSE(error_of(r).empty()) << what << ": " << r->body;
  }

  test::TempDir dir_;
  volume::Volume original_;
  view::Session session_;
  Server server_;
  std::thread thread_;
  httplib::Client client_;
};

TEST_F(ServerTest, RefusesRequestsWithoutTheToken) {
  for (const char* path : {"/api/info", "/api/slice?axis=z&index=0", "/api/nonexistent"}) {
    const auto r = client_.Get(path);
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 403) << path;
    EXPECT_NE(error_of(r).find("token"), std::string::npos) << path;
  }
  // A browser opening the page without the token gets a page in words.
  for (const char* path : {"/", "/app.js", "/nonexistent"}) {
    const auto r = client_.Get(path);
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 403) << path;
    EXPECT_EQ(r->get_header_value("Content-Type").rfind("text/html", 0), 0u) << path;
    EXPECT_NE(r->body.find("Open that address"), std::string::npos) << path;
    EXPECT_EQ(r->body.find("testtoken"), std::string::npos) << path;
  }
  EXPECT_EQ(client_.Get("/api/info?token=testtoke")->status, 403);
  EXPECT_EQ(client_.Get("/api/info?token=testtokenx")->status, 403);
  EXPECT_EQ(client_.Get("/api/info", {{"X-Holefill-Token", "wrong"}})->status, 403);
  EXPECT_EQ(client_.Get("/api/info", {{"Cookie", "holefill_token_1=testtoken"}})->status,
            403);  // another port's cookie
  EXPECT_EQ(client_.Post("/api/apply", R"({"op":"erode"})", "application/json")->status, 403);
  EXPECT_EQ(session_.summary().revision, 0u);
}

TEST_F(ServerTest, RefusesForeignHostHeaders) {
  for (const char* host : {"evil.example", "evil.example:80", "127.0.0.1.evil.example", "localhost.evil", "[::2]:80",
                           "127.0.0.1:80x", ""}) {
    const auto r = client_.Get("/api/info?token=testtoken", {{"Host", host}});
    ASSERT_TRUE(r) << host;
    EXPECT_EQ(r->status, 403) << host;
  }
  for (const char* host : {"127.0.0.1", "localhost:8080", "[::1]:1234"})
    EXPECT_EQ(client_.Get("/api/info?token=testtoken", {{"Host", host}})->status, 200) << host;
}

TEST_F(ServerTest, PageSetsAStrictCookieThatAuthorisesTheRest) {
  const auto page = client_.Get("/?token=testtoken");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_NE(page->body.find("<title>holefill view</title>"), std::string::npos);
  const std::string cookie = page->get_header_value("Set-Cookie");
  const std::string name = "holefill_token_" + std::to_string(server_.port());
  EXPECT_EQ(cookie.rfind(name + "=testtoken;", 0), 0u) << cookie;
  EXPECT_NE(cookie.find("HttpOnly"), std::string::npos);
  EXPECT_NE(cookie.find("SameSite=Strict"), std::string::npos);
  EXPECT_FALSE(page->get_header_value("Content-Security-Policy").empty());
  const auto js = client_.Get("/app.js", {{"Cookie", "other=1; " + name + "=testtoken"}});
  ASSERT_TRUE(js);
  EXPECT_EQ(js->status, 200);
  EXPECT_EQ(js->get_header_value("Content-Type").rfind("text/javascript", 0), 0u);
}

TEST_F(ServerTest, ServesOnlyTheEmbeddedFiles) {
  for (const char* path : {"/app.js", "/mesh_view.js", "/style.css", "/three.module.min.js", "/OrbitControls.js"}) {
    const auto r = get(path);
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 200) << path;
    EXPECT_GT(r->body.size(), 100u) << path;
  }
  EXPECT_EQ(get("/OrbitControls.js")->body.find("from 'three'"), std::string::npos);
  for (const char* path : {"/../CMakeLists.txt", "/%2e%2e/%2e%2e/etc/passwd", "/etc/passwd", "/web/page/app.js",
                           "/app.js/", "//app.js", "/index.html", "/node_modules/three/package.json", "/api/../app.js",
                           "/api", "/appXjs", "/three-module.min.js"}) {
    const auto r = get(path);
    ASSERT_TRUE(r) << path;
    EXPECT_TRUE(r->status == 404 || r->status == 400) << path << " -> " << r->status;
    EXPECT_EQ(r->body.find("root:"), std::string::npos);
  }
}

TEST_F(ServerTest, InfoSliceAndVoxel) {
  const auto info = get("/api/info");
  ASSERT_TRUE(info);
  ASSERT_EQ(info->status, 200);
  const json j = json::parse(info->body);
  const Dims d = original_.dims();
  EXPECT_EQ(j["dims"], json::array({d.x, d.y, d.z}));
  const volume::VolumeStats stats = volume::volume_stats(original_);
  EXPECT_EQ(j["counts"]["empty"], stats.empty);
  EXPECT_EQ(j["counts"]["unseen"], stats.unseen);
  EXPECT_EQ(j["counts"]["seen"], stats.seen);
  EXPECT_NEAR(j["voxel_size_mm"].get<double>(), 80.0, 1e-3);

  for (const char* view : {"types", "normals", "weights", "distance"}) {
    const auto png = get(std::string("/api/slice?axis=y&index=4&view=") + view);
    ASSERT_TRUE(png);
    EXPECT_EQ(png->status, 200) << view;
    EXPECT_EQ(png->get_header_value("Content-Type"), "image/png");
    EXPECT_EQ(png->body.substr(1, 3), "PNG");
  }
  expect_4xx_with_message(get("/api/slice?axis=z&index=" + std::to_string(d.z)), "index past the end");
  EXPECT_NE(error_of(get("/api/slice?axis=z&index=-1")).find("not in [0, " + std::to_string(d.z - 1) + "]"),
            std::string::npos);
  expect_4xx_with_message(get("/api/slice?axis=w&index=0"), "bad axis");
  expect_4xx_with_message(get("/api/slice?axis=z&index=0&view=colour"), "bad view");
  expect_4xx_with_message(get("/api/slice?axis=z"), "no index");
  expect_4xx_with_message(get("/api/slice?axis=z&index=1e3"), "index not an integer");
  expect_4xx_with_message(get("/api/slice?axis=z&index=99999999999999"), "index overflow");

  std::vector<volume::Element> line(static_cast<std::size_t>(d.x));
  original_.read_line(d.y / 2, d.z / 2, line);
  int seen = 0;
  for (int x = 0; x < d.x; ++x) {
    const json v = json::parse(
        get("/api/voxel?x=" + std::to_string(x) + "&y=" + std::to_string(d.y / 2) + "&z=" + std::to_string(d.z / 2))
            ->body);
    static const char* kStates[] = {"EMPTY", "UNSEEN", "SEEN"};
    EXPECT_EQ(v["state"], kStates[static_cast<int>(line[x].state)]);
    if (line[x].state == volume::State::kSeen) {
      ++seen;
      EXPECT_FLOAT_EQ(v["distance_voxels"].get<float>(), line[x].distance_voxels());
      EXPECT_FLOAT_EQ(v["weight"].get<float>(), line[x].weight());
    }
  }
  EXPECT_GT(seen, 0);
  expect_4xx_with_message(get("/api/voxel?x=0&y=0&z=" + std::to_string(d.z)), "voxel outside");
  expect_4xx_with_message(get("/api/voxel?x=0&y=0"), "voxel missing z");
}

TEST_F(ServerTest, ApplyUndoRedoRecipeAndSave) {
  const Box box{5, 30, 4, 36, 0, 17};
  volume::Volume expected = original_;
  const std::int64_t changed = ops::sweep(expected, ops::Operator::kErode, {.box = box}).voxels_changed;
  ASSERT_GT(changed, 0);

  auto r = post("/api/apply", R"({"op": "erode", "sweeps": 1, "box": [5, 30, 4, 36, 0, 17]})");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  json j = json::parse(r->body);
  EXPECT_EQ(j["applied"]["voxels_changed"], changed);
  EXPECT_EQ(j["summary"]["counts"]["unseen"], volume::volume_stats(expected).unseen);
  EXPECT_EQ(j["summary"]["undo_depth"], 1);

  j = json::parse(post("/api/undo", "")->body);
  EXPECT_TRUE(j["done"]);
  EXPECT_EQ(j["summary"]["counts"]["unseen"], volume::volume_stats(original_).unseen);
  j = json::parse(post("/api/undo", "")->body);
  EXPECT_FALSE(j["done"]);
  j = json::parse(post("/api/redo", "")->body);
  EXPECT_TRUE(j["done"]);
  EXPECT_EQ(j["summary"]["counts"]["unseen"], volume::volume_stats(expected).unseen);

  const auto recipe = get("/api/recipe");
  ASSERT_EQ(recipe->status, 200);
  EXPECT_NE(recipe->body.find("\nerode:1 box=5:30,4:36,0:17\n"), std::string::npos) << recipe->body;

  r = post("/api/save", R"({"path": "saved.hfv"})");
  ASSERT_EQ(r->status, 200) << r->body;
  volume::write_volume(expected, dir_ / "expected.hfv");
  EXPECT_EQ(read_bytes(dir_ / "saved.hfv"), read_bytes(dir_ / "expected.hfv"));

  for (const char* bad : {R"({"path": "../x.hfv"})", R"({"path": "/tmp/x.hfv"})", R"({"path": "x.png"})",
                          R"({"path": 3})", R"({})", R"({"path": ""})"})
    expect_4xx_with_message(post("/api/save", bad), bad);
  EXPECT_EQ(post("/api/save", R"({"path": "no/such/folder/x.hfv"})")->status, 500);
  EXPECT_FALSE(error_of(post("/api/save", R"({"path": "no/such/folder/x.hfv"})")).empty());
}

TEST_F(ServerTest, SaveSlicesProgressAndMesh) {
  auto r = post("/api/save-slices", R"({"path": "slices", "axis": "x", "view": "normals"})");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  EXPECT_EQ(json::parse(r->body)["files"], original_.dims().x);
  EXPECT_TRUE(fs::exists(dir_ / "slices" / "slice_x_00000.png"));
  const json p = json::parse(get("/api/progress")->body);
  EXPECT_EQ(p["fraction"], 1.0);
  expect_4xx_with_message(post("/api/save-slices", R"({"path": "../s", "axis": "x"})"), "slices outside");
  expect_4xx_with_message(post("/api/save-slices", R"({"path": "s", "axis": "q"})"), "slices bad axis");

  EXPECT_EQ(get("/api/mesh.bin")->status, 404);
  r = post("/api/mesh", R"({"fill": "none"})");
  ASSERT_EQ(r->status, 200) << r->body;
  const json rep = json::parse(r->body)["report"];
  EXPECT_FALSE(rep["closed"]);
  const auto bin = get("/api/mesh.bin");
  ASSERT_EQ(bin->status, 200);
  std::uint32_t header[3];
  ASSERT_GE(bin->body.size(), 12u);
  std::memcpy(header, bin->body.data(), 12);
  EXPECT_EQ(header[0], rep["vertices"].get<std::uint32_t>());
  EXPECT_EQ(header[1], rep["faces"].get<std::uint32_t>());
  EXPECT_EQ(header[2], rep["boundary_edges"].get<std::uint32_t>());
  EXPECT_EQ(bin->body.size(), 12u + header[0] * 12u + header[1] * 12u + header[2] * 8u);
  r = post("/api/mesh", R"({"fill": "vrip"})");
  EXPECT_EQ(json::parse(r->body)["report"]["genus"], 1);
  EXPECT_TRUE(json::parse(r->body)["report"]["closed"]);
  expect_4xx_with_message(post("/api/mesh", R"({"fill": "fan"})"), "unknown fill");
}

// Hundreds of bad requests; then the server still answers and the volume
// is exactly as it was.
TEST_F(ServerTest, SurvivesAStormOfMalformedRequests) {
  std::vector<std::string> bodies = {"",
                                     "{",
                                     "}",
                                     "null",
                                     "[]",
                                     "42",
                                     "\"erode\"",
                                     "{\"op\": }",
                                     "{\"op\": \"erode\",}",
                                     R"({"op": "frobnicate"})",
                                     R"({"op": 7})",
                                     R"({"op": null})",
                                     R"({"op": ["erode"]})",
                                     R"({"op": "erode", "sweeps": "1"})",
                                     R"({"op": "erode", "sweeps": 1.5})",
                                     R"({"op": "erode", "sweeps": 0})",
                                     R"({"op": "erode", "sweeps": -3})",
                                     R"({"op": "erode", "sweeps": 65})",
                                     R"({"op": "erode", "sweeps": 1e30})",
                                     R"({"op": "erode", "sweeps": 99999999999999999999})",
                                     R"({"op": "diffuse", "sweeps": 65})",
                                     R"({"op": "erode", "box": [1, 2, 3]})",
                                     R"({"op": "erode", "box": "0:1,0:1,0:1"})",
                                     R"({"op": "erode", "box": [5, 1, 0, 1, 0, 1]})",
                                     R"({"op": "erode", "box": [1000, 2000, 0, 1, 0, 1]})",
                                     R"({"op": "erode", "box": [-9, -5, 0, 1, 0, 1]})",
                                     R"({"op": "erode", "box": [0, 1, 0, 1, 0, 1.5]})",
                                     R"({"op": "erode", "box": [0, 1, 0, 1, 0, 99999999999]})",
                                     R"({"op": "erode", "box": {"x0": 1}})",
                                     "\xff\xfe\x00garbage",
                                     std::string(1000, '['),
                                     std::string(5000, '{') + std::string(5000, '}'),
                                     R"({"op": "erode\u0000"})",
                                     R"({"op": "ERODE"})"};
  std::mt19937 rng(7);
  for (int i = 0; i < 150; ++i) {
    std::string junk(static_cast<std::size_t>(rng() % 300), ' ');
    for (char& c : junk) c = static_cast<char>(rng() % 256);
    bodies.push_back(junk);
  }
  int answered = 0;
  for (const std::string& body : bodies) {
    expect_4xx_with_message(post("/api/apply", body), "apply " + body.substr(0, 40));
    ++answered;
  }
  const std::vector<std::pair<std::string, std::vector<std::string>>> others = {
      {"/api/save",
       {"{", "[1]", R"({"path": 1})", R"({"path": ["a"]})", R"({"path": "s"})", R"({"path": "../s.hfv"})"}},
      {"/api/save-slices",
       {"{", "[1]", R"({"path": 1})", R"({"axis": 1, "path": "s"})", R"({"path": "s", "view": "x"})"}},
      {"/api/mesh", {"{", "[1]", R"({"fill": 1})", R"({"fill": "cubes"})", R"({"fill": null})"}}};
  for (const auto& [path, list] : others)
    for (const std::string& body : list) {
      expect_4xx_with_message(post(path, body), path + " " + body);
      ++answered;
    }
  for (int i = 0; i < 100; ++i) {
    const std::string q = "/api/slice?axis=" + std::string(1, static_cast<char>('a' + rng() % 26)) +
                          "&index=" + std::to_string(static_cast<int>(rng())) + "&view=v" + std::to_string(i);
    expect_4xx_with_message(get(q), q);
    ++answered;
  }
  // Bodies over the limit: 413 with a message, not read into memory.
  const std::string big(200000, 'x');
  for (int i = 0; i < 5; ++i) {
    const auto r = post("/api/apply", big);
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 413);
    EXPECT_FALSE(error_of(r).empty()) << r->body;
  }
  // Raw garbage on the socket: bad request lines, a lying Content-Length,
  // a client that goes away.
  for (const std::string& raw :
       {std::string("GARBAGE\r\n\r\n"), std::string("GET /api/info HTTP/9.9\r\n\r\n"),
        std::string(
            "POST /api/apply?token=testtoken HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 99999999999\r\n\r\n{"),
        std::string("POST /api/apply?token=testtoken HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 50\r\n\r\n{\"op\""),
        std::string(70000, 'A'), std::string("GET /") + std::string(100000, 'a') + " HTTP/1.1\r\n\r\n"}) {
    const int fd = socket(AF_INET, SOCK_STREAM, 0);
    ASSERT_GE(fd, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(static_cast<std::uint16_t>(server_.port()));
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ASSERT_EQ(connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
    timeval tv{2, 0};
    setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    (void)!send(fd, raw.data(), raw.size(), MSG_NOSIGNAL);
    char buf[256];
    (void)!recv(fd, buf, sizeof buf, 0);
    close(fd);
  }
  EXPECT_GE(answered, 300);

  const auto info = get("/api/info");
  ASSERT_TRUE(info);
  EXPECT_EQ(info->status, 200);
  const json j = json::parse(info->body);
  EXPECT_EQ(j["revision"], 0);
  EXPECT_TRUE(j["log"].empty());
  ASSERT_EQ(post("/api/save", R"({"path": "after.hfv"})")->status, 200);
  volume::write_volume(original_, dir_ / "original.hfv");
  EXPECT_EQ(read_bytes(dir_ / "after.hfv"), read_bytes(dir_ / "original.hfv"));
}

TEST_F(ServerTest, TwoClientsApplyingAtOnceKeepTheHistoryConsistent) {
  std::vector<std::thread> clients;
  for (int t = 0; t < 2; ++t)
    clients.emplace_back([this, t] {
      httplib::Client c("127.0.0.1", server_.port());
      for (int i = 0; i < 15; ++i) {
        c.Post("/api/apply", auth(), t ? R"({"op": "dilate"})" : R"({"op": "erode", "box": [5, 30, 4, 36, 0, 17]})",
               "application/json");
        c.Get("/api/slice?axis=z&index=5", auth());
        if (i % 5 == 4) c.Post("/api/undo", auth(), "", "application/json");
      }
    });
  for (auto& c : clients) c.join();
  const json j = json::parse(get("/api/info")->body);
  ASSERT_EQ(j["log"].size(), 2u * (15 - 3));
  // The log replays to what the server holds.
  const std::string recipe = get("/api/recipe")->body;
  volume::Volume replay = original_;
  ops::apply_recipe(replay, std::span<const ops::BoxedStep>(ops::parse_recipe_file(recipe, "recipe")));
  volume::write_volume(replay, dir_ / "replay.hfv");
  ASSERT_EQ(post("/api/save", R"({"path": "now.hfv"})")->status, 200);
  EXPECT_EQ(read_bytes(dir_ / "replay.hfv"), read_bytes(dir_ / "now.hfv"));
  EXPECT_EQ(j["counts"]["unseen"], volume::volume_stats(replay).unseen);
}

TEST(Server, RefusesNonLoopbackHostsAndBadOptions) {
  test::TempDir dir;
  view::Session session(volume::Volume({4, 4, 4}, 0.001, {0, 0, 0}), {.root = (dir / "x").parent_path()});
  EXPECT_THROW(Server(session, {.host = "0.0.0.0"}), InputError);
  EXPECT_THROW(Server(session, {.host = "192.168.1.1"}), InputError);
  EXPECT_THROW(Server(session, {.port = 70000}), InputError);
  Server a(session, {});
  EXPECT_GT(a.port(), 0);
  EXPECT_EQ(a.token().size(), 32u);
  EXPECT_EQ(a.url(), "http://127.0.0.1:" + std::to_string(a.port()) + "/?token=" + a.token());
  Server b(session, {});
  EXPECT_NE(a.token(), b.token());
  EXPECT_THROW(Server(session, {.port = a.port()}), IoError);  // in use
}

TEST_F(ServerTest, EveryAnswerCarriesTheVolumesVersion) {
  for (const char* path : {"/api/info", "/api/slice?axis=z&index=0", "/app.js", "/api/recipe", "/api/nonexistent"}) {
    const auto r = get(path);
    ASSERT_TRUE(r) << path;
    EXPECT_EQ(r->get_header_value("X-Holefill-Version"), "0") << path;
  }
  const auto r = post("/api/apply", R"({"op": "erode", "box": [5, 30, 4, 36, 0, 17]})");
  ASSERT_EQ(r->status, 200) << r->body;
  EXPECT_EQ(r->get_header_value("X-Holefill-Version"), "1");
  EXPECT_EQ(get("/api/info")->get_header_value("X-Holefill-Version"), "1");
  EXPECT_EQ(
      post("/api/apply", R"({"op": "erode", "box": [5, 30, 4, 36, 0, 17, 3]})")->get_header_value("X-Holefill-Version"),
      "1");  // refused
}

TEST_F(ServerTest, UndoNamesItsStepAndRefusesAStaleRevision) {
  ASSERT_EQ(post("/api/apply", R"({"op": "erode", "box": [5, 30, 4, 36, 0, 17]})")->status, 200);
  auto r = post("/api/undo", R"({"revision": 0})");
  ASSERT_EQ(r->status, 409) << r->body;
  EXPECT_TRUE(json::parse(r->body)["conflict"]);
  EXPECT_NE(error_of(r).find("another tab"), std::string::npos) << r->body;
  EXPECT_EQ(session_.summary().undo_depth, 1);
  r = post("/api/undo", R"({"revision": 1})");
  ASSERT_EQ(r->status, 200) << r->body;
  json j = json::parse(r->body);
  EXPECT_EQ(j["step"]["op"], "erode");
  EXPECT_EQ(j["step"]["box"], json::array({5, 30, 4, 36, 0, 17}));
  EXPECT_EQ(j["summary"]["redo_next"]["op"], "erode");
  expect_4xx_with_message(post("/api/undo", R"({"revision": -1})"), "negative revision");
  // A step that changes nothing: not logged.
  r = post("/api/apply", R"({"op": "erode", "box": [0, 0, 0, 0, 0, 0]})");
  ASSERT_EQ(r->status, 200) << r->body;
  j = json::parse(r->body);
  EXPECT_EQ(j["applied"]["voxels_changed"], 0);
  EXPECT_TRUE(j["summary"]["log"].empty());
  EXPECT_EQ(j["summary"]["redo_depth"], 1);
}

TEST_F(ServerTest, BoxesOutsideTheVolumeAreRefusedNotClipped) {
  const Dims d = original_.dims();
  const std::string past = "[0, " + std::to_string(d.x) + ", 0, 5, 0, 5]";
  const auto r = post("/api/apply", R"({"op": "erode", "box": )" + past + "}");
  ASSERT_EQ(r->status, 400) << r->body;
  EXPECT_NE(error_of(r).find("x1 " + std::to_string(d.x) + " is outside"), std::string::npos) << r->body;
  EXPECT_EQ(session_.summary().revision, 0u);
}

TEST_F(ServerTest, SavesAskBeforeReplacing) {
  ASSERT_EQ(post("/api/save", R"({"path": "a.hfv"})")->status, 200);
  ASSERT_EQ(post("/api/apply", R"({"op": "erode", "box": [5, 30, 4, 36, 0, 17]})")->status, 200);
  EXPECT_TRUE(json::parse(get("/api/info")->body)["unsaved"]);
  const std::string before = read_bytes(dir_ / "a.hfv");
  auto r = post("/api/save", R"({"path": "a.hfv"})");
  ASSERT_EQ(r->status, 409) << r->body;
  EXPECT_TRUE(json::parse(r->body)["exists"]);
  EXPECT_EQ(read_bytes(dir_ / "a.hfv"), before);
  ASSERT_EQ(post("/api/save", R"({"path": "a.hfv", "overwrite": true})")->status, 200);
  EXPECT_NE(read_bytes(dir_ / "a.hfv"), before);
  EXPECT_FALSE(json::parse(get("/api/info")->body)["unsaved"]);
  ASSERT_EQ(post("/api/save-slices", R"({"path": "s", "axis": "z"})")->status, 200);
  r = post("/api/save-slices", R"({"path": "s", "axis": "z"})");
  EXPECT_EQ(r->status, 409) << r->body;
  EXPECT_EQ(post("/api/save-slices", R"({"path": "s", "axis": "z", "overwrite": true})")->status, 200);
  expect_4xx_with_message(post("/api/save", R"({"path": "b.hfv", "overwrite": 1})"), "overwrite not a bool");
}

TEST_F(ServerTest, HolesSayHowManyInAllAndTheMeshIsReconstructsByDefault) {
  auto r = get("/api/holes?limit=1&job=h1");
  ASSERT_EQ(r->status, 200) << r->body;
  json j = json::parse(r->body);
  EXPECT_EQ(j["holes"].size(), 1u);
  EXPECT_GE(j["total"].get<int>(), 1);
  EXPECT_EQ(j["revision"], 0);
  expect_4xx_with_message(get("/api/holes?limit=0"), "limit 0");
  expect_4xx_with_message(get("/api/holes?job=no%20spaces"), "bad job name");

  r = post("/api/mesh", "{}");
  ASSERT_EQ(r->status, 200) << r->body;
  j = json::parse(r->body);
  EXPECT_EQ(j["fill"], "reconstruct");
  const pipeline::ReconstructResult expected =
      pipeline::reconstruct_volume(original_, {.voxel_size_m = original_.voxel_size_m()});
  EXPECT_EQ(j["report"]["genus"], *expected.report.genus);
  EXPECT_EQ(j["report"]["components"], expected.report.components);
  EXPECT_EQ(j["handles_removed"].size(), expected.handles->applied.size());
  EXPECT_EQ(j["handles_kept"].size(), expected.handles->kept.size());
}

TEST_F(ServerTest, JobsReportProgressAndAreCancelledEvenBeforeTheyArrive) {
  // The page's cancel may overtake its request (two connections): a name
  // cancelled first is cancelled on arrival.
  auto r = post("/api/cancel", R"({"job": "m1"})");
  ASSERT_EQ(r->status, 200) << r->body;
  EXPECT_FALSE(json::parse(r->body)["cancelling"]);  // nothing of that name runs
  r = post("/api/mesh", R"({"fill": "reconstruct", "job": "m1"})");
  ASSERT_EQ(r->status, 409) << r->body;
  EXPECT_TRUE(json::parse(r->body)["cancelled"]);
  r = get("/api/holes?job=m1");
  EXPECT_EQ(r->status, 409) << r->body;
  EXPECT_TRUE(json::parse(get("/api/progress")->body)["jobs"].empty());
  // Another name runs, and its reports are the last the progress shows.
  r = post("/api/mesh", R"({"fill": "cut", "job": "m2"})");
  ASSERT_EQ(r->status, 200) << r->body;
  const json p = json::parse(get("/api/progress")->body);
  EXPECT_EQ(p["stage"], "extract");
  EXPECT_EQ(p["fraction"], 1.0);
  EXPECT_EQ(session_.summary().revision, 0u);
  expect_4xx_with_message(post("/api/cancel", R"({"job": ""})"), "empty job name");
}

}  // namespace
}  // namespace holefill::web
