#pragma once
/// Typed DDS writers and readers. A reader's listener only copies: it takes every valid sample
/// and hands it to a callback that stores it in the process's mailbox (STYLE 6); all control
/// runs in the process loop.

#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <fastdds/dds/core/status/SubscriptionMatchedStatus.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <functional>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>

#include "dds/participant.hpp"

namespace formation::dds {

/// QoS of one endpoint, the same for its writer and readers.
struct EndpointQos {
  bool reliable = true;
  bool keep_all = true;  // false: keep last `depth`
  int depth = 1;
  bool transient_local = false;
  double deadline_s = 0.0;          // 0: none
  double liveliness_lease_s = 0.0;  // 0: infinite (automatic liveliness)
  int max_instances = 1;            // keyed readers default to 10 in Fast DDS 2.9: set it
  double max_blocking_s = 30.0;     // reliable writers block this long on a full history
  double heartbeat_s = 0.1;         // reliable writers' heartbeat period
  /// Samples (and payloads of the type's largest size) preallocated per endpoint; the history
  /// grows beyond on demand. A 16-step batch is about 4 KB at most: 64 of them in each of the
  /// monitor's N record readers took its PSS from 22 to 35 MiB at N = 50.
  int allocated_samples = 64;
};

/// Lockstep data: reliable, keep all, volatile; heartbeat every heartbeat_s (the protocol's
/// choice: process/lockstep.hpp heartbeat_period_s).
EndpointQos lockstep_qos(int max_instances = 1, double heartbeat_s = 0.1);
/// Realtime state: best effort, keep last 1, deadline, liveliness lease.
EndpointQos realtime_qos(double deadline_s, double liveliness_lease_s, int max_instances = 1);
/// Control and status: reliable, keep all, transient local (late joiners still get them).
EndpointQos control_qos(int max_instances);

eprosima::fastdds::dds::DataWriterQos writer_qos(const EndpointQos& q);
eprosima::fastdds::dds::DataReaderQos reader_qos(const EndpointQos& q);

/// One counter for the whole process, bumped after every match or unmatch of any of its
/// endpoints: a process waiting for its peers sleeps until discovery changes something
/// instead of polling. (A plant waiting alone for its peers used 8 ms of CPU a second polling
/// every 50 ms, and 1 ms sleeping on this; multiplied by 200 processes on 2 cores.)
class MatchEvents {
 public:
  static MatchEvents& instance();
  void bump();
  std::uint64_t count() const;
  /// Waits until count() differs from `seen` or `until` passes; returns count().
  std::uint64_t wait_change(std::uint64_t seen, std::chrono::steady_clock::time_point until);

 private:
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::uint64_t count_ = 0;
};

/// Counts matched readers.
class MatchCounter : public eprosima::fastdds::dds::DataWriterListener {
 public:
  void on_publication_matched(eprosima::fastdds::dds::DataWriter*,
                              const eprosima::fastdds::dds::PublicationMatchedStatus& s) override {
    matched_.store(s.current_count);
    MatchEvents::instance().bump();
  }
  int matched() const { return matched_.load(); }

 private:
  std::atomic<int> matched_{0};
};

template <class PubSubType>
class Writer {
 public:
  using Msg = typename PubSubType::type;

  /// join: in the run-less partition (Participant::join_publisher).
  Writer(Participant& p, const std::string& topic, const EndpointQos& q, bool join = false)
      : publisher_(join ? p.join_publisher() : p.publisher()) {
    writer_ = publisher_->create_datawriter(p.topic<PubSubType>(topic), writer_qos(q), &listener_);
    if (writer_ == nullptr) throw std::runtime_error("cannot create DDS writer on " + topic);
    topic_ = topic;
  }
  ~Writer() {
    if (writer_ != nullptr) publisher_->delete_datawriter(writer_);
  }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// A test seam below the application: a sample for which lose(m) holds is not handed to the
  /// middleware, as if the transport had lost it (write() still returns true).
  void set_loss(std::function<bool(const Msg&)> lose) { lose_ = std::move(lose); }

  /// False if the middleware refused the sample on every attempt (about 2 s): a lockstep
  /// step must not silently lose a publication.
  bool write(Msg& m) {
    if (lose_ && lose_(m)) return true;
    eprosima::fastrtps::types::ReturnCode_t last =
        eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
    for (int attempt = 0; attempt < 400; ++attempt) {
      last = writer_->write(&m, eprosima::fastrtps::rtps::c_InstanceHandle_Unknown);
      if (last == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
        if (attempt > 0) spdlog::warn("{}: write succeeded after {} retries", topic_, attempt);
        return true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    // The return code and the matched readers: what tells a full history (a reader that does
    // not acknowledge) from a refused payload or an instance limit.
    spdlog::error("{}: the middleware refused the sample (return code {}, {} matched readers)",
                  topic_, last(), listener_.matched());
    return false;
  }
  int matched() const { return listener_.matched(); }
  const std::string& topic() const { return topic_; }
  eprosima::fastdds::dds::DataWriter* get() { return writer_; }

 private:
  eprosima::fastdds::dds::Publisher* publisher_;
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
  MatchCounter listener_;
  std::string topic_;
  std::function<bool(const Msg&)> lose_;
};

/// Reader health as seen by its listener.
struct ReaderStatus {
  std::atomic<int> matched{0};
  std::atomic<int> alive_writers{0};
  std::atomic<long> liveliness_lost{0};  // writers that stopped asserting liveliness
  std::atomic<long> deadline_missed{0};
};

template <class PubSubType>
class Reader {
 public:
  using Msg = typename PubSubType::type;
  using Callback = std::function<void(const Msg&, const eprosima::fastdds::dds::SampleInfo&)>;

  Reader(Participant& p, const std::string& topic, const EndpointQos& q, Callback on_sample,
         bool join = false)
      : subscriber_(join ? p.join_subscriber() : p.subscriber()),
        listener_(std::move(on_sample), status_) {
    reader_ = subscriber_->create_datareader(p.topic<PubSubType>(topic), reader_qos(q), &listener_);
    if (reader_ == nullptr) throw std::runtime_error("cannot create DDS reader on " + topic);
    topic_ = topic;
  }
  ~Reader() {
    if (reader_ != nullptr) subscriber_->delete_datareader(reader_);
  }
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  int matched() const { return status_.matched.load(); }
  const ReaderStatus& status() const { return status_; }
  const std::string& topic() const { return topic_; }

 private:
  class Listener : public eprosima::fastdds::dds::DataReaderListener {
   public:
    Listener(Callback cb, ReaderStatus& status) : cb_(std::move(cb)), status_(status) {}
    void on_data_available(eprosima::fastdds::dds::DataReader* reader) override {
      eprosima::fastdds::dds::SampleInfo info;
      while (reader->take_next_sample(&sample_, &info) == ReturnCode_t::RETCODE_OK) {
        if (info.valid_data) cb_(sample_, info);
      }
    }
    void on_subscription_matched(
        eprosima::fastdds::dds::DataReader*,
        const eprosima::fastdds::dds::SubscriptionMatchedStatus& s) override {
      status_.matched.store(s.current_count);
      MatchEvents::instance().bump();
    }
    void on_liveliness_changed(eprosima::fastdds::dds::DataReader*,
                               const eprosima::fastdds::dds::LivelinessChangedStatus& s) override {
      status_.alive_writers.store(s.alive_count);
      if (s.not_alive_count_change > 0) status_.liveliness_lost += s.not_alive_count_change;
    }
    void on_requested_deadline_missed(
        eprosima::fastdds::dds::DataReader*,
        const eprosima::fastdds::dds::RequestedDeadlineMissedStatus& s) override {
      status_.deadline_missed += s.total_count_change;
    }

   private:
    Callback cb_;
    ReaderStatus& status_;
    Msg sample_;
  };

  eprosima::fastdds::dds::Subscriber* subscriber_;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
  ReaderStatus status_;
  Listener listener_;
  std::string topic_;
};

}  // namespace formation::dds
