// What a link of the lockstep runtime owns (issue 9 item 10): a perfect link no heap at all, a
// faulty one its messages in flight and age bins capped at 4096; the ages it reports are those
// of the fixed 4096-bin histogram it replaced; the memory estimate that refuses scenarios.
//
// This binary replaces the global operator new / delete to count the heap bytes in use, so
// that memory_bytes() is checked against what was really allocated.

#include <gtest/gtest.h>
#include <malloc.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <memory>
#include <new>
#include <string>
#include <vector>

#include "core/network/link_model.hpp"
#include "core/sim/runtime.hpp"
#include "core/sim/simulator.hpp"

namespace {
std::int64_t g_heap_bytes = 0;  // usable bytes of every live operator-new block (one thread)
}  // namespace

// The blocks come from malloc and go back to free, which GCC cannot see through the
// replaced operators once they are inlined.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t n) {
  void* p = std::malloc(n == 0 ? 1 : n);
  if (p == nullptr) throw std::bad_alloc();
  g_heap_bytes += static_cast<std::int64_t>(malloc_usable_size(p));
  return p;
}
void operator delete(void* p) noexcept {
  if (p == nullptr) return;
  g_heap_bytes -= static_cast<std::int64_t>(malloc_usable_size(p));
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept { operator delete(p); }
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete[](void* p) noexcept { operator delete(p); }
void operator delete[](void* p, std::size_t) noexcept { operator delete(p); }
#pragma GCC diagnostic pop

namespace formation {
namespace {

constexpr std::uint64_t kSeed = 20240607;
constexpr double kDt = 0.01;

/// The age histogram as it was: a fixed 4096-bin array. The oracle for AgeHistogram.
struct FixedAgeHistogram {
  std::vector<std::uint64_t> bins = std::vector<std::uint64_t>(4096, 0);
  long long sum = 0;
  long long count = 0;
  void record(long age) {
    bins[static_cast<std::size_t>(std::clamp<long>(age, 0, 4095))] += 1;
    sum += age;
    ++count;
  }
  long percentile(double p) const {
    std::uint64_t total = 0;
    for (auto c : bins) total += c;
    if (total == 0) return 0;
    const auto rank = static_cast<std::uint64_t>(std::ceil(p / 100.0 * static_cast<double>(total)));
    std::uint64_t seen = 0;
    for (std::size_t a = 0; a < bins.size(); ++a) {
      seen += bins[a];
      if (seen >= std::max<std::uint64_t>(rank, 1)) return static_cast<long>(a);
    }
    return static_cast<long>(bins.size() - 1);
  }
  double mean() const { return count ? static_cast<double>(sum) / count : 0.0; }
};

constexpr double kPercentiles[] = {0.0, 1.0, 25.0, 50.0, 90.0, 99.0, 99.9, 100.0};

TEST(LinkMemory, AgeHistogramMatchesTheFixed4096BinHistogram) {
  const std::vector<std::vector<long>> cases = {
      {},                                    // nothing recorded
      std::vector<long>(3000, 0),            // a perfect link
      {0, 0, 0, 5, 0, 1, 0, 0, 2, 2, 9},     // a lossy one
      {0, 1, 2, 3, 3, 3, 3, 3, 3},           // a constant delay: the initial ages, then the delay
      {0, 4095, 4096, 10000, 0, 7, 123456},  // ages past the cap land in the last bin
  };
  for (std::size_t c = 0; c < cases.size(); ++c) {
    AgeHistogram h;
    FixedAgeHistogram fixed;
    for (long age : cases[c]) {
      h.record(age);
      fixed.record(age);
    }
    for (double p : kPercentiles)
      EXPECT_EQ(h.percentile(p), fixed.percentile(p)) << "case " << c << ", p" << p;
    EXPECT_EQ(h.mean(), fixed.mean()) << "case " << c;  // bit for bit
    EXPECT_LE(h.heap_bytes(), AgeHistogram::kBins * sizeof(std::uint64_t));
  }
  AgeHistogram zeros;
  for (int k = 0; k < 3000; ++k) zeros.record(0);
  EXPECT_EQ(zeros.heap_bytes(), 0u);
}

/// Runs a StepLink<AgentShared> for `steps` steps and returns its memory_bytes(), after
/// checking that the heap it holds is what it reports (up to the allocator's rounding of its
/// at most four blocks) and that its ages match the fixed-histogram oracle.
std::size_t run_link(const LinkConfig& config, long steps) {
  FixedAgeHistogram fixed;
  AgentShared share;
  const std::int64_t before = g_heap_bytes;
  auto link = std::make_unique<StepLink<AgentShared>>(LinkModel(config, kSeed, 9), kDt);
  for (long k = 0; k < steps; ++k) {
    share.p = Vec2(static_cast<double>(k), 0.0);
    link->offer(k, share);
    EXPECT_NE(link->newest_at(k), nullptr);
    fixed.record(link->last_age_steps());
  }
  const auto heap = static_cast<std::size_t>(g_heap_bytes - before);
  const std::size_t owned = link->memory_bytes();
  EXPECT_GE(heap, owned);
  EXPECT_LE(heap, owned + 4 * 24) << "the link holds more than memory_bytes() reports";
  for (double p : kPercentiles)
    EXPECT_EQ(link->age_percentile_steps(p), fixed.percentile(p)) << "p" << p;
  EXPECT_EQ(link->age_mean_steps(), fixed.mean());
  return owned;
}

TEST(LinkMemory, PerfectLinkOwnsNoHeapAfter3000Steps) {
  const std::size_t owned = run_link(LinkConfig{}, 3000);
  EXPECT_EQ(owned, sizeof(StepLink<AgentShared>));  // no age bins, nothing pending
  EXPECT_LE(owned, 1024u);
}

TEST(LinkMemory, LossyDelayedLinkStaysBounded) {
  // 50-90 ms of uniform delay at dt = 10 ms and 20 % loss: at most 10 messages in flight and
  // ages of a few tens of steps.
  LinkConfig lossy;
  lossy.delay = {DelayModel::Kind::kUniform, 0.05, 0.04};
  lossy.loss.kind = LossModel::Kind::kBernoulli;
  lossy.loss.p = 0.2;
  EXPECT_LE(run_link(lossy, 3000), 4096u);

  // Down for good after 0.5 s: the age grows past the 4096-step cap, the bins stop there.
  LinkConfig down;
  down.outages.push_back({0.5, std::numeric_limits<double>::infinity()});
  EXPECT_LE(run_link(down, 6000),
            sizeof(StepLink<AgentShared>) + AgeHistogram::kBins * sizeof(std::uint64_t) +
                StepLink<AgentShared>::in_flight_bytes() + sizeof(TimeWindow));

  // A constant 1 s delay holds 100 messages in flight (a vector doubled to 128).
  LinkConfig slow;
  slow.delay = {DelayModel::Kind::kConstant, 1.0, 0.0};
  EXPECT_LE(run_link(slow, 3000), sizeof(StepLink<AgentShared>) +
                                      128 * StepLink<AgentShared>::in_flight_bytes() +
                                      128 * sizeof(std::uint64_t));
}

TEST(LinkMemory, EstimateOfAPerfectCompleteGraphOf1000RobotsFitsInAGibibyte) {
  SimSize size;
  size.robots = 1000;
  size.neighbour_links = 1000 * 999;
  size.steps = 5;
  const double perfect = estimate_memory_bytes(size);
  EXPECT_GT(perfect, static_cast<double>(size.neighbour_links) * sizeof(StepLink<AgentShared>));
  EXPECT_LT(perfect, 1024.0 * 1024 * 1024);
  // Faulty links cost their messages in flight and their age bins. A 5-step run bounds both
  // at 6, in vectors doubled to 8.
  size.faulty_links = size.neighbour_links;
  size.in_flight_steps = 100;
  size.max_age_steps = 100;
  const double short_run = estimate_memory_bytes(size);
  EXPECT_DOUBLE_EQ(short_run - perfect, static_cast<double>(size.faulty_links) *
                                            (8 * StepLink<AgentShared>::in_flight_bytes() + 8 * 8));
  // Over 3000 steps: 128 in flight and 128 bins per link, over 10 GB.
  size.steps = 3000;
  EXPECT_GT(estimate_memory_bytes(size), 1e10);
}

}  // namespace
}  // namespace formation
