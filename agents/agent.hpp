#pragma once
/// formation-agent --id I: robot I's controller (consensus layer + tracking controller), one
/// class per time mode over what both share (AgentIo). Reads formation/leader (lockstep:
/// formation/leader_batch), formation/robot<I>/plant_state and formation/robot<J>/agent_state
/// for its in-neighbours J only (a_IJ != 0); writes formation/robot<I>/agent_state and
/// formation/robot<I>/command, and in lockstep formation/robot<I>/record for the monitor.

#include <memory>
#include <nlohmann/json.hpp>
#include <vector>

#include "core/control/agent.hpp"
#include "core/model/plant.hpp"
#include "core/network/link_model.hpp"
#include "core/stats.hpp"
#include "dds/endpoint.hpp"
#include "dds/mailbox.hpp"
#include "formationPubSubTypes.h"
#include "io/controller_state.hpp"
#include "process/counters.hpp"
#include "process/node.hpp"

namespace formation::agent {

/// The agent's scenario pieces, endpoints and mailboxes (both time modes).
class AgentIo {
 public:
  explicit AgentIo(process::Node& node);
  /// Waits for every peer and the start command (false: timed out or stopped).
  bool await_start();

  process::Node& node;
  const scenario::Scenario& sc;
  const int id;
  std::vector<int> neighbours;  // in-neighbours j != id, a_ij != 0
  std::vector<double> weights;
  int out_degree = 0;
  std::unique_ptr<Plant> plant_model;  // for the state and input sizes only
  dds::Mailbox<msg::LeaderState> leader;
  dds::Mailbox<msg::PlantState> plant;
  std::vector<dds::Mailbox<msg::AgentState>> neighbour;
  /// Realtime: the link fault model of each neighbour link (seeded like lockstep's), applied on
  /// receipt with a timed delivery queue; empty in lockstep. Guarded by the node mutex.
  std::vector<LinkModel> realtime_links;
  std::vector<long> link_dropped;  // realtime, per neighbour
  std::vector<long> link_delayed;
  std::vector<Samples> neighbour_age_s;
  Samples plant_age_s;
  long invalid = 0;
  std::unique_ptr<dds::Reader<msg::LeaderStatePubSubType>> leader_reader;        // realtime
  std::unique_ptr<dds::Reader<msg::LeaderBatchPubSubType>> leader_batch_reader;  // lockstep
  std::unique_ptr<dds::Reader<msg::PlantStatePubSubType>> plant_reader;
  std::vector<std::unique_ptr<dds::Reader<msg::AgentStatePubSubType>>> neighbour_readers;
  std::unique_ptr<dds::Writer<msg::AgentStatePubSubType>> state_writer;
  std::unique_ptr<dds::Writer<msg::CommandPubSubType>> command_writer;
  std::unique_ptr<dds::Writer<msg::RecordBatchPubSubType>> record_writer;  // lockstep
  int matched_state_readers = 0;  // recorded at the start (graph-matching test)
  std::vector<int> matched_neighbour_writers;

  /// The command message for step k (the output and desired state it was computed from).
  msg::Command command_msg(long k, double t, const msg::PlantState& pm, const PlantOutput& output,
                           const AgentShared& shared, const Vec2& reference, const Vec2& command,
                           const PlantInput& input, bool halt) const;
  /// The leader's writers matched (of formation/leader or, in lockstep, formation/leader_batch).
  int leader_writers() const;
  /// The readers command_writer waits for: the plant, and in realtime the monitor.
  int command_readers() const;
  /// controller_state rows of this agent (output.controller_state_every > 0 and a run
  /// directory), else null.
  std::unique_ptr<io::ControllerStateWriter> controller_state_writer() const;
  /// The stats file's common fields.
  nlohmann::json stats(const process::Counters& counters, const nlohmann::json& link_rows) const;

 private:
  /// Stores a received sample (listener thread).
  template <class Msg>
  void store(dds::Mailbox<Msg>& box, const Msg& m, bool valid, int neighbour);
};

/// Lockstep: step k waits for every input of step k; the same AgentRuntime as `formation sim`
/// decides what the links deliver. Returns the process exit code.
int run_lockstep(AgentIo& io);
/// Realtime: the newest inputs at the control rate, with the scenario's stale-neighbour policy.
int run_realtime(AgentIo& io);

}  // namespace formation::agent
