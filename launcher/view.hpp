#pragma once
/// `formation view RUN_DIR`: replays a finished run directory in the live view's page
/// (view/server.hpp), with a time slider and a speed control.

#include <string>

namespace formation::cli {

struct ViewOptions {
  std::string run_dir;
  int port = 8080;  // 0: any free port
  std::string address = "127.0.0.1";
  bool allow_remote = false;
  int max_frames = 2000;  // states.csv rows are thinned to at most this many frames
};

int run_view(const ViewOptions& options);

}  // namespace formation::cli
