// The process layer without DDS: the realtime stale-input policy (core), the mailbox template
// (both time modes), the lockstep re-send history and the counters' round trip.

#include <gtest/gtest.h>

#include <cmath>

#include "core/control/realtime_policy.hpp"
#include "dds/mailbox.hpp"
#include "process/counters.hpp"
#include "process/lockstep.hpp"

namespace {

using namespace formation;

struct Msg {
  long long k = 0;
  double value = 0.0;
  long long step() const { return k; }
};

TEST(RealtimePolicy, FreshInputsDoNotHalt) {
  RealtimeInputAges a;
  a.leader_s = 0.01;
  a.plant_s = 0.0;
  a.neighbours_s = {0.02, 0.049};
  a.neighbour_held = {true, false};
  const auto d = decide_realtime_inputs(a, 0.05, StaleNeighbourPolicy::kHold);
  EXPECT_FALSE(d.halt);
  EXPECT_EQ(d.stale_neighbours, 0);
  EXPECT_EQ(d.neighbours, (std::vector<NeighbourUse>{NeighbourUse::kFresh, NeighbourUse::kFresh}));
}

TEST(RealtimePolicy, MissingOrStaleReferenceOrStateHalts) {
  RealtimeInputAges a;
  a.leader_s = -1.0;  // never heard
  a.plant_s = 0.0;
  EXPECT_TRUE(decide_realtime_inputs(a, 0.05, StaleNeighbourPolicy::kHold).halt);
  a.leader_s = 0.0;
  a.plant_s = 0.051;
  EXPECT_TRUE(decide_realtime_inputs(a, 0.05, StaleNeighbourPolicy::kHold).halt);
  a.plant_s = 0.05;  // exactly the timeout: still fresh
  EXPECT_FALSE(decide_realtime_inputs(a, 0.05, StaleNeighbourPolicy::kHold).halt);
  a.plant_in_time = false;  // this tick's state came late
  EXPECT_TRUE(decide_realtime_inputs(a, 0.05, StaleNeighbourPolicy::kHold).halt);
}

TEST(RealtimePolicy, StaleNeighbourIsHeldDroppedOrHalts) {
  RealtimeInputAges a;
  a.leader_s = 0.0;
  a.plant_s = 0.0;
  a.neighbours_s = {0.2, 0.2, -1.0};
  a.neighbour_held = {true, false, false};
  const auto hold = decide_realtime_inputs(a, 0.05, StaleNeighbourPolicy::kHold);
  EXPECT_FALSE(hold.halt);
  EXPECT_EQ(hold.stale_neighbours, 3);
  // Hold needs an earlier fresh state; without one the term is left out.
  EXPECT_EQ(hold.neighbours, (std::vector<NeighbourUse>{NeighbourUse::kHeld, NeighbourUse::kLeftOut,
                                                        NeighbourUse::kLeftOut}));
  const auto drop = decide_realtime_inputs(a, 0.05, StaleNeighbourPolicy::kDrop);
  EXPECT_FALSE(drop.halt);
  EXPECT_EQ(drop.neighbours[0], NeighbourUse::kLeftOut);
  const auto halt = decide_realtime_inputs(a, 0.05, StaleNeighbourPolicy::kHalt);
  EXPECT_TRUE(halt.halt);
  EXPECT_EQ(halt.stale_neighbours, 3);
}

TEST(RealtimePolicy, PolicyNamesAndCommandStaleness) {
  EXPECT_EQ(parse_stale_neighbour_policy("drop"), StaleNeighbourPolicy::kDrop);
  EXPECT_THROW(parse_stale_neighbour_policy("ignore"), std::invalid_argument);
  EXPECT_FALSE(command_is_stale(false, 10.0, 0.05));  // before the first command: stands still
  EXPECT_TRUE(command_is_stale(true, 0.06, 0.05));
  EXPECT_FALSE(command_is_stale(true, 0.04, 0.05));
}

// A catch-up advances the virtual reference over at most kMaxCatchUpSteps periods. The
// reference of eq. (30) under the PD consensus command (kp = 1, kv = 2, held over the step)
// pinned to a leader at 0: stepped over the whole gap of an agent that is 30 steps late at
// 20 Hz every step (1.5 s), it diverges; over the capped step it converges.
TEST(RealtimePolicy, CatchUpStepIsCappedSoTheReferenceStaysStable) {
  EXPECT_DOUBLE_EQ(realtime_step_elapsed_s(1, 0.05), 0.05);
  EXPECT_DOUBLE_EQ(realtime_step_elapsed_s(0, 0.05), 0.05);
  EXPECT_DOUBLE_EQ(realtime_step_elapsed_s(30, 0.05), kMaxCatchUpSteps * 0.05);
  auto final_distance = [](double dt) {
    double p = 1.0, v = 0.0;
    for (int i = 0; i < 200; ++i) {
      const double u = -1.0 * p - 2.0 * v;
      p += v * dt + 0.5 * u * dt * dt;
      v += u * dt;
    }
    return std::abs(p);
  };
  EXPECT_GT(final_distance(30 * 0.05), 1e6);
  EXPECT_LT(final_distance(realtime_step_elapsed_s(30, 0.05)), 1e-3);
}

TEST(Mailbox, LockstepTakesByStepAndIgnoresResendsOfUsedSteps) {
  dds::Mailbox<Msg> box;
  EXPECT_TRUE(box.put({3, 3.0}));
  EXPECT_TRUE(box.put({1, 1.0}));
  EXPECT_TRUE(box.has(1));
  EXPECT_FALSE(box.has(2));
  EXPECT_EQ(box.take(1).value, 1.0);
  EXPECT_FALSE(box.put({1, 9.0}));  // a re-send of a used step: ignored, not counted
  EXPECT_FALSE(box.put({0, 9.0}));
  EXPECT_TRUE(box.put({2, 2.0}));
  EXPECT_TRUE(box.put({3, 3.5}));  // a re-send of a step not used yet replaces it
  EXPECT_EQ(box.received(), 4);
  EXPECT_EQ(box.take(3).value, 3.5);
  EXPECT_FALSE(box.has(2));  // taking step 3 used every earlier step
}

TEST(Mailbox, RealtimeReleasesOnlyNewerSamplesWhenDue) {
  dds::Mailbox<Msg> box(dds::Released::kKept);
  box.arrive({5, 5.0}, 1.0);
  box.arrive({4, 4.0}, 0.5);  // older, released first
  box.arrive({6, 6.0}, 2.0);  // held back by the link
  std::vector<long long> released;
  box.release_due(0.6, [&](double, const Msg& m) { released.push_back(m.step()); });
  EXPECT_EQ(box.latest_step(), 4);
  box.release_due(1.5, [&](double, const Msg& m) { released.push_back(m.step()); });
  EXPECT_EQ(box.latest_step(), 5);
  EXPECT_DOUBLE_EQ(box.latest_received_s(), 1.0);
  EXPECT_EQ(box.pending(), 1u);
  box.arrive({3, 3.0}, 1.5);  // late and older than the newest: never becomes latest
  box.release_due(2.5, [&](double, const Msg& m) { released.push_back(m.step()); });
  EXPECT_EQ(released, (std::vector<long long>{4, 5, 6}));
  EXPECT_EQ(box.latest().value, 6.0);
  EXPECT_EQ(box.take_released().size(), 3u);
  EXPECT_TRUE(box.take_released().empty());
}

// A reader that uses only the newest sample (the realtime monitor, an agent's neighbours) keeps
// nothing else: before, every released sample stayed in the list for the whole run (the
// realtime monitor's PSS grew to 20 MiB in 10 s at N = 20).
TEST(Mailbox, RealtimeLatestOnlyKeepsNoReleasedList) {
  dds::Mailbox<Msg> box;
  for (long long k = 0; k < 1000; ++k) {
    box.arrive({k, static_cast<double>(k)}, 0.0);
    box.release_due(0.0);
  }
  EXPECT_EQ(box.latest_step(), 999);
  EXPECT_EQ(box.received(), 1000);
  EXPECT_EQ(box.released(), 0u);
  dds::Mailbox<Msg> kept(dds::Released::kKept);
  for (long long k = 0; k < 10; ++k) {
    kept.arrive({k, static_cast<double>(k)}, 0.0);
    kept.release_due(0.0);
  }
  EXPECT_EQ(kept.released(), 10u);
}

struct CountingWriter {
  std::vector<long long> written;
  bool write(Msg& m) {
    written.push_back(m.step());
    return true;
  }
};

TEST(LockstepConstants, HeartbeatPeriodGrowsWithTheRunFromTenRobots) {
  EXPECT_DOUBLE_EQ(process::lockstep::heartbeat_period_s(1), process::lockstep::kHeartbeatPeriodS);
  EXPECT_DOUBLE_EQ(process::lockstep::heartbeat_period_s(10), 0.1);
  EXPECT_DOUBLE_EQ(process::lockstep::heartbeat_period_s(20), 0.2);
  EXPECT_DOUBLE_EQ(process::lockstep::heartbeat_period_s(50), 0.5);
  EXPECT_DOUBLE_EQ(process::lockstep::heartbeat_period_s(100), 1.0);
  EXPECT_DOUBLE_EQ(process::lockstep::heartbeat_period_s(1000), 1.0);
}

TEST(LockstepHistory, KeepsTheLastStepsAndResendsTheChosenOnes) {
  process::lockstep::History<Msg> h;
  const long long n = static_cast<long long>(process::lockstep::kResendHistory) + 10;
  for (long long k = 0; k < n; ++k) h.add({k, 0.0});
  EXPECT_EQ(h.size(), process::lockstep::kResendHistory);
  CountingWriter w;
  EXPECT_EQ(h.resend(w), static_cast<long>(process::lockstep::kResendHistory));
  EXPECT_EQ(w.written.front(), 10);
  EXPECT_EQ(w.written.back(), n - 1);
  CountingWriter later;
  EXPECT_EQ(h.resend(later, [&](const Msg& m) { return m.step() > n - 4; }), 3);
}

TEST(Counters, RoundTripAndSum) {
  process::Counters a;
  a.ticks = 10;
  a.deadline_misses = 2;
  a.halted_steps = 3;
  a.link_dropped = 4;
  a.resends = 5;
  a.invalid_samples = 6;
  const process::Counters b = process::Counters::from_json(a.to_json());
  EXPECT_EQ(b.to_json(), a.to_json());
  process::Counters sum = a;
  sum += b;
  EXPECT_EQ(sum.deadline_misses, 4);
  EXPECT_EQ(sum.invalid_samples, 12);
  EXPECT_EQ(sum.ticks, 20);
}

}  // namespace
