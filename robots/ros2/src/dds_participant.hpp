#pragma once
#include <dds/dds.h>

#include <string>
#include <vector>

#include "bearnav/error.hpp"

namespace bearnav::ros2 {

// The rclcpp QoS profiles a ROS 2 peer uses; Cyclone's own defaults differ, so every endpoint
// names one.
enum class RosQos {
  Default,     // RELIABLE, KEEP_LAST(10), VOLATILE: rclcpp's default for publishers/subscriptions
  SensorData,  // BEST_EFFORT, KEEP_LAST(5), VOLATILE: rclcpp::SensorDataQoS
  Debug,       // RELIABLE (matches every reader), KEEP_LAST(1), VOLATILE, never blocks a write
};

// One DDS participant and the topics, readers and writers created through it, all deleted with
// it. Every endpoint is pinned to XCDR1, the only representation rmw_cyclonedds speaks.
class DdsParticipant {
 public:
  explicit DdsParticipant(int domain_id);
  ~DdsParticipant();
  DdsParticipant(const DdsParticipant&) = delete;
  DdsParticipant& operator=(const DdsParticipant&) = delete;

  dds_entity_t create_reader(const dds_topic_descriptor_t& type, const std::string& topic,
                             RosQos profile) {
    return create_endpoint(&dds_create_reader, "reader", type, topic, profile);
  }
  dds_entity_t create_writer(const dds_topic_descriptor_t& type, const std::string& topic,
                             RosQos profile) {
    return create_endpoint(&dds_create_writer, "writer", type, topic, profile);
  }

 private:
  using EndpointFactory = dds_entity_t (*)(dds_entity_t, dds_entity_t, const dds_qos_t*,
                                           const dds_listener_t*);
  dds_entity_t create_endpoint(EndpointFactory factory, const char* kind,
                               const dds_topic_descriptor_t& type, const std::string& topic,
                               RosQos profile);
  dds_entity_t create_topic(const dds_topic_descriptor_t& type, const std::string& topic);
  dds_entity_t participant_;
  std::vector<dds_entity_t> children_;  // in creation order
};

// Takes every sample waiting on `reader`, oldest first, without blocking, and calls
// `use(const Sample&)` for each one that carries data.
template <class Sample, class Use>
void take_each(dds_entity_t reader, const std::string& topic, Use&& use) {
  constexpr int kBatch = 16;
  for (;;) {
    void* samples[kBatch] = {};  // null buffers: Cyclone lends its own
    dds_sample_info_t infos[kBatch];
    const dds_return_t taken = dds_take(reader, samples, infos, kBatch, kBatch);
    if (taken < 0)
      throw Error("ros2 robot: reading " + topic + " failed: " + dds_strretcode(taken));
    try {
      for (dds_return_t i = 0; i < taken; ++i)
        if (infos[i].valid_data) use(*static_cast<const Sample*>(samples[i]));
    } catch (...) {
      dds_return_loan(reader, samples, taken);
      throw;
    }
    if (taken > 0) dds_return_loan(reader, samples, taken);
    if (taken < kBatch) return;
  }
}

}  // namespace bearnav::ros2
