#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/network/link_model.hpp"
#include "core/sim/runtime.hpp"

namespace formation {
namespace {

constexpr std::uint64_t kSeed = 20240607;
constexpr double kDt = 0.01;

LinkConfig bernoulli(double p) {
  LinkConfig c;
  c.loss.kind = LossModel::Kind::kBernoulli;
  c.loss.p = p;
  return c;
}

LinkConfig gilbert_elliott(double p_fail, double p_recover, double loss_good, double loss_bad) {
  LinkConfig c;
  c.loss.kind = LossModel::Kind::kGilbertElliott;
  c.loss.p_fail = p_fail;
  c.loss.p_recover = p_recover;
  c.loss.loss_good = loss_good;
  c.loss.loss_bad = loss_bad;
  return c;
}

LinkConfig delayed(DelayModel::Kind kind, double delay_s, double jitter_s, bool reorder = true) {
  LinkConfig c;
  c.delay.kind = kind;
  c.delay.delay_s = delay_s;
  c.delay.jitter_s = jitter_s;
  c.reorder = reorder;
  return c;
}

std::vector<LinkDecision> run(LinkModel link, std::uint64_t n) {
  std::vector<LinkDecision> out;
  out.reserve(n);
  for (std::uint64_t k = 0; k < n; ++k) out.push_back(link.decide(k, k * kDt));
  return out;
}

std::vector<bool> loss_pattern(const std::vector<LinkDecision>& decisions) {
  std::vector<bool> lost;
  for (const LinkDecision& d : decisions) lost.push_back(!d.delivered);
  return lost;
}

struct Moments {
  double mean = 0.0;
  double stddev = 0.0;
  double min = std::numeric_limits<double>::infinity();
  double max = -std::numeric_limits<double>::infinity();
};

Moments delay_moments(const std::vector<LinkDecision>& decisions) {
  Moments m;
  double sum = 0.0;
  double sum_sq = 0.0;
  for (const LinkDecision& d : decisions) {
    sum += d.delay_s;
    sum_sq += d.delay_s * d.delay_s;
    m.min = std::min(m.min, d.delay_s);
    m.max = std::max(m.max, d.delay_s);
  }
  const double n = static_cast<double>(decisions.size());
  m.mean = sum / n;
  m.stddev = std::sqrt(std::max(0.0, sum_sq / n - m.mean * m.mean));
  return m;
}

// Mean length of the runs of `value` in the sequence (a run cut by the end still counts).
double mean_run_length(const std::vector<bool>& seq, bool value) {
  std::uint64_t runs = 0;
  std::uint64_t total = 0;
  for (std::size_t i = 0; i < seq.size(); ++i) {
    if (seq[i] != value) continue;
    ++total;
    if (i == 0 || seq[i - 1] != value) ++runs;
  }
  return static_cast<double>(total) / static_cast<double>(runs);
}

// --- link ids ---------------------------------------------------------------------------------

TEST(LinkId, DistinctForDistinctEndpointsAndKinds) {
  std::set<std::uint64_t> ids;
  int count = 0;
  for (const LinkKind kind : {LinkKind::kNeighbour, LinkKind::kLeader, LinkKind::kPlantToAgent,
                              LinkKind::kAgentToPlant}) {
    for (int from = -1; from < 20; ++from) {
      for (int to = -1; to < 20; ++to) {
        ids.insert(link_id(kind, from, to));
        ++count;
      }
    }
  }
  EXPECT_EQ(ids.size(), static_cast<std::size_t>(count));
  EXPECT_NE(link_id(LinkKind::kNeighbour, 0, 1), link_id(LinkKind::kNeighbour, 1, 0));
  EXPECT_EQ(link_id(LinkKind::kLeader, -1, 3), link_id(LinkKind::kLeader, -1, 3));
}

TEST(LinkId, RejectsOutOfRangeNodes) {
  EXPECT_THROW(link_id(LinkKind::kNeighbour, -2, 0), std::invalid_argument);
  EXPECT_THROW(link_id(LinkKind::kNeighbour, 0, 1 << 24), std::invalid_argument);
  EXPECT_NO_THROW(link_id(LinkKind::kNeighbour, (1 << 24) - 2, -1));
}

// --- determinism ------------------------------------------------------------------------------

TEST(LinkModel, SameKeyGivesIdenticalDecisions) {
  LinkConfig c = gilbert_elliott(0.05, 0.3, 0.02, 0.7);
  c.delay = {DelayModel::Kind::kNormal, 0.05, 0.02};
  const std::uint64_t link = link_id(LinkKind::kNeighbour, 2, 5);
  const auto a = run(LinkModel(c, kSeed, link), 10000);
  const auto b = run(LinkModel(c, kSeed, link), 10000);
  for (std::size_t k = 0; k < a.size(); ++k) {
    ASSERT_EQ(a[k].delivered, b[k].delivered) << k;
    ASSERT_EQ(a[k].delay_s, b[k].delay_s) << k;
    ASSERT_EQ(a[k].delivery_time_s, b[k].delivery_time_s) << k;
    ASSERT_EQ(a[k].lost_to_loss, b[k].lost_to_loss) << k;
  }
}

TEST(LinkModel, OtherLinkOrSeedGivesOtherLossPattern) {
  const LinkConfig c = bernoulli(0.3);
  const std::uint64_t link = link_id(LinkKind::kNeighbour, 2, 5);
  const auto base = loss_pattern(run(LinkModel(c, kSeed, link), 10000));
  const auto other_link =
      loss_pattern(run(LinkModel(c, kSeed, link_id(LinkKind::kNeighbour, 5, 2)), 10000));
  const auto other_seed = loss_pattern(run(LinkModel(c, kSeed + 1, link), 10000));
  // Independent patterns agree on 0.7^2 + 0.3^2 = 58 % of the messages, not 100 %.
  auto agreement = [&](const std::vector<bool>& other) {
    std::size_t same = 0;
    for (std::size_t k = 0; k < base.size(); ++k) same += base[k] == other[k];
    return static_cast<double>(same) / static_cast<double>(base.size());
  };
  EXPECT_NEAR(agreement(other_link), 0.58, 0.03);
  EXPECT_NEAR(agreement(other_seed), 0.58, 0.03);
}

TEST(LinkModel, OutageDoesNotChangeOtherDraws) {
  LinkConfig plain = gilbert_elliott(0.05, 0.2, 0.05, 0.8);
  plain.delay = {DelayModel::Kind::kUniform, 0.02, 0.05};
  LinkConfig with_outage = plain;
  with_outage.outages = {{10.0, 20.0}, {50.0, 50.5}};
  const std::uint64_t link = link_id(LinkKind::kLeader, -1, 0);
  const auto a = run(LinkModel(plain, kSeed, link), 10000);
  const auto b = run(LinkModel(with_outage, kSeed, link), 10000);
  int in_outage = 0;
  for (std::uint64_t k = 0; k < a.size(); ++k) {
    if (b[k].lost_to_outage) {
      ++in_outage;
      continue;
    }
    ASSERT_EQ(a[k].delivered, b[k].delivered) << k;
    ASSERT_EQ(a[k].delay_s, b[k].delay_s) << k;
  }
  EXPECT_EQ(in_outage, 1000 + 50);
}

// --- loss -------------------------------------------------------------------------------------

TEST(LinkModel, BernoulliLossRateWithinFourSigma) {
  const double p = 0.3;
  const std::uint64_t n = 200000;
  const auto decisions = run(LinkModel(bernoulli(p), kSeed, 7), n);
  const double lost = static_cast<double>(std::count_if(
      decisions.begin(), decisions.end(), [](const auto& d) { return d.lost_to_loss; }));
  const double sigma = std::sqrt(p * (1.0 - p) / static_cast<double>(n));
  EXPECT_NEAR(lost / static_cast<double>(n), p, 4.0 * sigma);
}

TEST(LinkModel, BernoulliExtremes) {
  for (const auto& d : run(LinkModel(bernoulli(0.0), kSeed, 7), 1000)) EXPECT_TRUE(d.delivered);
  for (const auto& d : run(LinkModel(bernoulli(1.0), kSeed, 7), 1000)) EXPECT_FALSE(d.delivered);
}

TEST(LinkModel, GilbertElliottStationaryLoss) {
  const double p_fail = 0.05;
  const double p_recover = 0.2;
  const double loss_good = 0.01;
  const double loss_bad = 0.8;
  const double pi_bad = p_fail / (p_fail + p_recover);
  const double expected = pi_bad * loss_bad + (1.0 - pi_bad) * loss_good;  // 0.168
  const std::uint64_t n = 500000;
  const auto lost = loss_pattern(
      run(LinkModel(gilbert_elliott(p_fail, p_recover, loss_good, loss_bad), kSeed, 11), n));
  const double rate =
      static_cast<double>(std::count(lost.begin(), lost.end(), true)) / static_cast<double>(n);
  // The chain's correlation (lambda = 0.75) widens the sigma to about 1.2e-3.
  EXPECT_NEAR(rate, expected, 0.006);
}

TEST(LinkModel, GilbertElliottBurstLengths) {
  // loss_bad = 1, loss_good = 0: the loss pattern is the state sequence, whose bad runs are
  // geometric with mean 1 / p_recover and good runs with mean 1 / p_fail.
  const double p_fail = 0.05;
  const double p_recover = 0.2;
  const auto lost =
      loss_pattern(run(LinkModel(gilbert_elliott(p_fail, p_recover, 0.0, 1.0), kSeed, 13), 500000));
  // About 20000 runs of each: the sigma of the means is 0.7 % of 1 / p.
  EXPECT_NEAR(mean_run_length(lost, true), 1.0 / p_recover, 0.03 / p_recover);
  EXPECT_NEAR(mean_run_length(lost, false), 1.0 / p_fail, 0.03 / p_fail);
}

TEST(LinkModel, GilbertElliottStartsGood) {
  // p_fail = 0: the chain never leaves the good state, whose loss is 0.
  for (const auto& d : run(LinkModel(gilbert_elliott(0.0, 0.5, 0.0, 1.0), kSeed, 3), 1000)) {
    EXPECT_TRUE(d.delivered);
  }
  // p_fail = 1, p_recover = 0: bad from the first message on.
  for (const auto& d : run(LinkModel(gilbert_elliott(1.0, 0.0, 0.0, 1.0), kSeed, 3), 1000)) {
    EXPECT_TRUE(d.lost_to_loss);
  }
}

// --- delay ------------------------------------------------------------------------------------

TEST(LinkModel, NoDelayAndConstantDelayAreExact) {
  for (const auto& d : run(LinkModel(LinkConfig{}, kSeed, 1), 100)) EXPECT_EQ(d.delay_s, 0.0);
  const auto decisions =
      run(LinkModel(delayed(DelayModel::Kind::kConstant, 0.05, 0.0, false), kSeed, 1), 1000);
  for (std::size_t k = 0; k < decisions.size(); ++k) {
    EXPECT_EQ(decisions[k].delay_s, 0.05);
    EXPECT_EQ(decisions[k].delivery_time_s, k * kDt + 0.05);
  }
}

TEST(LinkModel, UniformDelayRangeAndMean) {
  const double d = 0.1;
  const double j = 0.05;
  const std::uint64_t n = 100000;
  const Moments m =
      delay_moments(run(LinkModel(delayed(DelayModel::Kind::kUniform, d, j), kSeed, 5), n));
  EXPECT_GE(m.min, d);
  EXPECT_LE(m.max, d + j);
  EXPECT_NEAR(m.mean, d + j / 2.0, 4.0 * j / std::sqrt(12.0 * n));
  EXPECT_NEAR(m.stddev, j / std::sqrt(12.0), 0.02 * j / std::sqrt(12.0));
}

TEST(LinkModel, NormalDelayMeanAndStd) {
  const double d = 1.0;
  const double j = 0.02;
  const std::uint64_t n = 100000;
  const Moments m =
      delay_moments(run(LinkModel(delayed(DelayModel::Kind::kNormal, d, j), kSeed, 5), n));
  EXPECT_NEAR(m.mean, d, 4.0 * j / std::sqrt(static_cast<double>(n)));
  // The sigma of a sample std is std / sqrt(2 n) = 0.22 %.
  EXPECT_NEAR(m.stddev, j, 0.01 * j);
}

TEST(LinkModel, NormalDelayTruncatedAtZero) {
  const auto decisions =
      run(LinkModel(delayed(DelayModel::Kind::kNormal, 0.01, 0.05), kSeed, 5), 100000);
  const double zeros = static_cast<double>(std::count_if(
      decisions.begin(), decisions.end(), [](const auto& x) { return x.delay_s == 0.0; }));
  EXPECT_GE(delay_moments(decisions).min, 0.0);
  // P(0.01 + 0.05 n < 0) = Phi(-0.2) = 0.4207.
  EXPECT_NEAR(zeros / 100000.0, 0.4207, 0.01);
}

TEST(LinkModel, ExponentialDelayMeanAndShift) {
  const double d = 0.05;
  const double j = 0.1;
  const std::uint64_t n = 100000;
  const Moments m =
      delay_moments(run(LinkModel(delayed(DelayModel::Kind::kExponential, d, j), kSeed, 5), n));
  EXPECT_GE(m.min, d);
  EXPECT_NEAR(m.mean, d + j, 4.0 * j / std::sqrt(static_cast<double>(n)));
  EXPECT_NEAR(m.stddev, j, 0.03 * j);
}

// --- reordering -------------------------------------------------------------------------------

TEST(LinkModel, NoReorderKeepsDeliveriesInOrder) {
  const auto decisions =
      run(LinkModel(delayed(DelayModel::Kind::kUniform, 0.0, 0.5, false), kSeed, 9), 10000);
  const auto raw =
      run(LinkModel(delayed(DelayModel::Kind::kUniform, 0.0, 0.5, true), kSeed, 9), 10000);
  int clamped = 0;
  for (std::size_t k = 1; k < decisions.size(); ++k) {
    ASSERT_GE(decisions[k].delivery_time_s, decisions[k - 1].delivery_time_s) << k;
    ASSERT_NEAR(decisions[k].delay_s, decisions[k].delivery_time_s - k * kDt, 1e-12) << k;
    // The clamp only ever holds a message back.
    ASSERT_GE(decisions[k].delivery_time_s, raw[k].delivery_time_s) << k;
    clamped += decisions[k].delivery_time_s > raw[k].delivery_time_s;
  }
  EXPECT_GT(clamped, 1000);
}

TEST(LinkModel, ReorderAllowedLetsMessagesOvertake) {
  const auto decisions =
      run(LinkModel(delayed(DelayModel::Kind::kUniform, 0.0, 0.5, true), kSeed, 9), 10000);
  int decreasing = 0;
  for (std::size_t k = 1; k < decisions.size(); ++k) {
    decreasing += decisions[k].delivery_time_s < decisions[k - 1].delivery_time_s;
  }
  EXPECT_GT(decreasing, 1000);
}

// --- outage -----------------------------------------------------------------------------------

TEST(LinkModel, OutageWindowIsHalfOpen) {
  LinkConfig c;
  c.outages = {{1.0, 2.0}, {3.0, 3.0}};  // the second is empty
  LinkModel link(c, kSeed, 1);
  std::uint64_t seq = 0;
  auto lost = [&](double t) {
    const LinkDecision d = link.decide(seq++, t);
    EXPECT_EQ(d.lost_to_outage, !d.delivered);
    EXPECT_FALSE(d.lost_to_loss);
    return !d.delivered;
  };
  EXPECT_FALSE(lost(0.999));
  EXPECT_TRUE(lost(1.0));
  EXPECT_TRUE(lost(1.5));
  EXPECT_TRUE(lost(std::nextafter(2.0, 0.0)));
  EXPECT_FALSE(lost(2.0));
  EXPECT_FALSE(lost(3.0));
}

TEST(LinkModel, OutageTakesPrecedenceOverLoss) {
  LinkConfig c = bernoulli(1.0);
  c.outages = {{0.0, 1.0}};
  LinkModel link(c, kSeed, 1);
  const LinkDecision in = link.decide(0, 0.5);
  EXPECT_TRUE(in.lost_to_outage);
  EXPECT_FALSE(in.lost_to_loss);
  const LinkDecision out = link.decide(1, 1.5);
  EXPECT_FALSE(out.lost_to_outage);
  EXPECT_TRUE(out.lost_to_loss);
}

// --- delay_steps ------------------------------------------------------------------------------

TEST(DelaySteps, RoundsHalfUp) {
  EXPECT_EQ(delay_steps(0.3927, 0.01), 39);
  EXPECT_EQ(delay_steps(0.005, 0.01), 1);
  EXPECT_EQ(delay_steps(0.0149, 0.01), 1);
  EXPECT_EQ(delay_steps(0.015, 0.01), 2);
  EXPECT_EQ(delay_steps(0.03, 0.01), 3);
  EXPECT_EQ(delay_steps(0.0, 0.01), 0);
}

TEST(DelaySteps, NeverNegative) {
  EXPECT_EQ(delay_steps(-0.5, 0.01), 0);
  EXPECT_EQ(delay_steps(std::nan(""), 0.01), 0);
  EXPECT_EQ(delay_steps(0.1, 0.0), 0);
  EXPECT_EQ(delay_steps(std::numeric_limits<double>::infinity(), 0.01),
            std::numeric_limits<long>::max());
}

// --- validation -------------------------------------------------------------------------------

void expect_rejected(const LinkConfig& c, const std::string& field) {
  try {
    LinkModel link(c, kSeed, 1);
    ADD_FAILURE() << "accepted an invalid " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

TEST(LinkModel, ValidationNamesFieldAndValue) {
  try {
    LinkModel link(bernoulli(1.5), kSeed, 1);
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("loss.p = 1.5"), std::string::npos) << e.what();
  }
  expect_rejected(bernoulli(-0.1), "loss.p");
  expect_rejected(bernoulli(std::nan("")), "loss.p");
  expect_rejected(gilbert_elliott(1.1, 0.5, 0.0, 1.0), "loss.p_fail");
  expect_rejected(gilbert_elliott(0.1, -0.5, 0.0, 1.0), "loss.p_recover");
  expect_rejected(gilbert_elliott(0.1, 0.5, 2.0, 1.0), "loss.loss_good");
  expect_rejected(gilbert_elliott(0.1, 0.5, 0.0, 1.01), "loss.loss_bad");
  expect_rejected(delayed(DelayModel::Kind::kConstant, -0.01, 0.0), "delay.delay_s");
  expect_rejected(delayed(DelayModel::Kind::kUniform, 0.01, -1.0), "delay.jitter_s");
  expect_rejected(delayed(DelayModel::Kind::kUniform, std::numeric_limits<double>::infinity(), 0.0),
                  "delay.delay_s");
  LinkConfig backwards;
  backwards.outages = {{0.0, 1.0}, {5.0, 4.0}};
  expect_rejected(backwards, "outages[1].end_s");
  LinkConfig forever;
  forever.outages = {{5.0, std::numeric_limits<double>::infinity()}};
  EXPECT_NO_THROW(LinkModel(forever, kSeed, 1));
}

TEST(LinkModel, ReconfigureValidatesAndKeepsLinkOnError) {
  LinkModel link(bernoulli(0.2), kSeed, 1);
  EXPECT_THROW(link.reconfigure(bernoulli(2.0)), std::invalid_argument);
  EXPECT_EQ(link.config().loss.p, 0.2);
  link.reconfigure(bernoulli(1.0));
  EXPECT_FALSE(link.decide(0, 0.0).delivered);
}

// --- StepLink: the lockstep receive side used by sim and the processes -------------------------

TEST(StepLink, ConstantDelayDeliversStepKMinusThreeAndTheInitialMessageBefore) {
  LinkConfig c;
  c.delay.kind = DelayModel::Kind::kConstant;
  c.delay.delay_s = 0.03;
  StepLink<int> link(LinkModel(c, kSeed, 1), 0.01);
  for (long k = 0; k < 10; ++k) {
    link.offer(k, 100 + static_cast<int>(k));
    bool fresh = false;
    const int* m = link.newest_at(k, &fresh);
    ASSERT_NE(m, nullptr);
    EXPECT_EQ(*m, k < 3 ? 100 : 100 + static_cast<int>(k) - 3) << "step " << k;  // step 0 before any delivery
    EXPECT_EQ(fresh, k >= 3) << "step " << k;
    EXPECT_EQ(link.last_age_steps(), k < 3 ? k : 3);
  }
  EXPECT_EQ(link.counters().sent, 10u);
  EXPECT_EQ(link.counters().delivered, 7u);  // steps 0..6 delivered by step 9
  EXPECT_EQ(link.counters().delayed, 7u);
  EXPECT_EQ(link.age_percentile_steps(99), 3);
}

TEST(StepLink, LostMessagesHoldTheLastAndTheCommandLinkStartsEmpty) {
  StepLink<int> lossy(LinkModel(bernoulli(1.0), kSeed, 2), 0.01);
  lossy.offer(0, 7);
  EXPECT_EQ(*lossy.newest_at(0), 7);  // the pre-history (step 0) even though it was lost
  lossy.offer(1, 8);
  EXPECT_EQ(*lossy.newest_at(1), 7);
  EXPECT_EQ(lossy.counters().dropped, 2u);
  StepLink<int> command(LinkModel(bernoulli(1.0), kSeed, 3), 0.01, false);
  command.offer(0, 7);
  EXPECT_EQ(command.newest_at(0), nullptr);
}

// A perfect link delivers at the send step (fast path); after a delayed period it keeps the
// delayed messages' order: while they are pending, new ones take the general path.
TEST(StepLink, PerfectLinkDeliversNowAndKeepsOrderAfterADelay) {
  StepLink<int> link(LinkModel(), 0.01);
  bool fresh = false;
  for (long k = 0; k < 3; ++k) {
    link.offer(k, static_cast<int>(k));
    EXPECT_EQ(*link.newest_at(k, &fresh), k);
    EXPECT_TRUE(fresh);
  }
  EXPECT_EQ(*link.newest_at(3, &fresh), 2);  // nothing offered at step 3: held, not fresh
  EXPECT_FALSE(fresh);

  LinkConfig delayed;
  delayed.delay.kind = DelayModel::Kind::kConstant;
  delayed.delay.delay_s = 0.03;
  link.model().reconfigure(delayed);
  for (long k = 3; k < 6; ++k) {
    link.offer(k, static_cast<int>(k));
    EXPECT_EQ(*link.newest_at(k), 2) << "step " << k;  // 3, 4, 5 due at 6, 7, 8
  }
  link.model().reconfigure(LinkConfig{});
  // Each new message arrives at once and is newer than the delayed 3, 4, 5 still due at 6-8
  // (the general path while they are pending, the fast path from step 9).
  const int expected[] = {6, 7, 8, 9, 10};
  for (long k = 6; k < 11; ++k) {
    link.offer(k, static_cast<int>(k));
    EXPECT_EQ(*link.newest_at(k), expected[k - 6]) << "step " << k;
  }
  EXPECT_EQ(link.counters().sent, 11u);
  EXPECT_EQ(link.counters().delivered, 11u);
  EXPECT_EQ(link.counters().delayed, 3u);
}

}  // namespace
}  // namespace formation
