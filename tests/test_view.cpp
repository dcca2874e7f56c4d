// The live view's server (view/server.hpp) over real HTTP on 127.0.0.1: the page and its
// files, the run description, the stream of frames and metric rows, the controls' answers,
// and the refusal of a non-loopback address.

#include <gtest/gtest.h>
#include <httplib.h>

#include <atomic>
#include <thread>

#include "view/assets.hpp"
#include "view/server.hpp"

namespace formation::view {
namespace {

ServerOptions any_port() { return {"127.0.0.1", 0, false}; }

TEST(ViewServer, LoopbackOnlyUnlessAsked) {
  EXPECT_TRUE(is_loopback("127.0.0.1"));
  EXPECT_TRUE(is_loopback("127.3.2.1"));
  EXPECT_TRUE(is_loopback("localhost"));
  EXPECT_TRUE(is_loopback("::1"));
  EXPECT_FALSE(is_loopback("0.0.0.0"));
  EXPECT_FALSE(is_loopback("10.0.0.7"));
  EXPECT_FALSE(is_loopback("128.0.0.1"));
  EXPECT_FALSE(is_loopback("not-an-address"));
  try {
    check_address({"0.0.0.0", 8080, false}, "--allow-remote");
    FAIL() << "0.0.0.0 was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--allow-remote"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(check_address({"0.0.0.0", 8080, true}, "--allow-remote"));
  // The server itself refuses too, before it binds anything.
  EXPECT_THROW(Server({"192.168.1.1", 0, false}, nlohmann::json::object()), std::invalid_argument);
}

TEST(ViewServer, ServesThePageAndTheRun) {
  Server s(any_port(), {{"name", "unit"}, {"robots", 3}});
  ASSERT_GT(s.port(), 0);
  EXPECT_EQ(s.url(), "http://127.0.0.1:" + std::to_string(s.port()) + "/");
  httplib::Client c("127.0.0.1", s.port());
  auto page = c.Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_NE(page->body.find("<canvas id=\"xy\""), std::string::npos);
  EXPECT_NE(page->get_header_value("Content-Type").find("text/html"), std::string::npos);
  for (const Asset& a : assets()) {
    auto r = c.Get(a.path.c_str());
    ASSERT_TRUE(r) << a.path;
    EXPECT_EQ(r->status, 200) << a.path;
    EXPECT_EQ(r->body, a.content) << a.path;
  }
  EXPECT_GE(assets().size(), 3u);
  auto run = c.Get("/api/run");
  ASSERT_TRUE(run);
  EXPECT_EQ(nlohmann::json::parse(run->body)["robots"], 3);
  EXPECT_EQ(c.Get("/api/frames")->status, 404);  // live: no frames file
  EXPECT_EQ(c.Get("/no/such/file")->status, 404);
}

TEST(ViewServer, ControlsAnswerWithTheHandlersVerdict) {
  Server s(any_port(), nlohmann::json::object());
  httplib::Client c("127.0.0.1", s.port());
  // No handler: refused.
  auto none = c.Post("/api/fault", "{\"loss_p\": 0.5}", "application/json");
  ASSERT_TRUE(none);
  EXPECT_EQ(none->status, 403);
  nlohmann::json seen;
  s.on_fault([&](const nlohmann::json& r) {
    seen = r;
    if (!r.contains("loss_p")) return nlohmann::json{{"ok", false}, {"error", "no loss"}};
    return nlohmann::json{{"ok", true}, {"message", "sent"}};
  });
  auto ok = c.Post("/api/fault", "{\"from\": 1, \"to\": 2, \"loss_p\": 0.5}", "application/json");
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->status, 200);
  EXPECT_EQ(seen["from"], 1);
  EXPECT_EQ(seen["loss_p"], 0.5);
  auto bad = c.Post("/api/fault", "{\"delay_s\": 1}", "application/json");
  EXPECT_EQ(bad->status, 400);
  EXPECT_EQ(nlohmann::json::parse(bad->body)["error"], "no loss");
  auto garbage = c.Post("/api/fault", "loss=0.5", "text/plain");
  EXPECT_EQ(garbage->status, 400);
  EXPECT_EQ(c.Post("/api/process", "{}", "application/json")->status, 403);
}

TEST(ViewServer, StreamCarriesRowsFramesAndTheEnd) {
  Server s(any_port(), nlohmann::json::object());
  s.add_history({0.0, 1.0, 2.0, 3.0, 4.0});
  s.add_history({0.1, 0.5, 1.5, 3.1, 4.1});
  s.add_history({0.05, 9.0, 9.0, 9.0, 9.0});  // not after the last row: dropped
  s.publish({{"k", 10}});
  std::string body;
  std::atomic<bool> got_first{false};
  std::thread reader([&] {
    httplib::Client c("127.0.0.1", s.port());
    c.set_read_timeout(10, 0);
    c.Get("/api/stream", [&](const char* data, size_t n) {
      body.append(data, n);
      if (body.find("\"k\":10") != std::string::npos) got_first = true;
      return true;
    });
  });
  for (int i = 0; i < 500 && !got_first; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_TRUE(got_first) << body;
  s.add_history({0.2, 0.25, 1.0, 3.2, 4.2});
  s.publish({{"k", 20}});
  s.finish();
  reader.join();  // the stream ends after `event: end`
  // The first chunk: both rows, then the frame; the second: the new row only, then its frame.
  const auto first_hist =
      body.find("event: hist\ndata: [[0.0,1.0,2.0,3.0,4.0],[0.1,0.5,1.5,3.1,4.1]]");
  ASSERT_NE(first_hist, std::string::npos) << body;
  const auto second_hist = body.find("event: hist\ndata: [[0.2,0.25,1.0,3.2,4.2]]");
  ASSERT_NE(second_hist, std::string::npos) << body;
  EXPECT_LT(body.find("data: {\"k\":10}"), second_hist);
  EXPECT_GT(body.find("data: {\"k\":20}"), second_hist);
  EXPECT_NE(body.find("event: end"), std::string::npos);
  EXPECT_EQ(body.find("9.0"), std::string::npos);
}

TEST(ViewServer, ReplayServesFramesAndRows) {
  Server s(any_port(), {{"source", "replay"}});
  s.set_replay(nlohmann::json::array({{{"k", 0}, {"t", 0.0}}, {{"k", 5}, {"t", 0.05}}}),
               {{0.0, 1.0, 2.0, 0.0, 0.0}, {0.05, 0.5, 1.0, 0.1, 0.0}});
  httplib::Client c("127.0.0.1", s.port());
  auto r = c.Get("/api/frames");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200);
  const auto j = nlohmann::json::parse(r->body);
  ASSERT_EQ(j["frames"].size(), 2u);
  EXPECT_EQ(j["frames"][1]["k"], 5);
  ASSERT_EQ(j["hist"].size(), 2u);
  EXPECT_EQ(j["hist"][1][1], 0.5);
}

TEST(ViewServer, APortInUseIsAClearError) {
  Server first(any_port(), nlohmann::json::object());
  try {
    Server second({"127.0.0.1", first.port(), false}, nlohmann::json::object());
    FAIL() << "bound a port in use";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(std::to_string(first.port())), std::string::npos);
  }
}

TEST(ViewServer, PortProblemSaysWhyAPortCannotBeServed) {
  std::string taken;
  int port = 0;
  {
    Server s(any_port(), nlohmann::json::object());
    port = s.port();
    taken = port_problem("127.0.0.1", port);
  }
  EXPECT_NE(taken.find(std::to_string(port)), std::string::npos) << taken;
  EXPECT_NE(taken.find("in use"), std::string::npos) << taken;
  EXPECT_EQ(port_problem("127.0.0.1", port), "") << "the port is free again";
  EXPECT_NE(port_problem("no-address", port), "");
}

}  // namespace
}  // namespace formation::view
