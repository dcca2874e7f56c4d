#include "view/server.hpp"

#include <arpa/inet.h>
#include <httplib.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <stdexcept>

#include "view/assets.hpp"

namespace formation::view {

bool is_loopback(const std::string& address) {
  if (address == "localhost" || address == "::1") return true;
  in_addr a{};
  if (inet_pton(AF_INET, address.c_str(), &a) != 1) return false;
  return (ntohl(a.s_addr) >> 24) == 127;
}

void check_address(const ServerOptions& o, const std::string& flag) {
  if (is_loopback(o.address) || o.allow_remote) return;
  throw std::invalid_argument(
      "the view serves 127.0.0.1 only unless asked: " + o.address +
      " would let anyone who reaches it break the run's network (the page has no login); give " +
      flag + " to serve it there anyway");
}

std::string port_problem(const std::string& address, int port) {
  in_addr a{};
  if (address == "localhost") {
    a.s_addr = htonl(INADDR_LOOPBACK);
  } else if (inet_pton(AF_INET, address.c_str(), &a) != 1) {
    return address + " is no IPv4 address";
  }
  const int sock = socket(AF_INET, SOCK_STREAM, 0);
  if (sock < 0) return std::string("socket: ") + std::strerror(errno);
  int yes = 1;
  setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_port = htons(static_cast<std::uint16_t>(port));
  sa.sin_addr = a;
  std::string problem;
  if (bind(sock, reinterpret_cast<const sockaddr*>(&sa), sizeof(sa)) != 0 || listen(sock, 1) != 0)
    problem = address + ":" + std::to_string(port) + ": " + std::strerror(errno);
  close(sock);
  return problem;
}

namespace {

/// The body of a control answer, with its status code.
void answer(httplib::Response& res, const nlohmann::json& body) {
  res.status = body.value("ok", false) ? 200 : 400;
  res.set_content(body.dump(), "application/json");
}

}  // namespace

Server::Server(const ServerOptions& o, nlohmann::json run)
    : http_(std::make_unique<httplib::Server>()), address_(o.address), run_(std::move(run)) {
  check_address(o, "--allow-remote");
  for (const Asset& a : assets()) {
    http_->Get(a.path, [&a](const httplib::Request&, httplib::Response& res) {
      res.set_header("Cache-Control", "no-store");
      res.set_content(a.content, a.mime);
    });
  }
  http_->Get("/api/run", [this](const httplib::Request&, httplib::Response& res) {
    res.set_content(run_.dump(), "application/json");
  });
  http_->Get("/api/frames", [this](const httplib::Request&, httplib::Response& res) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (replay_text_.empty()) {
      res.status = 404;
      res.set_content("{\"error\": \"a live run has no frames file: read /api/stream\"}",
                      "application/json");
      return;
    }
    res.set_content(replay_text_, "application/json");
  });
  http_->Get("/api/stream", [this](const httplib::Request&, httplib::Response& res) {
    res.set_header("Cache-Control", "no-store");
    auto seq = std::make_shared<std::size_t>(0);
    auto hist_t = std::make_shared<double>(-1e300);
    auto sent_end = std::make_shared<bool>(false);
    res.set_chunked_content_provider(
        "text/event-stream", [this, seq, hist_t, sent_end](std::size_t, httplib::DataSink& sink) {
          if (*sent_end) {
            sink.done();
            return true;
          }
          const std::string chunk = stream_chunk(*seq, *hist_t, *sent_end);
          if (chunk.empty()) {  // stopping
            sink.done();
            return true;
          }
          return sink.write(chunk.data(), chunk.size());
        });
  });
  auto control = [this](Handler Server::*which, const char* what) {
    return [this, which, what](const httplib::Request& req, httplib::Response& res) {
      const Handler& h = this->*which;
      if (!h) {
        res.status = 403;
        res.set_content(nlohmann::json{{"ok", false},
                                       {"error", std::string("this view has no ") + what +
                                                     " controls (a replay, or the run's mode)"}}
                            .dump(),
                        "application/json");
        return;
      }
      const nlohmann::json body = nlohmann::json::parse(req.body, nullptr, false);
      if (body.is_discarded() || !body.is_object()) {
        answer(res, {{"ok", false}, {"error", "the request body is not a JSON object"}});
        return;
      }
      answer(res, h(body));
    };
  };
  http_->Post("/api/fault", control(&Server::fault_, "fault"));
  http_->Post("/api/process", control(&Server::process_, "process"));
  http_->set_keep_alive_timeout(2);
  // SO_REUSEADDR only: httplib's default adds SO_REUSEPORT, with which a second server binds
  // a port already served and the kernel splits the connections between the two.
  http_->set_socket_options([](int sock) {
    int yes = 1;
    setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
  });

  port_ = o.port == 0 ? http_->bind_to_any_port(o.address)
                      : (http_->bind_to_port(o.address, o.port) ? o.port : -1);
  if (port_ <= 0) {
    throw std::runtime_error("cannot listen on " + o.address + ":" + std::to_string(o.port) +
                             " (in use? give another port, or 0 for any free one)");
  }
  thread_ = std::thread([this] { http_->listen_after_bind(); });
  // stop() before the thread listens would leave it listening forever: wait (bounded).
  for (int i = 0; i < 500 && !http_->is_running(); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
}

Server::~Server() {
  stop();
  if (thread_.joinable()) thread_.join();
}

std::string Server::url() const {
  const bool v6 = address_.find(':') != std::string::npos;
  return "http://" + (v6 ? "[" + address_ + "]" : address_) + ":" + std::to_string(port_) + "/";
}

nlohmann::json Server::history_json(const std::vector<HistoryPoint>& h, std::size_t from) {
  nlohmann::json rows = nlohmann::json::array();
  for (std::size_t i = from; i < h.size(); ++i) {
    rows.push_back(
        {h[i].t_s, h[i].formation_rms_m, h[i].tracking_rms_m, h[i].leader_x_m, h[i].leader_y_m});
  }
  return rows;
}

std::string Server::stream_chunk(std::size_t& seq, double& hist_t, bool& sent_end) {
  std::unique_lock<std::mutex> lock(mutex_);
  // A new frame, the end, or a keep-alive comment every second (a closed page is noticed).
  cv_.wait_for(lock, std::chrono::seconds(1),
               [&] { return frame_seq_ != seq || ended_ || stopping_; });
  if (stopping_) return "";
  std::string chunk;
  // The metric rows after the last one this stream sent (rows only grow in t).
  auto first = std::upper_bound(history_.begin(), history_.end(), hist_t,
                                [](double t, const HistoryPoint& p) { return t < p.t_s; });
  if (first != history_.end()) {
    chunk += "event: hist\ndata: " +
             history_json(history_, static_cast<std::size_t>(first - history_.begin())).dump() +
             "\n\n";
    hist_t = history_.back().t_s;
  }
  if (frame_seq_ != seq) {
    seq = frame_seq_;
    chunk += "data: " + frame_text_ + "\n\n";
  }
  if (ended_ && frame_seq_ == seq) {
    chunk += "event: end\ndata: {}\n\n";
    sent_end = true;
  }
  if (chunk.empty()) chunk = ": keep-alive\n\n";
  return chunk;
}

void Server::publish(const nlohmann::json& frame) {
  std::string text = frame.dump();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    frame_text_ = std::move(text);
    ++frame_seq_;
  }
  cv_.notify_all();
}

void Server::add_history(const HistoryPoint& p) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!history_.empty() && p.t_s <= history_.back().t_s) return;  // rows only grow in t
  history_.push_back(p);
}

void Server::finish() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ended_ = true;
  }
  cv_.notify_all();
}

void Server::set_replay(nlohmann::json frames, std::vector<HistoryPoint> history) {
  nlohmann::json j{{"frames", std::move(frames)}, {"hist", history_json(history, 0)}};
  std::lock_guard<std::mutex> lock(mutex_);
  replay_text_ = j.dump();
}

void Server::wait(const std::function<bool()>& done) {
  while (!done()) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (stopping_) return;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
}

void Server::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  cv_.notify_all();
  http_->stop();
}

}  // namespace formation::view
