#pragma once
/// The live view's web server (docs/view.md): serves the page (static files built into the
/// binary, nothing fetched from elsewhere), the run's description, a stream of frames as
/// server-sent events, and the page's fault controls. The monitor runs one during a run
/// (`formation run --view`); `formation view RUN_DIR` runs one over a finished run (replay).
///
/// HTTP: cpp-httplib (Debian's libcpp-httplib-dev).
///   GET  /, /view.js, /view.css   the page
///   GET  /api/run                 the run: name, robots, edges, mode, what the controls can do
///   GET  /api/stream              live: `event: hist` (new metric rows) and frames, ~15 Hz
///   GET  /api/frames              replay: every frame and every metric row
///   POST /api/fault               live: a fault command (scenario/fault.hpp JSON) for the run
///   POST /api/process             live, realtime: {"action": "kill"|"restart", "process": NAME}

#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

namespace httplib {
class Server;
}

namespace formation::view {

/// Where the server listens. Another address than loopback only with allow_remote: the page
/// can break the run's network, and it has no authentication.
struct ServerOptions {
  std::string address = "127.0.0.1";
  int port = 8080;  // 0: any free port (port() tells which)
  bool allow_remote = false;
};

/// 127.0.0.0/8, ::1 or localhost.
bool is_loopback(const std::string& address);
/// Throws std::invalid_argument naming the flag when the address is not loopback and remote
/// access was not asked for.
void check_address(const ServerOptions& options, const std::string& flag);
/// "" if address:port can be listened on now (checked by binding it and letting it go: the
/// launcher's early check, before the monitor binds it for real), else why not.
std::string port_problem(const std::string& address, int port);

/// A metric row of the error plot: t, formation rms, tracking rms, leader x, leader y.
struct HistoryPoint {
  double t_s, formation_rms_m, tracking_rms_m, leader_x_m, leader_y_m;
};

class Server {
 public:
  /// What a control request does: returns {"ok": true, "message": ...} or {"ok": false,
  /// "error": ...}; runs in a server thread.
  using Handler = std::function<nlohmann::json(const nlohmann::json& request)>;

  /// Binds and starts serving in a thread of its own. Throws std::invalid_argument for a
  /// refused address and std::runtime_error when the address cannot be bound.
  Server(const ServerOptions& options, nlohmann::json run);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  int port() const { return port_; }
  std::string url() const;

  /// Control handlers (before the first request); without one the endpoint answers 403.
  void on_fault(Handler h) { fault_ = std::move(h); }
  void on_process(Handler h) { process_ = std::move(h); }

  /// Live: the newest frame, sent to every stream (each gets the newest when it is ready).
  void publish(const nlohmann::json& frame);
  /// Live: a metric row, sent with the next frame (and to a page that connects later).
  void add_history(const HistoryPoint& p);
  /// Live: the run has ended; the streams send `event: end` and close.
  void finish();
  /// Replay: the frames and rows /api/frames serves.
  void set_replay(nlohmann::json frames, std::vector<HistoryPoint> history);

  /// Blocks until done() holds (polled every 50 ms) or the server stopped.
  void wait(const std::function<bool()>& done);
  void stop();

 private:
  std::string stream_chunk(std::size_t& frame_seq, double& hist_t, bool& sent_end);
  static nlohmann::json history_json(const std::vector<HistoryPoint>& h, std::size_t from);

  std::unique_ptr<httplib::Server> http_;
  std::thread thread_;
  std::string address_;
  int port_ = -1;
  nlohmann::json run_;
  Handler fault_, process_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::string frame_text_;  // the newest frame
  std::size_t frame_seq_ = 0;
  std::vector<HistoryPoint> history_;
  bool ended_ = false;
  bool stopping_ = false;
  std::string replay_text_;  // /api/frames
};

}  // namespace formation::view
