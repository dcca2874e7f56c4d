#pragma once
/// `formation join`: this host's part of a `formation run` on several hosts (scenario hosts).
/// Meets the launcher at its address, measures this host's clock offset to it, starts the
/// processes the scenario places here, reports their exits and sends their files back
/// (launcher/hosts.hpp has the protocol).

#include <string>

namespace formation::cli {

struct JoinOptions {
  std::string launcher;  // the launcher host's address (its hosts entry)
  std::string address;   // this host's address (its hosts entry)
  int domain = -1;
  std::string out = "runs";  // where this host's part of the run directory goes
  double timeout_s = 300.0;  // how long to wait for the launcher
  bool server = false;       // the run discovers through the launcher's discovery server
  bool quiet = false;
};

int run_join(const JoinOptions& options);

}  // namespace formation::cli
