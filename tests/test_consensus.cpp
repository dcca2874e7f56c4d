// Consensus laws (seed 000 eq. 25, 31) against hand computation and their closed-loop theory.

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <memory>
#include <vector>

#include "core/control/agent.hpp"
#include "core/control/consensus.hpp"
#include "core/graph.hpp"

namespace formation {
namespace {

ConsensusSelf make_self(Vec2 p, Vec2 v, Vec2 pd, Vec2 vd, Vec2 ad) {
  ConsensusSelf s;
  s.p = p;
  s.v = v;
  s.desired.p = pd;
  s.desired.v = vd;
  s.desired.a = ad;
  return s;
}

TEST(Consensus, SingleIntegratorLawByHand) {
  ConsensusParams params;
  params.order = ConsensusOrder::kSingle;
  params.kp = 2.0;
  // e_i = (1, -1); neighbours e_j = (0, 0) w 1 and (3, 1) w 0.5; feed-forward (0.5, 0.25).
  const ConsensusSelf self = make_self({2.0, 0.0}, {9.0, 9.0}, {1.0, 1.0}, {0.5, 0.25}, {7.0, 7.0});
  const std::vector<NeighbourTerm> n = {{1.0, {0.0, 0.0}, std::nullopt}, {0.5, {3.0, 1.0}, std::nullopt}};
  const Vec2 u = consensus_input(params, self, n);
  // u = vd - kp e_i + 1 (0 - e_i) + 0.5 (e_j - e_i) = (0.5 - 2 - 1 + 1, 0.25 + 2 + 1 + 1)
  EXPECT_DOUBLE_EQ(u.x(), -1.5);
  EXPECT_DOUBLE_EQ(u.y(), 4.25);
}

TEST(Consensus, DoubleIntegratorLawByHandWithAndWithoutFeedForward) {
  ConsensusParams params;
  params.order = ConsensusOrder::kDouble;
  params.kp = 1.0;
  params.kv = 3.0;
  params.acceleration_feedforward = false;
  const ConsensusSelf self = make_self({1.0, 2.0}, {0.5, 0.0}, {0.0, 2.0}, {0.0, 1.0}, {0.2, -0.4});
  const std::vector<NeighbourTerm> n = {{2.0, {1.0, 1.0}, std::nullopt}};
  // e_i = (1, 0); coupling = 2 ((1,1) - (1,0)) = (0, 2); damping -3 ((0.5,0) - (0,1)) = (-1.5, 3)
  Vec2 u = consensus_input(params, self, n);
  EXPECT_DOUBLE_EQ(u.x(), -1.0 + 0.0 - 1.5);
  EXPECT_DOUBLE_EQ(u.y(), 0.0 + 2.0 + 3.0);
  params.acceleration_feedforward = true;
  u = consensus_input(params, self, n);
  EXPECT_DOUBLE_EQ(u.x(), -2.5 + 0.2);
  EXPECT_DOUBLE_EQ(u.y(), 5.0 - 0.4);
}

TEST(Consensus, OwnErrorOverrideOnlyEntersTheNeighbourSum) {
  ConsensusParams params;
  params.kp = 1.0;
  const ConsensusSelf self = make_self({1.0, 0.0}, Vec2::Zero(), {0.0, 0.0}, {0.0, 0.0}, Vec2::Zero());
  const Vec2 delayed(0.5, 0.0);
  const std::vector<NeighbourTerm> n = {{1.0, {0.0, 0.0}, delayed}};
  const Vec2 u = consensus_input(params, self, n);
  // -kp e_i uses the current error (1, 0); the sum uses the override: 1 (0 - 0.5)
  EXPECT_DOUBLE_EQ(u.x(), -1.0 - 0.5);
}

// Stacked over agents, eq. (26) is e' = -((kp I + L) (x) I2) e. Integrate it with the per-agent
// law and compare against the matrix exponential of the theory.
TEST(Consensus, SingleIntegratorErrorsFollowTheStackedLinearSystem) {
  const Eigen::MatrixXd a = make_adjacency(Topology::kPath, 4, false);
  const double kp = 0.5;
  Eigen::MatrixXd m = laplacian(a);
  m.diagonal().array() += kp;
  Eigen::VectorXd e0(4);
  e0 << 1.0, -2.0, 0.5, 3.0;  // x components; y stays zero

  ConsensusParams params;
  params.kp = kp;
  std::vector<Vec2> e(4);
  for (int i = 0; i < 4; ++i) e[i] = Vec2(e0(i), 0.0);
  const double dt = 1e-4;
  const int steps = 10000;  // t = 1 s, explicit Euler (first order: error ~ dt)
  for (int k = 0; k < steps; ++k) {
    std::vector<Vec2> next(4);
    for (int i = 0; i < 4; ++i) {
      std::vector<NeighbourTerm> n;
      for (int j : in_neighbours(a, i)) n.push_back({a(i, j), e[j], std::nullopt});
      // Desired state at rest at the origin: p = e, so u = e'.
      const ConsensusSelf self = make_self(e[i], Vec2::Zero(), {0.0, 0.0}, {0.0, 0.0}, Vec2::Zero());
      next[i] = e[i] + dt * consensus_input(params, self, n);
    }
    e = next;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(m);
  const Eigen::VectorXd exact = es.eigenvectors() *
                                (-es.eigenvalues().array()).exp().matrix().asDiagonal() *
                                es.eigenvectors().transpose() * e0;
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(e[i].x(), exact(i), 5e-4) << "agent " << i;
}

TEST(Consensus, ParseOrder) {
  EXPECT_EQ(parse_consensus_order("single"), ConsensusOrder::kSingle);
  EXPECT_EQ(parse_consensus_order("double"), ConsensusOrder::kDouble);
  EXPECT_THROW(parse_consensus_order("triple"), std::invalid_argument);
}

// --- the agent's virtual reference (seed 000 eq. 30, 40) for reference trackers -------------

/// A reference tracker that records what it was given and returns the reference acceleration.
class RecordingTracker final : public Tracker {
 public:
  explicit RecordingTracker(std::vector<TrackingReference>* seen) : seen_(seen) {}
  const char* type_name() const override { return "recording"; }
  bool follows_reference() const override { return true; }
  PlantInput compute(const TrackerInput& in, ControllerState&) const override {
    seen_->push_back(in.reference);
    return make_plant_input(in.reference.a);
  }

 private:
  std::vector<TrackingReference>* seen_;
};

LeaderState moving_leader(double t) {
  LeaderState l;
  l.t_s = t;
  l.p = Vec2(1.0 + 0.5 * t, -2.0);
  l.v = Vec2(0.5, 0.0);
  return l;
}

TEST(AgentReference, StartsAtTheRobotAndIntegratesExactlyOverEachStep) {
  std::vector<TrackingReference> seen;
  ConsensusParams params;
  params.order = ConsensusOrder::kDouble;
  AgentController agent(params, Vec2(0.0, 1.0), false, std::make_unique<RecordingTracker>(&seen));
  PlantOutput out;
  out.position = Vec2(3.0, 4.0);
  out.velocity = Vec2(0.2, -0.1);
  const PlantState x = PlantState::Zero(2);

  AgentShared s = agent.share(moving_leader(0.0), out);
  EXPECT_EQ(s.p, Vec2(3.0, 4.0));  // the robot's point, not the plant output of later steps
  EXPECT_EQ(s.v, Vec2(0.2, -0.1));
  EXPECT_EQ(s.desired.p, Vec2(1.0, -1.0));
  const double dt = 0.1;
  const Vec2 u(1.0, -2.0);
  const PlantInput in = agent.plant_input(0.0, dt, x, out, u);
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_EQ(seen[0].p, Vec2(3.0, 4.0));
  EXPECT_EQ(seen[0].a, u);
  EXPECT_EQ(in(0), 1.0);

  // The next share is the reference after one exact ZOH step, whatever the robot did.
  out.position = Vec2(-7.0, 7.0);
  s = agent.share(moving_leader(dt), out);
  EXPECT_NEAR(s.p.x(), 3.0 + 0.2 * dt + 0.5 * 1.0 * dt * dt, 1e-15);
  EXPECT_NEAR(s.p.y(), 4.0 - 0.1 * dt - 0.5 * 2.0 * dt * dt, 1e-15);
  EXPECT_NEAR(s.v.x(), 0.2 + 1.0 * dt, 1e-15);
  EXPECT_NEAR(s.v.y(), -0.1 - 2.0 * dt, 1e-15);
}

TEST(AgentReference, CanStartAtTheDesiredState) {
  std::vector<TrackingReference> seen;
  ConsensusParams params;
  params.order = ConsensusOrder::kDouble;
  params.reference_start = ReferenceStart::kDesired;
  AgentController agent(params, Vec2(0.0, 1.0), false, std::make_unique<RecordingTracker>(&seen));
  PlantOutput out;
  out.position = Vec2(3.0, 4.0);
  const AgentShared s = agent.share(moving_leader(2.0), out);
  EXPECT_EQ(s.p, Vec2(2.0, -1.0));
  EXPECT_EQ(s.v, Vec2(0.5, 0.0));
  EXPECT_EQ(s.formation_error(), Vec2::Zero());
}

TEST(AgentReference, NeedsDoubleIntegratorConsensus) {
  std::vector<TrackingReference> seen;
  ConsensusParams params;
  params.order = ConsensusOrder::kSingle;
  EXPECT_THROW(AgentController(params, Vec2::Zero(), false, std::make_unique<RecordingTracker>(&seen)),
               std::invalid_argument);
}

TEST(AgentReference, ParseReferenceStart) {
  EXPECT_EQ(parse_reference_start("robot"), ReferenceStart::kRobot);
  EXPECT_EQ(parse_reference_start("desired"), ReferenceStart::kDesired);
  EXPECT_STREQ(reference_start_name(ReferenceStart::kDesired), "desired");
  EXPECT_THROW(parse_reference_start("leader"), std::invalid_argument);
}

}  // namespace
}  // namespace formation
