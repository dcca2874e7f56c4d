// Multi-process tests through `formation run` (each on its own DDS domain id). Lockstep is
// used wherever timing is not under test; waits are bounded and generous.

#include <dirent.h>
#include <fastrtps/types/DynamicDataFactory.h>
#include <fastrtps/types/DynamicPubSubType.h>
#include <fastrtps/types/TypeObjectFactory.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "dds/endpoint.hpp"
#include "dds/participant.hpp"
#include "dds/security.hpp"
#include "dds/topics.hpp"
#include "formationPubSubTypes.h"

namespace {

namespace fs = std::filesystem;

const std::string kBin = FORMATION_BIN_DIR;
const std::string kSrc = FORMATION_SOURCE_DIR;

std::string temp_dir() {
  char tmpl[] = "/tmp/formation-run-test-XXXXXX";
  const char* d = mkdtemp(tmpl);
  return d ? d : "/tmp";
}

std::string read_file(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Runs a shell command; returns its exit code, stdout+stderr in `output`.
int sh(const std::string& cmd, std::string& output) {
  const std::string log = temp_dir() + "/out.txt";
  const int status = std::system((cmd + " > " + log + " 2>&1").c_str());
  output = read_file(log);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

/// "r0", "r1", ... (a name per concurrent run).
std::string run_name(std::size_t r) { return std::string(1, 'r') + std::to_string(r); }

/// Starts `sh -c cmd` in the background (a `formation run` the test acts on while it runs).
pid_t start_shell(const std::string& cmd) {
  const pid_t pid = fork();
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

nlohmann::json summary(const fs::path& run) {
  return nlohmann::json::parse(read_file(run / "summary.json"));
}

/// PIDs of live processes whose command line contains every needle.
std::vector<pid_t> processes_with(const std::vector<std::string>& needles) {
  std::vector<pid_t> pids;
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.empty() || !std::isdigit(static_cast<unsigned char>(name[0]))) continue;
    std::string cmd = read_file(e.path() / "cmdline");
    for (char& c : cmd) {
      if (c == '\0') c = ' ';
    }
    bool all = !cmd.empty();
    for (const auto& n : needles) all = all && cmd.find(n) != std::string::npos;
    // A zombie still lists its cmdline as empty; count only live ones.
    if (all) pids.push_back(static_cast<pid_t>(std::stoi(name)));
  }
  return pids;
}

/// The sockets a process holds ("socket:[inode]"), from /proc/PID/fd.
std::set<std::string> sockets_of(pid_t pid) {
  std::set<std::string> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator("/proc/" + std::to_string(pid) + "/fd", ec)) {
    const std::string target = fs::read_symlink(e.path(), ec).string();
    if (!ec && target.rfind("socket:", 0) == 0) out.insert(target);
  }
  return out;
}

/// The runs holding participant ids on `domain` (their lock files), once one appears (bounded
/// wait: 60 s; empty if none did).
std::vector<formation::dds::IdBlock> runs_on(int domain) {
  std::vector<formation::dds::IdBlock> runs;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (runs.empty() && std::chrono::steady_clock::now() < until) {
    runs = formation::dds::live_blocks(domain);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return runs;
}

/// A guest of a live shm run with its own id (`own`), as a plain Fast DDS participant's QoS.
eprosima::fastdds::dds::DomainParticipantQos guest_qos(const formation::dds::IdBlock& run,
                                                       const formation::dds::IdClaim& own,
                                                       const std::string& name) {
  return formation::dds::participant_qos(
      formation::dds::guest_options(run, own.block().first, formation::dds::Transport::kShm, name));
}

/// What `ros2 topic echo --qos-profile sensor_data` would read with: best effort, keep last 10
/// (and no data sharing, which a tool on another host would not have).
eprosima::fastdds::dds::DataReaderQos sensor_data_qos() {
  namespace fdds = eprosima::fastdds::dds;
  fdds::DataReaderQos rq = fdds::DATAREADER_QOS_DEFAULT;
  rq.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
  rq.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  rq.history().depth = 10;
  rq.data_sharing().off();
  return rq;
}

void expect_same_as_sim(const std::string& config, int domain, const std::string& transport,
                        const std::string& sets = "",
                        const std::function<void(const fs::path&)>& check_run = nullptr) {
  const std::string dir = temp_dir();
  std::string out;
  ASSERT_EQ(sh(kBin + "/formation sim " + kSrc + "/configs/" + config + " --quiet " + sets +
                   " --out " + dir + "/sim",
               out),
            0)
      << out;
  ASSERT_EQ(sh(kBin + "/formation run " + kSrc + "/configs/" + config + " --quiet " + sets +
                   " --domain " + std::to_string(domain) + " --transport " + transport + " --out " +
                   dir + "/run",
               out),
            0)
      << out;
  EXPECT_EQ(read_file(dir + "/sim/states.csv"), read_file(dir + "/run/states.csv"));
  EXPECT_EQ(read_file(dir + "/sim/metrics.csv"), read_file(dir + "/run/metrics.csv"));
  // The controllers' explicit state and the plants' full state, when logged: the agents' and
  // the plants' merged files equal the sim's.
  for (const auto& [key, file] : {std::pair<std::string, std::string>{
                                      "output.controller_state_every", "controller_state.csv"},
                                  {"output.plant_state_every", "plant_state.csv"}}) {
    const bool logged = sets.find(key) != std::string::npos;
    EXPECT_EQ(fs::exists(dir + "/run/" + file), logged) << file;
    if (!logged) continue;
    const std::string state = read_file(dir + "/sim/" + file);
    EXPECT_GT(std::count(state.begin(), state.end(), '\n'), 100) << file;
    EXPECT_EQ(state, read_file(dir + "/run/" + file)) << file;
  }
  const auto a = summary(dir + "/sim");
  const auto b = summary(dir + "/run");
  for (const auto& [key, value] : a.items()) {
    if (key == "wall_time_s") continue;
    ASSERT_TRUE(b.contains(key)) << key;
    EXPECT_EQ(value, b[key]) << key;  // same doubles, bit for bit
  }
  EXPECT_EQ(b["mode"], "lockstep");
  EXPECT_EQ(b["halted_steps"], 0);
  if (check_run) check_run(dir + "/run");
  fs::remove_all(dir);
}

TEST(FormationRun, LockstepEqualsSimDefaultScenario) {
  expect_same_as_sim("default.yaml", 150, "shm");
}

// Seeded noise on every kind of state entry and a quantised position (robots.sensors).
const std::string kNoisySensors =
    " --set robots.sensors.noise.position_m=0.002 --set robots.sensors.noise.angle_rad=0.001"
    " --set robots.sensors.noise.velocity_mps=0.005 --set "
    "robots.sensors.noise.angular_velocity_radps=0.005"
    " --set robots.sensors.quantization.position_m=0.0005";

// The seeds' controllers in distributed lockstep, with noisy sensors: the two mixed formations of
// configs/compare hold every catalogue tracker (ADP + DOB, Kanayama + SMC, MRAC, FLNN; computed
// torque, PFSMC, SMC, LQI, FL + SMC, dynamic FL), each robot its own plant process and agent
// process; their explicit states (controller_state.csv: critic and network weights, adaptive gains,
// ...) equal the sim's too. The monitor then records the true plant states, not the measured ones.
TEST(FormationRun, LockstepEqualsSimMixedTrackersOfFourSeeds) {
  expect_same_as_sim(
      "compare/10_mixed.yaml", 164, "shm",
      "--set time.duration_s=1.5 --set output.controller_state_every=25" + kNoisySensors);
}

TEST(FormationRun, LockstepEqualsSimMixedTrackersSixRobots) {
  expect_same_as_sim(
      "compare/11_mixed_six.yaml", 165, "shm",
      "--set time.duration_s=1.5 --set output.controller_state_every=25" + kNoisySensors);
}

// The roller-racer (seed 003 section 6.2) is in neither mixed formation (it cannot hold a slot,
// docs/controllers.md): its one-input plant and heading tracker on their own, past the start
// of the manoeuvre at t1 = 5 s, and the leading-axle variant through the joint's fold.
TEST(FormationRun, LockstepEqualsSimRollerRacer) {
  // Noisy sensors, and a torque limit below the manoeuvre's 0.038 N m peak.
  expect_same_as_sim("seeds/seed003_roller_racer.yaml", 177, "shm",
                     "--set time.duration_s=8 --set output.controller_state_every=25 "
                     "--set robots.plant.input_max=0.03" +
                         kNoisySensors);
  expect_same_as_sim("seeds/seed003_roller_racer_leading.yaml", 177, "shm",
                     "--set time.duration_s=2 --set output.controller_state_every=10");
}

// Seed 001's mobile manipulator (11 states, 5 inputs: past the old 8 / 2 capacities of the
// plant_state and command messages) under both trackers; the arm's joint states reach the
// byte comparison through the platform (coupled both ways) and the trackers' logged state.
// Then the formation of end effectors (compare/12: mm_kanayama_smc, torque limits, a heavier
// link 3) with noisy sensors: the output is the end effector, moved by the arm.
TEST(FormationRun, LockstepEqualsSimMobileManipulator) {
  expect_same_as_sim("compare/12_mm_end_effector.yaml", 178, "shm",
                     "--set time.duration_s=1.5 --set output.controller_state_every=50 "
                     "--set output.plant_state_every=50" +
                         kNoisySensors);
  // The seed's trackers with torque limits (the compare task's) and noisy sensors too.
  const std::string limits = " --set robots.plant.input_max=[3,3,2,6,2]";
  expect_same_as_sim(
      "seeds/seed001_arm_pfsmc.yaml", 178, "shm",
      "--set time.duration_s=2 --set output.controller_state_every=100" + limits + kNoisySensors);
  expect_same_as_sim(
      "seeds/seed001_arm_smc.yaml", 178, "shm",
      "--set time.duration_s=0.5 --set output.controller_state_every=50" + limits + kNoisySensors);
}

// A raw reference (seed 004's hexagon, corners and all, consensus.reference: raw) with the
// plant's disturbances on: the robot's tracker reads its slot, the monitor its reference error.
TEST(FormationRun, LockstepEqualsSimRawReferenceWithDisturbances) {
  expect_same_as_sim("seeds/seed004_flnn.yaml", 180, "shm",
                     "--set time.duration_s=90 --set robots.plant.disturbance.delta_v_mps2=0.02 "
                     "--set robots.plant.disturbance.delta_r1_mps=0.01");
}

// Seed 000's claim in distributed lockstep: the ADP critic learns online from zero weights
// (60 s of probing) in each agent process, the run equals `formation sim` byte for byte (the
// logged critic weights too), and over 80-120 s, after learning, its tracking error is below a
// tenth of dynamic FL's (measured 1.83 mm against 38.2 mm; tests/test_closed_loop.cpp).
TEST(FormationRun, LockstepLearnedAdpBeatsDynamicFl) {
  expect_same_as_sim("seeds/seed000_adp_slip.yaml", 179, "shm",
                     "--set output.controller_state_every=100", [](const fs::path& run) {
                       double sum = 0.0;
                       long n = 0;
                       std::ifstream in(run / "metrics.csv");
                       std::string line;
                       std::getline(in, line);  // step,t_s,...,tracking_rms_m (column 7)
                       while (std::getline(in, line)) {
                         std::stringstream ss(line);
                         std::string cell;
                         std::vector<std::string> cells;
                         while (std::getline(ss, cell, ',')) cells.push_back(cell);
                         if (std::stod(cells[1]) < 80.0) continue;
                         const double e = std::stod(cells[7]);
                         sum += e * e;
                         ++n;
                       }
                       ASSERT_GT(n, 3000);
                       EXPECT_LT(std::sqrt(sum / static_cast<double>(n)),
                                 3.8e-3);  // a tenth of FL's 38.2 mm
                     });
}

// Samples that the transport loses are recovered, whatever topic they were on: one sample of
// each lockstep data topic is lost on the wire (--test-drop, at the DDS writer), its readers
// ask its writer for it, and the run still equals `formation sim` byte for byte. Over both
// deliveries: best effort (the default, where this is the designed recovery) and reliable.
TEST(FormationRun, LockstepRecoversLostSamplesOfEveryTopicByRequest) {
  const std::string dir = temp_dir();
  std::string out;
  const std::string sets = " --quiet --set time.duration_s=2 --out " + dir;
  ASSERT_EQ(sh(kBin + "/formation sim " + kSrc + "/configs/default.yaml" + sets + "/sim", out), 0)
      << out;
  // step 50 of agent2's state, 70 of agent1's command, 90 of plant3's state, the leader's
  // batch of steps 32-47 and agent0's record batch of steps 48-63.
  const std::vector<std::pair<std::string, std::string>> drops = {
      {"agent2", "formation/robot2/agent_state:50"},
      {"agent1", "formation/robot1/command:70"},
      {"plant3", "formation/robot3/plant_state:90"},
      {"leader", "formation/leader_batch:32"},
      {"agent0", "formation/robot0/record:48"}};
  std::string flags;
  for (const auto& [process, drop] : drops) flags += " --test-drop " + drop;
  for (const std::string delivery : {"best-effort", "reliable"}) {
    SCOPED_TRACE(delivery);
    const std::string run = dir + "/" + delivery;
    ASSERT_EQ(sh(kBin + "/formation run " + kSrc + "/configs/default.yaml" + sets + "/" + delivery +
                     " --domain 166 --delivery " + delivery + flags,
                 out),
              0)
        << out;
    EXPECT_EQ(read_file(dir + "/sim/states.csv"), read_file(run + "/states.csv"));
    EXPECT_EQ(read_file(dir + "/sim/metrics.csv"), read_file(run + "/metrics.csv"));
    const auto s = summary(run);
    EXPECT_EQ(s["delivery"], delivery);
    for (const auto& [process, drop] : drops) {
      const std::string topic = drop.substr(0, drop.rfind(':'));
      const std::string step = drop.substr(drop.rfind(':') + 1);
      EXPECT_NE(read_file(run + "/logs/" + process + ".log")
                    .find(topic + " sample of step " + step + " lost on the wire"),
                std::string::npos)
          << process;
      // Recovered by a request: the writer re-sent it from its history, well before the 1 s
      // fallback of re-sending everything; summary.json counts it.
      EXPECT_GE(s["process_counters"][process]["resent_on_request"].get<long>(), 1) << process;
    }
    EXPECT_GE(s["lockstep_resend_requests"].get<long>(), 5);
    EXPECT_EQ(s["lockstep_resends"].get<long>(), 0);
    EXPECT_LT(s["max_step_wall_s"].get<double>(), 0.9);
  }
  fs::remove_all(dir);
}

// A --test-drop or --delivery the run cannot carry out is refused before anything starts.
TEST(FormationRun, OptionsTheRunCannotCarryOutAreRefused) {
  std::string out;
  for (const std::string bad :
       {"formation/robot4/command:3", "formation/robot0/command", "formation/leader_batch:5",
        "formation/robot0/record:100000", "formation/status:3"}) {
    EXPECT_EQ(sh(kBin + "/formation run " + kSrc + "/configs/default.yaml --quiet --domain 166 " +
                     "--test-drop " + bad,
                 out),
              2)
        << bad;
    EXPECT_NE(out.find("--test-drop"), std::string::npos) << out;
  }
  EXPECT_EQ(sh(kBin + "/formation run " + kSrc +
                   "/configs/default.yaml --quiet --domain 166 --mode realtime --test-drop "
                   "formation/robot0/command:3",
               out),
            2);
  EXPECT_NE(out.find("lockstep only"), std::string::npos) << out;
  // --delivery does nothing in realtime: refused rather than ignored.
  EXPECT_EQ(sh(kBin + "/formation run " + kSrc +
                   "/configs/default.yaml --quiet --domain 166 --mode realtime --delivery reliable",
               out),
            2);
  EXPECT_NE(out.find("--delivery is for lockstep"), std::string::npos) << out;
}

// A live `formation fault` during a realtime run: the link 1 -> 0 loses about half of its
// messages from then on (links.csv), every other link none, and the command is logged.
/// A live fault through `formation fault` during a realtime run (run_sets and fault_args added
/// to both command lines; before_fault runs once the run is recording).
void expect_live_fault_in_links_csv(const std::string& domain, const std::string& dir,
                                    const std::string& duration_s, const std::string& run_sets,
                                    const std::string& fault_args,
                                    const std::function<void()>& before_fault = nullptr) {
  const std::string cmd = kBin + "/formation run " + kSrc +
                          "/configs/default.yaml --mode realtime --quiet --domain " + domain +
                          " --set time.duration_s=" + duration_s + " " + run_sets + " --out " +
                          dir + "/live > " + dir + "/out.txt 2>&1";
  const pid_t launcher = start_shell(cmd);
  ASSERT_GE(launcher, 0);
  // Once the run is recording (bounded wait), inject.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < deadline) {
    std::error_code ec;
    if (fs::exists(dir + "/live/metrics.csv") &&
        fs::file_size(dir + "/live/metrics.csv", ec) > 2000)
      break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  if (before_fault) before_fault();
  std::string out;
  ASSERT_EQ(
      sh(kBin + "/formation fault --domain " + domain + " --link 1-0 --drop 0.5 " + fault_args,
         out),
      0)
      << out;
  int status = 0;
  ASSERT_EQ(waitpid(launcher, &status, 0), launcher);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << read_file(dir + "/out.txt");
  std::ifstream links(dir + "/live/links.csv");
  std::string line;
  std::getline(links, line);
  int rows = 0;
  double faulted = -1.0;
  double worst_other = 0.0;
  while (std::getline(links, line)) {
    std::stringstream ss(line);
    std::vector<std::string> c;
    std::string cell;
    while (std::getline(ss, cell, ',')) c.push_back(cell);
    const double ratio = std::stod(c[4]) / std::max(1.0, std::stod(c[2]));  // dropped / sent
    if (c[0] == "1" && c[1] == "0") {
      faulted = ratio;
    } else {
      worst_other = std::max(worst_other, ratio);
    }
    ++rows;
  }
  // About half of what was sent after the fault (it comes a few seconds into the run). The
  // other links lose only what a loaded machine makes a realtime loop skip.
  EXPECT_GT(faulted, 0.15);
  EXPECT_LT(faulted, 0.6);
  EXPECT_LT(worst_other, 0.05);
  EXPECT_GT(faulted, 3.0 * worst_other);
  EXPECT_EQ(rows, 8);
  EXPECT_NE(read_file(dir + "/live/faults.csv").find("loss_p"), std::string::npos);
}

TEST(FormationRun, LiveFaultChangesLinksCsv) {
  const std::string dir = temp_dir();
  expect_live_fault_in_links_csv("161", dir, "8", "", "");
  fs::remove_all(dir);
}

// The same on a secured run: `formation fault --security DIR` speaks as identity
// formation-fault; without an identity the tool finds nobody to tell (exit 1 after its 3 s
// timeout) and the run takes only the authenticated fault. 20 s: the refused attempt's 3 s
// come before the fault, which must still cover most of the run.
TEST(FormationRun, SecuredRunTakesALiveFaultOnlyFromAnIdentity) {
  const std::string dir = temp_dir();
  std::string out;
  ASSERT_EQ(sh(kBin + "/formation certs " + dir + "/certs --robots 4", out), 0) << out;
  expect_live_fault_in_links_csv(
      "183", dir, "20", "--set security.enabled=true --set security.dir=" + dir + "/certs",
      "--security " + dir + "/certs --timeout 30", [&] {
        std::string refused;
        EXPECT_EQ(sh(kBin + "/formation fault --domain 183 --link all --down --timeout 3", refused),
                  1)
            << refused;
      });
  fs::remove_all(dir);
}

// Kill and restart an agent in a realtime run: survived, detected through liveliness within
// 1 s, and the formation recovers (summary.json reports it).
TEST(FormationRun, KilledAndRestartedAgentIsSurvivedAndReported) {
  const std::string dir = temp_dir();
  std::string out;
  ASSERT_EQ(sh(kBin + "/formation run " + kSrc +
                   "/configs/process_faults.yaml --mode realtime --quiet --domain 162 " + "--out " +
                   dir + "/pf",
               out),
            0)
      << out;
  const auto s = summary(dir + "/pf");
  ASSERT_TRUE(s.contains("process_events")) << s.dump(1);
  const auto& kill = s["process_events"][0];
  EXPECT_EQ(kill["process"], "agent2");
  ASSERT_TRUE(kill.contains("detected_after_s")) << kill.dump();
  EXPECT_LT(kill["detected_after_s"].get<double>(), 1.0);
  EXPECT_GT(kill["peak_formation_error_m"].get<double>(), 0.1);  // the fault was felt
  ASSERT_TRUE(s["recovery_time_s"].is_number()) << s.dump(1);
  ASSERT_TRUE(kill.contains("rejoined_after_s")) << kill.dump();
  // recovery_time_s is a number only if the formation was back within its band for good
  // before the run ended (21 s after the restart). How long it takes is the machine's as much
  // as the controller's: 5.3-10.7 s idle, and 18.4 s with two compilers running beside it
  // (halts on inputs gone stale under load push the last excursion later); so no tighter bound.
  const double rejoined = kill["rejoined_after_s"].get<double>();
  EXPECT_GT(rejoined, 0.0);
  EXPECT_LE(rejoined, s["recovery_time_s"].get<double>());
  EXPECT_LT(s["final_formation_error"].get<double>(), 0.05);
  // The restarted agent has a participant id (and so ports) of its own: with its
  // predecessor's, a peer could keep pushing into the dead process's shared-memory port.
  std::vector<int> ids;
  const std::string log = read_file(dir + "/pf/logs/agent2.log");
  const std::string tag = "(participant id ";
  for (auto at = log.find(tag); at != std::string::npos; at = log.find(tag, at + 1))
    ids.push_back(std::atoi(log.c_str() + at + tag.size()));
  ASSERT_EQ(ids.size(), 2u) << log;
  EXPECT_NE(ids[0], ids[1]) << log;
  fs::remove_all(dir);
}

// A restarted agent given its predecessor's controller state (faults[].restore_state): it
// says which logged step it restored, and its first logged state continues that one: the LQI
// integral (about 0.01-0.02 there) moves by dt (v_d - v), a few per cent in the first step
// after the outage; a fresh agent would start it at 0. The run lasts 12 s after the restart:
// the restarted agent ticks once it has matched its peers again, 0.7-0.9 s after its start on
// an idle machine, and it did not within 3 s once while the 50-agent test ran beside it.
TEST(FormationRun, RestartedAgentRestoresItsLoggedControllerState) {
  const std::string dir = temp_dir();
  std::string out;
  ASSERT_EQ(sh(kBin + "/formation run " + kSrc +
                   "/configs/compare/06_lqi.yaml --mode realtime --quiet --domain 175 "
                   "--set time.duration_s=15 --set output.controller_state_every=10 "
                   "--set 'faults=[{at_s: 2, kill: agent1}, "
                   "{at_s: 3, restart: agent1, restore_state: true}]' --out " +
                   dir + "/rs",
               out),
            0)
      << out;
  const std::string log = read_file(dir + "/rs/logs/agent1.log");
  const std::string tag = "restored the controller state of step ";
  const auto at = log.find(tag);
  ASSERT_NE(at, std::string::npos) << log;
  const long restored = std::atol(log.c_str() + at + tag.size());
  // Killed at t = 2 s (step 2000 at dt = 1 ms); logged every 10 steps, flushed each time.
  EXPECT_GT(restored, 1500);
  EXPECT_LE(restored, 2010);
  // robot 1's rows: the block at the restored step and the first one after it.
  std::map<long, std::map<std::string, double>> blocks;
  long first_after = -1;
  std::ifstream in(dir + "/rs/controller_state.csv");
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "step,t_s,robot,variable,value");
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::vector<std::string> c;
    std::string cell;
    while (std::getline(ss, cell, ',')) c.push_back(cell);
    ASSERT_EQ(c.size(), 5u) << line;
    if (c[2] != "1") continue;
    const long step = std::stol(c[0]);
    if (step > restored && first_after < 0) first_after = step;
    if (step == restored || step == first_after) blocks[step][c[3]] = std::stod(c[4]);
  }
  ASSERT_EQ(blocks.size(), 2u) << "restored step " << restored << ", first after " << first_after
                               << "\n"
                               << log;
  const auto& before = blocks.begin()->second;
  const auto& after = std::next(blocks.begin())->second;
  EXPECT_EQ(before.size(), after.size());
  for (const std::string v : {"tracker.integral[0]", "tracker.integral[1]"}) {
    ASSERT_TRUE(before.count(v) && after.count(v)) << v;
    EXPECT_GT(std::abs(before.at(v)), 1e-3) << v;
    EXPECT_NEAR(after.at(v), before.at(v), 0.2 * std::abs(before.at(v))) << v;
  }
  EXPECT_NEAR(after.at("reference.p[0]"), before.at("reference.p[0]"), 0.01);
  fs::remove_all(dir);
}

// DDS Security (`formation certs`, security.enabled): a secured lockstep run authenticates and
// encrypts every participant and still equals `formation sim` byte for byte.
TEST(FormationRun, SecuredLockstepRunEqualsSim) {
  const std::string dir = temp_dir();
  std::string out;
  ASSERT_EQ(sh(kBin + "/formation certs " + dir + "/certs --robots 4", out), 0) << out;
  EXPECT_NE(out.find("(12 identities"), std::string::npos) << out;
  expect_same_as_sim(
      "default.yaml", 181, "shm",
      "--set time.duration_s=4 --set security.enabled=true --set security.dir=" + dir + "/certs");
  // A run whose robots have no identity in the directory is refused before it starts.
  EXPECT_EQ(sh(kBin + "/formation run " + kSrc +
                   "/configs/ring20.yaml --quiet --domain 181 --set time.duration_s=1 "
                   "--set security.enabled=true --set security.dir=" +
                   dir + "/certs --out " + dir + "/refused",
               out),
            2);
  EXPECT_NE(out.find("agent4.cert.pem is missing"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir + "/refused"));
  fs::remove_all(dir);
}

// A secured realtime run and three guests: one with the run's own agent0 identity, one with an
// agent0 identity of another CA, one without security. The member reads robot 0's plant
// states but may not write robot 1's commands (its permissions allow robot 0's only); the two
// strangers match no endpoint and read nothing while the member reads 200 samples (2 s of the
// 20 s run at 100 Hz: the guests' handshakes may come late on a loaded machine).
TEST(FormationRun, SecuredRunAdmitsOnlyItsIdentitiesWithinTheirPermissions) {
  namespace fdds = formation::dds;
  const std::string dir = temp_dir();
  std::string out;
  ASSERT_EQ(sh(kBin + "/formation certs " + dir + "/certs --robots 4", out), 0) << out;
  ASSERT_EQ(sh(kBin + "/formation certs " + dir + "/other --robots 1", out), 0) << out;
  const int domain = 182;
  const pid_t launcher = start_shell(
      kBin + "/formation run " + kSrc + "/configs/default.yaml --mode realtime --quiet --domain " +
      std::to_string(domain) + " --set time.duration_s=20 --set security.enabled=true " +
      "--set security.dir=" + dir + "/certs --out " + dir + "/sec > " + dir + "/out.txt 2>&1");
  ASSERT_GE(launcher, 0);
  std::atomic<long> member_samples{0}, stranger_samples{0}, plain_samples{0};
  long stranger_matched = 0, plain_matched = 0;
  {
    const std::vector<formation::dds::IdBlock> runs = runs_on(domain);
    ASSERT_EQ(runs.size(), 1u);
    fdds::IdClaim own(domain, 3, runs[0].run_id, -1, false);
    auto guest = [&](int k, const std::string& name, const std::string& certs) {
      auto po = fdds::guest_options(runs[0], own.block().first + k, fdds::Transport::kShm, name);
      po.security_dir = certs;
      return po;
    };
    fdds::Participant member(guest(0, "agent0", dir + "/certs"));
    fdds::Participant stranger(guest(1, "agent0", dir + "/other"));
    fdds::Participant plain(guest(2, "plain", ""));
    const auto qos = fdds::realtime_qos(0.03, 0.5);
    auto counter = [](std::atomic<long>& n) {
      return [&n](const formation::msg::PlantState&, const auto&) { ++n; };
    };
    fdds::Reader<formation::msg::PlantStatePubSubType> rm(member, fdds::plant_state_topic(0), qos,
                                                          counter(member_samples));
    fdds::Reader<formation::msg::PlantStatePubSubType> rs(stranger, fdds::plant_state_topic(0), qos,
                                                          counter(stranger_samples));
    fdds::Reader<formation::msg::PlantStatePubSubType> rp(plain, fdds::plant_state_topic(0), qos,
                                                          counter(plain_samples));
    // agent0's permissions: robot 0's command, not robot 1's (refused when the writer is made).
    EXPECT_NO_THROW(
        fdds::Writer<formation::msg::CommandPubSubType>(member, fdds::command_topic(0), qos));
    EXPECT_THROW(
        fdds::Writer<formation::msg::CommandPubSubType>(member, fdds::command_topic(1), qos),
        std::runtime_error);
    fdds::Writer<formation::msg::CommandPubSubType> ws(stranger, fdds::command_topic(0), qos);
    fdds::Writer<formation::msg::CommandPubSubType> wp(plain, fdds::command_topic(0), qos);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (member_samples < 200 && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    stranger_matched = static_cast<long>(rs.matched() + ws.matched());
    plain_matched = static_cast<long>(rp.matched() + wp.matched());
  }
  EXPECT_GE(member_samples.load(), 200);
  EXPECT_EQ(stranger_samples.load(), 0);
  EXPECT_EQ(plain_samples.load(), 0);
  EXPECT_EQ(stranger_matched, 0);
  EXPECT_EQ(plain_matched, 0);
  int status = 0;
  ASSERT_EQ(waitpid(launcher, &status, 0), launcher);
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_EQ(WEXITSTATUS(status), 0) << read_file(dir + "/out.txt");
  EXPECT_LT(summary(dir + "/sec")["final_formation_error"].get<double>(), 0.05);
  fs::remove_all(dir);
}

// ROS 2 conventions (dds.naming: ros2: topics rt/..., ROS 2's type names, unkeyed, no
// partition): a lockstep run still equals `formation sim` byte for byte.
TEST(FormationRun, Ros2NamedLockstepRunEqualsSim) {
  expect_same_as_sim("default.yaml", 184, "shm", "--set time.duration_s=3 --set dds.naming=ros2");
}

// A reader written against ROS 2's names, as rmw_fastrtps would make it for
// `ros2 topic echo /formation/robot0/plant_state --qos-profile sensor_data`: plain Fast DDS, topic
// rt/formation/robot0/plant_state, type formation::msg::dds_::PlantState_ without a key, the
// default partition, best effort. It reads the plant states of a ros2-named realtime run.
TEST(FormationRun, Ros2ShapedReaderReadsARos2NamedRun) {
  namespace fdds = eprosima::fastdds::dds;
  const std::string dir = temp_dir();
  const int domain = 185;
  const pid_t launcher = start_shell(
      kBin + "/formation run " + kSrc + "/configs/default.yaml --mode realtime --quiet --domain " +
      std::to_string(domain) + " --set time.duration_s=12 --set dds.naming=ros2 --out " + dir +
      "/ros > " + dir + "/out.txt 2>&1");
  ASSERT_GE(launcher, 0);
  long samples = 0, wrong = 0;
  {
    const std::vector<formation::dds::IdBlock> runs = runs_on(domain);
    ASSERT_EQ(runs.size(), 1u);
    formation::dds::IdClaim own(domain, 1, runs[0].run_id, -1, false);
    const auto qos = guest_qos(runs[0], own, "ros2_reader");
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    fdds::DomainParticipant* p = factory->create_participant(domain, qos);
    ASSERT_NE(p, nullptr);
    fdds::TypeSupport type(new formation::msg::PlantStatePubSubType());
    type->m_isGetKeyDefined = false;  // ROS 2 messages have no key
    ASSERT_EQ(type.register_type(p, "formation::msg::dds_::PlantState_"),
              eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK);
    fdds::Topic* topic =
        p->create_topic("rt/formation/robot0/plant_state", "formation::msg::dds_::PlantState_",
                        fdds::TOPIC_QOS_DEFAULT);
    fdds::Subscriber* sub = p->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    fdds::DataReader* reader = sub->create_datareader(topic, sensor_data_qos());
    ASSERT_NE(reader, nullptr);
    long long last_step = -1;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (samples < 200 && std::chrono::steady_clock::now() < deadline) {
      formation::msg::PlantState m;
      fdds::SampleInfo info;
      while (reader->take_next_sample(&m, &info) ==
             eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;
        ++samples;
        if (m.robot_id() != 0 || m.step() <= last_step || !std::isfinite(m.x_m())) ++wrong;
        last_step = m.step();
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    p->delete_contained_entities();
    factory->delete_participant(p);
  }
  EXPECT_GE(samples, 200);
  EXPECT_EQ(wrong, 0);
  // A live fault reaches the run under ROS 2's names too (rt/formation/control, no partition).
  std::string fault_out;
  EXPECT_EQ(sh(kBin + "/formation fault --domain " + std::to_string(domain) +
                   " --naming ros2 --link 0-1 --down --timeout 30",
               fault_out),
            0)
      << fault_out;
  EXPECT_NE(fault_out.find("sent to 10 processes"), std::string::npos) << fault_out;
  int status = 0;
  ASSERT_EQ(waitpid(launcher, &status, 0), launcher);
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_EQ(WEXITSTATUS(status), 0) << read_file(dir + "/out.txt");
  EXPECT_LT(summary(dir + "/ros")["final_formation_error"].get<double>(), 0.05);
  const std::string faults = read_file(dir + "/ros/faults.csv");
  EXPECT_NE(faults.find("down"), std::string::npos) << faults;
  fs::remove_all(dir);
}

// The types' TypeObjects travel with the discovery data (fastddsgen -typeobject): a reader that
// has no generated code for them (this process constructs no formation message, so its
// TypeObjectFactory holds none) builds a dynamic type from what discovery brought and decodes
// a realtime run's plant states with it, as a recorder or a dynamic-type tool would.
TEST(FormationRun, DiscoveredTypeObjectDecodesSamples) {
  namespace fdds = eprosima::fastdds::dds;
  namespace types = eprosima::fastrtps::types;
  ASSERT_EQ(types::TypeObjectFactory::get_instance()->get_type_object("formation::msg::PlantState"),
            nullptr);
  const std::string dir = temp_dir();
  const int domain = 188;
  const pid_t launcher = start_shell(kBin + "/formation run " + kSrc +
                                     "/configs/default.yaml --mode realtime --quiet --domain " +
                                     std::to_string(domain) + " --set time.duration_s=10 --out " +
                                     dir + "/run > " + dir + "/out.txt 2>&1");
  ASSERT_GE(launcher, 0);
  struct Discovered : fdds::DomainParticipantListener {
    std::mutex mutex;
    types::TypeIdentifier id;
    types::TypeObject object;
    bool found = false;
    void on_publisher_discovery(fdds::DomainParticipant*,
                                eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
      if (info.info.topicName().to_string() != "formation/robot0/plant_state") return;
      std::lock_guard<std::mutex> lock(mutex);
      if (found || !info.info.has_type() || !info.info.has_type_id()) return;
      id = info.info.type_id().m_type_identifier;
      object = info.info.type().m_type_object;
      found = true;
    }
  } discovered;
  long samples = 0, wrong = 0;
  {
    const std::vector<formation::dds::IdBlock> runs = runs_on(domain);
    ASSERT_EQ(runs.size(), 1u);
    formation::dds::IdClaim own(domain, 1, runs[0].run_id, -1, false);
    const auto qos = guest_qos(runs[0], own, "dynamic_reader");
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    fdds::DomainParticipant* p = factory->create_participant(domain, qos, &discovered);
    ASSERT_NE(p, nullptr);
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (std::chrono::steady_clock::now() < until) {
      {
        std::lock_guard<std::mutex> lock(discovered.mutex);
        if (discovered.found) break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    types::DynamicType_ptr type;
    {
      std::lock_guard<std::mutex> lock(discovered.mutex);
      ASSERT_TRUE(discovered.found) << "no TypeObject in robot 0's plant_state discovery data";
      type = types::TypeObjectFactory::get_instance()->build_dynamic_type(
          "formation::msg::PlantState", &discovered.id, &discovered.object);
    }
    ASSERT_TRUE(type != nullptr);
    fdds::TypeSupport support(new types::DynamicPubSubType(type));
    // Matched by type name: a TypeObject rebuilt from the dynamic type need not hash the same
    // as fastddsgen's, and two assigned type identifiers that differ do not match.
    support->auto_fill_type_information(false);
    support->auto_fill_type_object(false);
    ASSERT_EQ(support.register_type(p), eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK);
    fdds::Topic* topic = p->create_topic("formation/robot0/plant_state", support.get_type_name(),
                                         fdds::TOPIC_QOS_DEFAULT);
    ASSERT_NE(topic, nullptr);
    fdds::SubscriberQos sq = fdds::SUBSCRIBER_QOS_DEFAULT;
    sq.partition().push_back(formation::dds::run_partition(runs[0].run_id).c_str());
    fdds::Subscriber* sub = p->create_subscriber(sq);
    fdds::DataReader* reader = sub->create_datareader(topic, sensor_data_qos());
    ASSERT_NE(reader, nullptr);
    types::DynamicData_ptr data(types::DynamicDataFactory::get_instance()->create_data(type));
    const types::MemberId robot_id = data->get_member_id_by_name("robot_id");
    const types::MemberId step_id = data->get_member_id_by_name("step");
    const types::MemberId x_id = data->get_member_id_by_name("x_m");
    const types::MemberId y_id = data->get_member_id_by_name("y_m");
    long long last_step = -1;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (samples < 200 && std::chrono::steady_clock::now() < deadline) {
      fdds::SampleInfo info;
      while (reader->take_next_sample(data.get(), &info) ==
             eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;
        ++samples;
        const long long step = data->get_int64_value(step_id);
        // Robot 0 starts at (0, 1.5) and then keeps near the leader's circle of radius 3.
        const double r = std::hypot(data->get_float64_value(x_id), data->get_float64_value(y_id));
        if (data->get_uint32_value(robot_id) != 0 || step <= last_step || !(r > 0.5 && r < 6.0))
          ++wrong;
        last_step = step;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    p->delete_contained_entities();
    factory->delete_participant(p);
  }
  EXPECT_GE(samples, 200);
  EXPECT_EQ(wrong, 0);
  int status = 0;
  ASSERT_EQ(waitpid(launcher, &status, 0), launcher);
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_EQ(WEXITSTATUS(status), 0) << read_file(dir + "/out.txt");
  fs::remove_all(dir);
}

// A realtime run the machine cannot keep up with (10 kHz, 10 processes on this 2-core machine;
// measured at 5 kHz: 47 % of the deadlines missed) finishes, but says that the loop that ran is
// not the scenario's, also with --quiet, and summary.json records it.
TEST(FormationRun, OverloadedRealtimeRunWarns) {
  const std::string dir = temp_dir();
  std::string out;
  ASSERT_EQ(sh(kBin + "/formation run " + kSrc +
                   "/configs/default.yaml --mode realtime --quiet --domain 176 "
                   "--set time.dt_s=0.0001 --set time.duration_s=1 --out " +
                   dir + "/ov",
               out),
            0)
      << out;
  EXPECT_NE(out.find("formation run: warning: "), std::string::npos) << out;
  EXPECT_NE(out.find("of the deadlines were missed"), std::string::npos) << out;
  const auto s = summary(dir + "/ov");
  EXPECT_GT(s["deadline_miss_ratio"].get<double>(), 0.05);
  EXPECT_TRUE(s["overloaded"].get<bool>());
  fs::remove_all(dir);
}

TEST(FormationRun, LockstepEqualsSimWithLinkFaults) {
  expect_same_as_sim("faults_demo.yaml", 159, "shm");
}

// Delayed plant -> agent and leader -> agent links: the monitor measures the true plant states
// (not the agents' delayed view) and still writes what `formation sim` writes.
TEST(FormationRun, LockstepEqualsSimWithDelayedPlantAndLeaderLinks) {
  expect_same_as_sim("default.yaml", 163, "shm",
                     "--set 'network.applies_to=[plant, leader]' --set network.delay_s=0.03 --set "
                     "network.jitter=uniform "
                     "--set network.jitter_s=0.02");
}

TEST(FormationRun, LockstepEqualsSimTriangleLineOverUdp) {
  expect_same_as_sim("seed000_triangle_line.yaml", 151, "udp");
}

// Both transports through the launcher's discovery server (the default from
// kServerFromRobots robots), each equal to the sim.
TEST(FormationRun, LockstepWithDiscoveryServerEqualsSimOverShmAndUdp) {
  const std::string dir = temp_dir();
  std::string out;
  ASSERT_EQ(sh(kBin + "/formation sim " + kSrc +
                   "/configs/seed000_square_line.yaml --quiet --out " + dir + "/sim",
               out),
            0)
      << out;
  for (const std::string transport : {"udp", "shm"}) {
    ASSERT_EQ(
        sh(kBin + "/formation run " + kSrc + "/configs/seed000_square_line.yaml --transport " +
               transport + " --discovery server --domain 157 --out " + dir + "/" + transport,
           out),
        0)
        << out;
    EXPECT_NE(out.find("discovery server"), std::string::npos) << out;
    EXPECT_EQ(read_file(dir + "/sim/states.csv"), read_file(dir + "/" + transport + "/states.csv"))
        << transport;
  }
  fs::remove_all(dir);
}

// A rogue writer floods robot 0's command topic with non-finite commands during a realtime
// run: the plant drops and counts every one of them and the formation still converges.
TEST(FormationRun, NonFiniteCommandsAreDroppedAndCounted) {
  const std::string dir = temp_dir();
  const int domain = 158;
  const std::string cmd = kBin + "/formation run " + kSrc +
                          "/configs/default.yaml --mode realtime --quiet --domain " +
                          std::to_string(domain) + " --set time.duration_s=12 --out " + dir +
                          "/nan > " + dir + "/out.txt 2>&1";
  const pid_t launcher = start_shell(cmd);
  ASSERT_GE(launcher, 0);
  long sent = 0;
  {
    // The run holds a block of participant ids on its domain; its lock files name it. The
    // rogue joins as a guest with an id of its own (a writer outside the run matches nobody).
    const std::vector<formation::dds::IdBlock> runs = runs_on(domain);
    ASSERT_EQ(runs.size(), 1u);
    formation::dds::IdClaim own(domain, 1, runs[0].run_id, -1, false);
    const auto po = formation::dds::guest_options(runs[0], own.block().first,
                                                  formation::dds::Transport::kShm, "rogue");
    formation::dds::Participant rogue(po);
    formation::dds::Writer<formation::msg::CommandPubSubType> w(
        rogue, formation::dds::command_topic(0), formation::dds::realtime_qos(0.03, 0.5));
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (w.matched() < 1 && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    formation::msg::Command bad;
    bad.robot_id(0);
    bad.input({std::nan(""), 1.0});
    for (int i = 0; i < 300; ++i) {  // 3 s
      bad.step(1000000 + i);
      if (w.write(bad)) ++sent;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  int status = 0;
  ASSERT_EQ(waitpid(launcher, &status, 0), launcher);
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_EQ(WEXITSTATUS(status), 0) << read_file(dir + "/out.txt");
  const auto plant = nlohmann::json::parse(read_file(dir + "/nan/logs/plant0.stats.json"));
  EXPECT_GT(plant["invalid_commands"].get<long>(), 0) << "sent " << sent;
  EXPECT_LE(plant["invalid_commands"].get<long>(), sent);
  const auto s = summary(dir + "/nan");
  EXPECT_GE(s["invalid_samples_dropped"].get<long>(), plant["invalid_commands"].get<long>());
  EXPECT_LT(s["final_formation_error"].get<double>(), 0.05);
  fs::remove_all(dir);
}

/// A realtime `formation run` of a config: it exits 0, the robots start more than
/// min_max_formation_m off formation, and end within the bounds (realtime loops sample each
/// other up to a period late; the loop still converges).
void expect_realtime_converges(const std::string& config, int domain, const std::string& sets,
                               double min_max_formation_m, double final_formation_m,
                               double final_tracking_m,
                               const std::function<void(const fs::path&)>& check_run = nullptr) {
  const std::string dir = temp_dir();
  std::string out;
  ASSERT_EQ(sh(kBin + "/formation run " + kSrc + "/configs/" + config +
                   " --mode realtime --quiet --domain " + std::to_string(domain) + " " + sets +
                   " --out " + dir + "/rt",
               out),
            0)
      << out;
  const auto s = summary(dir + "/rt");
  EXPECT_EQ(s["mode"], "realtime");
  EXPECT_GT(s["max_formation_error"].get<double>(), min_max_formation_m);
  EXPECT_LT(s["final_formation_error"].get<double>(), final_formation_m);
  EXPECT_LT(s["final_tracking_error"].get<double>(), final_tracking_m);
  EXPECT_TRUE(s.contains("deadline_miss_ratio"));
  EXPECT_GT(s["latency_p50_s"].get<double>(), 0.0);
  if (check_run) check_run(dir + "/rt");
  fs::remove_all(dir);
}

// A catalogue tracker on the wall clock: ADP + DOB on slipping robots at 100 Hz (the compare
// scenario at dt = 0.01 s), 15 s. `formation sim` ends at 1.6e-4 m formation, 6.4e-4 m tracking;
// realtime sampling adds a little.
TEST(FormationRun, RealtimeAdpDobFormationConverges) {
  expect_realtime_converges("compare/00_adp_dob.yaml", 167,
                            "--set time.dt_s=0.01 --set time.duration_s=15", 0.3, 0.05, 0.05);
}

// 20 s at 100 Hz in real time; the robots start 2.5 m off. The plants log their state every
// 100 steps (plant_state.csv, merged from the plant processes): every robot's rows at steps 0,
// 100, ..., 1900, each block the manifest's state names then the applied inputs.
TEST(FormationRun, RealtimeConvergesOnTheDefaultScenario) {
  expect_realtime_converges(
      "default.yaml", 152, "--set time.duration_s=20 --set output.plant_state_every=100", 1.0, 0.05,
      0.1, [](const fs::path& run) {
        const auto manifest = nlohmann::json::parse(read_file(run / "manifest.json"));
        const auto& robots = manifest["robots"];
        std::map<std::pair<long, int>, std::vector<std::string>> blocks;
        std::ifstream in(run / "plant_state.csv");
        std::string line;
        std::getline(in, line);
        EXPECT_EQ(line, "step,t_s,robot,variable,value");
        long last_step = -1;
        while (std::getline(in, line)) {
          std::stringstream ss(line);
          std::vector<std::string> c;
          std::string cell;
          while (std::getline(ss, cell, ',')) c.push_back(cell);
          ASSERT_EQ(c.size(), 5u) << line;
          const long step = std::stol(c[0]);
          EXPECT_GE(step, last_step) << line;  // ordered by step
          last_step = step;
          blocks[{step, std::stoi(c[2])}].push_back(c[3]);
        }
        EXPECT_EQ(blocks.size(), 20u * robots.size());
        for (const auto& [key, names] : blocks) {
          EXPECT_EQ(key.first % 100, 0);
          std::vector<std::string> want = robots[key.second]["state_names"];
          for (const std::string& n : robots[key.second]["input_names"])
            want.push_back("applied." + n);
          EXPECT_EQ(names, want) << key.first << " " << key.second;
        }
      });
}

// N = 20 in lockstep: 42 processes converge, and the run equals `formation sim` byte for byte.
TEST(FormationRun, TwentyAgentsFortyTwoProcessesConverge) {
  const std::string dir = temp_dir();
  std::string out;
  ASSERT_EQ(sh(kBin + "/formation run " + kSrc +
                   "/configs/ring20.yaml --quiet --domain 153 --out " + dir + "/r20",
               out),
            0)
      << out;
  ASSERT_EQ(
      sh(kBin + "/formation sim " + kSrc + "/configs/ring20.yaml --quiet --out " + dir + "/sim",
         out),
      0)
      << out;
  for (const char* f : {"states.csv", "metrics.csv", "links.csv"}) {
    EXPECT_EQ(read_file(dir + "/sim/" + f), read_file(dir + "/r20/" + f)) << f;
  }
  const auto s = summary(dir + "/r20");
  EXPECT_TRUE(s["teardown_aborts"].empty()) << s["teardown_aborts"].dump();
  EXPECT_EQ(s["steps"], 1500);
  EXPECT_LT(s["final_formation_error"].get<double>(), 1e-3);
  int logs = 0;
  for (const auto& e : fs::directory_iterator(dir + "/r20/logs")) {
    if (e.path().extension() == ".log" && e.path().filename() != "launcher.log") ++logs;
  }
  EXPECT_EQ(logs, 42);
  fs::remove_all(dir);
}

// N = 50 on the wall clock at 20 Hz (102 processes, through the launcher's discovery server):
// every process matches, the run keeps its deadlines (measured: 0.34 % misses, all in the
// first second) and the formation converges. Bounds are generous for a loaded machine.
TEST(FormationRun, FiftyAgentsRealtimeAtTwentyHertz) {
  const std::string dir = temp_dir();
  std::string out;
  ASSERT_EQ(sh(kBin + "/formation run " + kSrc +
                   "/configs/default.yaml --mode realtime --domain 160 --match-timeout 150 " +
                   "--set robots.count=50 --set robots.initial='{layout: circle, radius_m: 2}' " +
                   "--set formation.shape=polygon --set graph.topology=ring --set time.dt_s=0.05 " +
                   "--set time.duration_s=6 --out " + dir + "/rt50",
               out),
            0)
      << out;
  EXPECT_NE(out.find("discovery server"), std::string::npos) << out;
  const auto s = summary(dir + "/rt50");
  // 6 s at 20 Hz: 120 steps; on the wall clock the last one or two may end the run unrecorded
  // (one suite run recorded 119).
  EXPECT_GE(s["steps"].get<int>(), 114);
  EXPECT_LE(s["steps"].get<int>(), 120);
  EXPECT_EQ(s["process_counters"].size(), 102u) << s["process_counters"].dump();
  EXPECT_LT(s["deadline_miss_ratio"].get<double>(), 0.05);
  EXPECT_EQ(s["invalid_samples_dropped"], 0);
  EXPECT_LT(s["final_formation_error"].get<double>(), 0.2);
  EXPECT_TRUE(s["teardown_aborts"].empty()) << s["teardown_aborts"].dump();
  fs::remove_all(dir);
}

// The graph as DDS sees it: on a directed graph agent j's agent_state writer matches exactly
// the agents i with a_ij != 0 (lockstep: the monitor does not read agent_state).
TEST(FormationRun, AgentReadersMatchExactlyTheInNeighbours) {
  const std::string dir = temp_dir();
  std::string out;
  const std::string adjacency = "[[0,1,0,0,0],[0,0,1,0,0],[1,0,0,0,1],[0,1,1,0,0],[0,0,0,1,0]]";
  ASSERT_EQ(sh(kBin + "/formation run " + kSrc +
                   "/configs/seed000_square_line.yaml --quiet --domain 154 " +
                   "--set robots.count=5 --set robots.initial='{layout: circle, radius_m: 1}' " +
                   "--set formation.shape=polygon --set graph.topology=explicit --set "
                   "graph.directed=true " +
                   "--set 'graph.adjacency=" + adjacency + "' --set time.duration_s=1 --out " +
                   dir + "/g",
               out),
            0)
      << out;
  const int a[5][5] = {
      {0, 1, 0, 0, 0}, {0, 0, 1, 0, 0}, {1, 0, 0, 0, 1}, {0, 1, 1, 0, 0}, {0, 0, 0, 1, 0}};
  for (int j = 0; j < 5; ++j) {
    const auto stats =
        nlohmann::json::parse(read_file(dir + "/g/logs/agent" + std::to_string(j) + ".stats.json"));
    int out_degree = 0;
    std::vector<int> in;
    for (int i = 0; i < 5; ++i) {
      out_degree += a[i][j];
      if (a[j][i]) in.push_back(i);
    }
    EXPECT_EQ(stats["agent_state_readers_matched"].get<int>(), out_degree) << "agent " << j;
    EXPECT_EQ(stats["in_neighbours"].get<std::vector<int>>(), in) << "agent " << j;
    for (int m : stats["neighbour_writers_matched"]) EXPECT_EQ(m, 1) << "agent " << j;
  }
  fs::remove_all(dir);
}

TEST(FormationRun, KilledAgentIsReportedAndNothingIsLeftBehind) {
  const std::string dir = temp_dir();
  const std::string domain = "155";
  const std::string cmd =
      kBin + "/formation run " + kSrc + "/configs/default.yaml --quiet --domain " + domain +
      " --set time.duration_s=100000 --out " + dir + "/k > " + dir + "/out.txt 2>&1";
  const pid_t launcher = start_shell(cmd);
  ASSERT_GE(launcher, 0);
  // Wait (bounded) until the run is under way: the monitor has written rows.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  std::vector<pid_t> agent;
  while (std::chrono::steady_clock::now() < deadline) {
    agent = processes_with({"formation-agent", "--domain " + domain, "--id 2"});
    std::error_code ec;
    if (!agent.empty() && fs::exists(dir + "/k/metrics.csv") &&
        fs::file_size(dir + "/k/metrics.csv", ec) > 4096)
      break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_EQ(agent.size(), 1u) << "agent2 of this run not found";
  ASSERT_EQ(kill(agent[0], SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(waitpid(launcher, &status, 0), launcher);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_NE(WEXITSTATUS(status), 0);
  const std::string out = read_file(dir + "/out.txt");
  EXPECT_NE(out.find("agent2 (pid " + std::to_string(agent[0]) + ") was killed by signal 9"),
            std::string::npos)
      << out;
  EXPECT_TRUE(processes_with({"--domain " + domain, "formation-"}).empty())
      << "processes left behind";
  // No shared-memory port file of this domain is left (ports 7400 + 250 d ...).
  const int base = 7400 + 250 * std::stoi(domain);
  for (const auto& e : fs::directory_iterator("/dev/shm")) {
    const std::string n = e.path().filename().string();
    const auto pos = n.find("fastrtps_port");
    if (pos == std::string::npos) continue;
    const int port = std::atoi(n.c_str() + pos + 13);
    EXPECT_FALSE(port >= base && port < base + 250) << "stale " << n;
  }
  fs::remove_all(dir);
}

// The processes the launcher starts inherit none of its descriptors: over UDP with the
// discovery server (which lives in the launcher), no child holds one of the launcher's sockets.
// (They did: every child kept the server's ports open, so the ports outlived the launcher.)
TEST(FormationRun, ProcessesDoNotInheritTheLaunchersSockets) {
  const std::string dir = temp_dir();
  const std::string domain = "204";
  const std::string cmd = kBin + "/formation run " + kSrc +
                          "/configs/default.yaml --mode realtime --transport udp --discovery "
                          "server --quiet --domain " +
                          domain + " --set time.duration_s=6 --out " + dir + "/r > " + dir +
                          "/out.txt 2>&1";
  const pid_t shell = start_shell(cmd);
  ASSERT_GE(shell, 0);
  // Bounded wait until the run records (every process is up and matched).
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < deadline) {
    std::error_code ec;
    if (fs::exists(dir + "/r/metrics.csv") && fs::file_size(dir + "/r/metrics.csv", ec) > 1024)
      break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  // The launcher: `formation run` itself, not the shell around it (unless the shell exec'ed it).
  std::vector<pid_t> launcher = processes_with({"formation run", "--domain " + domain});
  if (launcher.size() > 1) std::erase(launcher, shell);
  const std::vector<pid_t> children = processes_with({kBin + "/formation-", "--domain " + domain});
  ASSERT_EQ(launcher.size(), 1u);
  EXPECT_EQ(children.size(), 10u);
  const std::set<std::string> own = sockets_of(launcher[0]);
  EXPECT_GE(own.size(), 2u);  // the server's metatraffic and user ports, at least
  for (pid_t child : children) {
    const std::set<std::string> theirs = sockets_of(child);
    EXPECT_FALSE(theirs.empty()) << "pid " << child;
    for (const std::string& s : theirs) {
      EXPECT_EQ(own.count(s), 0u) << "pid " << child << " holds the launcher's " << s;
    }
  }
  int status = 0;
  ASSERT_EQ(waitpid(shell, &status, 0), shell);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << read_file(dir + "/out.txt");
  fs::remove_all(dir);
}

// The same sweep, in-process and distributed (lockstep processes), gives the same table.
TEST(FormationRun, SweepWithTheRunEngineEqualsTheSimEngine) {
  const std::string dir = temp_dir();
  std::string out;
  const std::string args =
      kSrc + "/configs/delay_ring4.yaml --vary network.delay_s=0.2,0.4 --seeds 2 " +
      "--set time.duration_s=1 --set time.dt_s=0.01 --quiet --no-plot --jobs 2 ";
  ASSERT_EQ(sh(kBin + "/formation sweep " + args + "--out " + dir + "/sim", out), 0) << out;
  ASSERT_EQ(
      sh(kBin + "/formation sweep " + args + "--engine run --domain-base 170 --out " + dir + "/run",
         out),
      0)
      << out;
  const std::string a = read_file(dir + "/sim/sweep.csv");
  EXPECT_EQ(std::count(a.begin(), a.end(), '\n'), 5);
  EXPECT_EQ(a, read_file(dir + "/run/sweep.csv"));
  // Resuming a finished sweep runs nothing and writes the same table.
  ASSERT_EQ(sh(kBin + "/formation sweep " + args + "--out " + dir + "/sim", out), 0) << out;
  EXPECT_EQ(a, read_file(dir + "/sim/sweep.csv"));
  fs::remove_all(dir);
}

// Two different runs on one domain at once (two users on one lab server): each is isolated by
// its run id, equals its own `formation sim`, and says it saw the other.
TEST(FormationRun, TwoRunsOnOneDomainAreIsolated) {
  const std::string dir = temp_dir();
  const std::string domain = "168";
  const std::vector<std::string> configs = {"default.yaml", "seed000_triangle_line.yaml"};
  std::vector<pid_t> launchers;
  for (std::size_t r = 0; r < configs.size(); ++r) {
    const std::string name = run_name(r);
    launchers.push_back(start_shell(kBin + "/formation run " + kSrc + "/configs/" + configs[r] +
                                    " --quiet --set time.duration_s=30 --domain " + domain +
                                    " --out " + dir + "/" + name + " > " + dir + "/" + name +
                                    ".txt 2>&1"));
    // Both at once: each claims its own block of participant ids on the domain (dds/ids.hpp),
    // so their shared-memory ports never meet.
  }
  for (std::size_t r = 0; r < configs.size(); ++r) {
    int status = 0;
    ASSERT_EQ(waitpid(launchers[r], &status, 0), launchers[r]);
    const std::string name = run_name(r);
    ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
        << read_file(dir + "/" + name + ".txt");
  }
  for (std::size_t r = 0; r < configs.size(); ++r) {
    const std::string name = run_name(r);
    std::string out;
    ASSERT_EQ(sh(kBin + "/formation sim " + kSrc + "/configs/" + configs[r] +
                     " --quiet --set time.duration_s=30 --out " + dir + "/sim" + name,
                 out),
              0)
        << out;
    EXPECT_EQ(read_file(dir + "/sim" + name + "/states.csv"),
              read_file(dir + "/" + name + "/states.csv"))
        << name;
    EXPECT_EQ(read_file(dir + "/sim" + name + "/metrics.csv"),
              read_file(dir + "/" + name + "/metrics.csv"))
        << name;
    EXPECT_EQ(read_file(dir + "/sim" + name + "/links.csv"),
              read_file(dir + "/" + name + "/links.csv"))
        << name;
    const auto s = summary(dir + "/" + name);
    const auto other = summary(dir + "/" + run_name(1 - r));
    ASSERT_TRUE(s.contains("foreign_runs_seen"))
        << name << ": " << read_file(dir + "/" + name + ".txt");
    EXPECT_EQ(s["foreign_runs_seen"], nlohmann::json::array({other["run_id"]})) << name;
    EXPECT_NE(read_file(dir + "/" + name + ".txt")
                  .find("another run (" + other["run_id"].get<std::string>()),
              std::string::npos);
  }
  fs::remove_all(dir);
}

// One truth for counters: an agent SIGKILLed in a realtime run; the run's final counter line
// (the sum of what every process reported, the dead agent's last report included) equals
// summary.json, and no progress line ever showed more.
TEST(FormationRun, PrintedCountersAgreeWithTheSummaryAfterAProcessDied) {
  const std::string dir = temp_dir();
  const std::string domain = "169";
  const pid_t launcher =
      start_shell(kBin + "/formation run " + kSrc + "/configs/default.yaml --mode realtime " +
                  "--set time.duration_s=8 --domain " + domain + " --out " + dir + "/c > " + dir +
                  "/out.txt 2>&1");
  ASSERT_GE(launcher, 0);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  std::vector<pid_t> agent;
  while (std::chrono::steady_clock::now() < deadline) {
    agent = processes_with({"formation-agent", "--domain " + domain, "--id 2"});
    std::error_code ec;
    if (!agent.empty() && fs::exists(dir + "/c/metrics.csv") &&
        fs::file_size(dir + "/c/metrics.csv", ec) > 20000)
      break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_EQ(agent.size(), 1u);
  ASSERT_EQ(kill(agent[0], SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(waitpid(launcher, &status, 0), launcher);
  const std::string out = read_file(dir + "/out.txt");
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << out;
  const auto s = summary(dir + "/c");
  ASSERT_TRUE(s["process_counters"].contains("agent2")) << s.dump(1);  // its last report
  long misses = -1, halted = -1, drops = -1, resends = -1;
  long max_misses = 0, max_halted = 0;
  std::stringstream lines(out);
  std::string line;
  while (std::getline(lines, line)) {
    long a = 0, b = 0, c = 0, d = 0;
    if (std::sscanf(line.c_str(),
                    "final: deadline misses %ld halted steps %ld link drops %ld re-sends %ld", &a,
                    &b, &c, &d) == 4) {
      misses = a, halted = b, drops = c, resends = d;
    }
    const auto at = line.find("deadline misses ");
    if (line.rfind("t ", 0) == 0 && at != std::string::npos &&
        std::sscanf(line.c_str() + at, "deadline misses %ld halted steps %ld", &a, &b) == 2) {
      max_misses = std::max(max_misses, a);
      max_halted = std::max(max_halted, b);
    }
  }
  ASSERT_GE(misses, 0) << out;
  EXPECT_EQ(misses, s["deadline_misses"].get<long>());
  EXPECT_EQ(halted, s["halted_steps"].get<long>());
  EXPECT_EQ(drops, s["link_dropped"].get<long>());
  EXPECT_EQ(resends, s["lockstep_resends"].get<long>());
  EXPECT_LE(max_misses, misses);
  EXPECT_LE(max_halted, halted);
  EXPECT_GT(halted, 0);  // plant2 halted once its agent was gone
  fs::remove_all(dir);
}

TEST(FormationRun, BadScenarioExitsTwoBeforeLaunching) {
  const std::string dir = temp_dir();
  std::string out;
  EXPECT_EQ(sh(kBin + "/formation run " + kSrc +
                   "/configs/default.yaml --domain 156 --set consensus.kp=-1 --out " + dir + "/bad",
               out),
            2);
  EXPECT_NE(out.find("consensus.kp"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir + "/bad"));
  fs::remove_all(dir);
}

// A run whose participant ids would need ports above 65535 on its domain is refused before
// anything starts: 40 robots are 83 participants, and domain 232 holds ids 0-62.
TEST(FormationRun, RunThatDoesNotFitItsDomainIsRefusedBeforeLaunching) {
  const std::string dir = temp_dir();
  std::string out;
  EXPECT_EQ(sh(kBin + "/formation run " + kSrc +
                   "/configs/default.yaml --domain 232 --set robots.count=40 --set "
                   "robots.initial='{layout: circle, radius_m: 2}' --set formation.shape=polygon "
                   "--set graph.topology=ring --out " +
                   dir + "/big",
               out),
            2);
  EXPECT_NE(out.find("83 participants do not fit domain 232: participant id 82 would need port "
                     "65575 (> 65535); use a lower --domain"),
            std::string::npos)
      << out;
  EXPECT_FALSE(fs::exists(dir + "/big"));
  fs::remove_all(dir);
}

}  // namespace
