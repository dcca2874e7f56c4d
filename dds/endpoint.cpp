#include "dds/endpoint.hpp"

#include <algorithm>
#include <cmath>

namespace formation::dds {

namespace fdds = eprosima::fastdds::dds;

namespace {

eprosima::fastrtps::Duration_t duration(double s) {
  const auto sec = static_cast<int32_t>(std::floor(s));
  const auto nsec = static_cast<uint32_t>(std::llround((s - sec) * 1e9));
  return eprosima::fastrtps::Duration_t(sec, nsec);
}

template <class Qos>
void apply_common(Qos& qos, const EndpointQos& q) {
  qos.reliability().kind =
      q.reliable ? fdds::RELIABLE_RELIABILITY_QOS : fdds::BEST_EFFORT_RELIABILITY_QOS;
  qos.durability().kind =
      q.transient_local ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS : fdds::VOLATILE_DURABILITY_QOS;
  if (q.keep_all) {
    qos.history().kind = fdds::KEEP_ALL_HISTORY_QOS;
  } else {
    qos.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
    qos.history().depth = q.depth;
  }
  if (q.deadline_s > 0.0) qos.deadline().period = duration(q.deadline_s);
  if (q.liveliness_lease_s > 0.0) {
    // Manual by topic: every write asserts liveliness, so a writer that stops publishing (a
    // crashed process) is declared lost one lease after its last sample.
    qos.liveliness().kind = fdds::MANUAL_BY_TOPIC_LIVELINESS_QOS;
    qos.liveliness().lease_duration = duration(q.liveliness_lease_s);
    qos.liveliness().announcement_period = duration(q.liveliness_lease_s / 4.0);
  }
  // Keyed types: size the instance table (Fast DDS 2.9 defaults to 10 instances).
  // Keep-all queues: room for a few hundred thousand samples in all, as lockstep never holds
  // more than the leader's window plus a few steps per topic.
  const int per_instance =
      q.keep_all ? std::max(1000, 200000 / std::max(1, q.max_instances)) : q.depth;
  qos.resource_limits().max_instances = q.max_instances;
  qos.resource_limits().max_samples_per_instance = per_instance;
  qos.resource_limits().max_samples = per_instance * q.max_instances;
  qos.resource_limits().allocated_samples = q.allocated_samples;
  // Data-sharing delivery off, explicitly: Fast DDS 2.9.1's AUTO already leaves it off for
  // keyed types (all of ours), and a volatile data-sharing reader can lose samples written
  // before it attached. Every sample goes through the transport and its reliability.
  qos.data_sharing().off();
}

}  // namespace

MatchEvents& MatchEvents::instance() {
  static MatchEvents events;
  return events;
}

void MatchEvents::bump() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ++count_;
  }
  cv_.notify_all();
}

std::uint64_t MatchEvents::count() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return count_;
}

std::uint64_t MatchEvents::wait_change(std::uint64_t seen,
                                       std::chrono::steady_clock::time_point until) {
  std::unique_lock<std::mutex> lock(mutex_);
  cv_.wait_until(lock, until, [&] { return count_ != seen; });
  return count_;
}

EndpointQos lockstep_qos(int max_instances, double heartbeat_s) {
  EndpointQos q;
  q.max_instances = max_instances;
  q.heartbeat_s = heartbeat_s;
  return q;
}

EndpointQos realtime_qos(double deadline_s, double liveliness_lease_s, int max_instances) {
  EndpointQos q;
  q.reliable = false;
  q.keep_all = false;
  q.depth = 1;
  q.deadline_s = deadline_s;
  q.liveliness_lease_s = liveliness_lease_s;
  q.max_instances = max_instances;
  return q;
}

EndpointQos control_qos(int max_instances) {
  EndpointQos q;
  q.transient_local = true;
  q.max_instances = max_instances;
  return q;
}

fdds::DataWriterQos writer_qos(const EndpointQos& q) {
  fdds::DataWriterQos qos = fdds::DATAWRITER_QOS_DEFAULT;
  apply_common(qos, q);
  if (q.reliable) {
    qos.reliability().max_blocking_time = duration(q.max_blocking_s);
    // Fast DDS defaults to a 3 s heartbeat: a lost datagram (udp) would stall lockstep that
    // long before it is repaired.
    qos.reliable_writer_qos().times.heartbeatPeriod = duration(q.heartbeat_s);
  }
  // Publish from the calling thread: one hand-off fewer per sample.
  qos.publish_mode().kind = fdds::SYNCHRONOUS_PUBLISH_MODE;
  return qos;
}

fdds::DataReaderQos reader_qos(const EndpointQos& q) {
  fdds::DataReaderQos qos = fdds::DATAREADER_QOS_DEFAULT;
  apply_common(qos, q);
  return qos;
}

}  // namespace formation::dds
