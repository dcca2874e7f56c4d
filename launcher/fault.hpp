#pragma once
/// `formation fault`: publishes a live link fault on the control topic of a running run.

#include <string>

namespace formation::cli {

struct FaultOptions {
  int domain = -1;
  std::string run_id;  // empty: the only run found on the domain
  std::string transport = "shm";
  std::string link = "all";  // FROM-TO (neighbour link FROM -> TO) | all
  std::string kind = "neighbour";
  double drop = -1.0;      // Bernoulli loss probability (< 0: unchanged)
  double delay_s = -1.0;   // constant delay (< 0: unchanged)
  double jitter_s = -1.0;  // uniform jitter width (< 0: unchanged)
  bool clear = false;
  bool down = false;
  bool up = false;
  double timeout_s = 10.0;
  std::string
      security_dir;  // a secured run's `formation certs` directory (identity formation-fault)
  /// A run on several hosts: the launcher host's address and this host's (its hosts entries);
  /// the tool learns the run from the launcher (launcher/hosts.hpp) and reaches every process.
  std::string launcher;
  std::string address;
  std::string interface;  // lan: the interface address
  bool server = false;    // a run on several hosts through the launcher's discovery server
  /// The run's dds.naming: formation | ros2 (ROS 2 topic names, no partition).
  std::string naming = "formation";
};

int run_fault(const FaultOptions& options);

}  // namespace formation::cli
