#include "dds_participant.hpp"

#include <memory>

namespace bearnav::ros2 {
namespace {

struct QosDeleter {
  void operator()(dds_qos_t* qos) const { dds_delete_qos(qos); }
};

std::unique_ptr<dds_qos_t, QosDeleter> make_qos(RosQos profile) {
  std::unique_ptr<dds_qos_t, QosDeleter> qos(dds_create_qos());
  switch (profile) {
    case RosQos::Default:
      dds_qset_reliability(qos.get(), DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
      dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, 10);
      break;
    case RosQos::SensorData:
      dds_qset_reliability(qos.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
      dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, 5);
      break;
    case RosQos::Debug:
      dds_qset_reliability(qos.get(), DDS_RELIABILITY_RELIABLE, 0);
      dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, 1);
      break;
  }
  dds_qset_durability(qos.get(), DDS_DURABILITY_VOLATILE);
  const dds_data_representation_id_t xcdr1 = DDS_DATA_REPRESENTATION_XCDR1;
  dds_qset_data_representation(qos.get(), 1, &xcdr1);
  return qos;
}

dds_entity_t checked(dds_entity_t entity, const std::string& what) {
  if (entity < 0)
    throw Error("ros2 robot: cannot create " + what + ": " + dds_strretcode(entity));
  return entity;
}

}  // namespace

DdsParticipant::DdsParticipant(int domain_id)
    : participant_(checked(dds_create_participant(static_cast<dds_domainid_t>(domain_id), nullptr,
                                                  nullptr),
                           "a DDS participant on domain " + std::to_string(domain_id) +
                               " (check CYCLONEDDS_URI)")) {}

DdsParticipant::~DdsParticipant() {
  for (auto child = children_.rbegin(); child != children_.rend(); ++child) dds_delete(*child);
  dds_delete(participant_);
}

dds_entity_t DdsParticipant::create_topic(const dds_topic_descriptor_t& type,
                                          const std::string& topic) {
  const dds_entity_t created =
      checked(dds_create_topic(participant_, &type, topic.c_str(), nullptr, nullptr),
              "DDS topic " + topic + " of type " + type.m_typename);
  children_.push_back(created);
  return created;
}

dds_entity_t DdsParticipant::create_endpoint(EndpointFactory factory, const char* kind,
                                             const dds_topic_descriptor_t& type,
                                             const std::string& topic, RosQos profile) {
  const auto qos = make_qos(profile);
  const dds_entity_t endpoint =
      checked(factory(participant_, create_topic(type, topic), qos.get(), nullptr),
              std::string("a DDS ") + kind + " on " + topic);
  children_.push_back(endpoint);
  return endpoint;
}

}  // namespace bearnav::ros2
