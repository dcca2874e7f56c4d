#pragma once
/// Conversions between core structs and the IDL messages, and the sanity check of every
/// received sample (a non-finite field makes the sample invalid: counted, never used).

#include "core/control/agent.hpp"
#include "core/formation.hpp"
#include "core/model/plant.hpp"
#include "formation.h"

namespace formation::dds {

msg::LeaderState to_msg(const LeaderState& l, long long step);
LeaderState from_msg(const msg::LeaderState& m);
bool is_valid(const msg::LeaderState& m);

msg::PlantState to_msg(const PlantOutput& out, const PlantState& x, int robot, long long step, double t_s);
PlantOutput output_of(const msg::PlantState& m);
/// False if sizes do not fit kMaxPlantState.
bool state_of(const msg::PlantState& m, PlantState& x);
bool is_valid(const msg::PlantState& m, int expected_state_dim);

msg::AgentState to_msg(const AgentShared& s, int robot, long long step, double t_s);
AgentShared from_msg(const msg::AgentState& m);
bool is_valid(const msg::AgentState& m);

bool is_valid(const msg::Command& m, int expected_input_dim);

}  // namespace formation::dds
