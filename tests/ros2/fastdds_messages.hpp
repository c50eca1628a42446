#pragma once
// The ROS 2 messages the Fast DDS test robot exchanges with bearnav, written by hand from the
// .msg definitions (common_interfaces, Humble) with Fast CDR, as rmw_fastrtps puts them on the
// wire: plain CDR (XCDR1), final, no keys. Kept apart from bearnav's IDL on purpose: a field that
// bearnav's IDL gets wrong has to match this independent reading of the .msg files to pass.
#include <fastcdr/Cdr.h>
#include <fastdds/dds/topic/TopicDataType.hpp>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace bearnav::test::ros2msg {

using eprosima::fastcdr::Cdr;

struct Time {  // builtin_interfaces/Time
  std::int32_t sec = 0;
  std::uint32_t nanosec = 0;
};
struct Header {  // std_msgs/Header
  Time stamp;
  std::string frame_id;
};
struct Vector3 {  // geometry_msgs/Vector3, also Point
  double x = 0, y = 0, z = 0;
};
struct Twist {  // geometry_msgs/Twist
  static constexpr const char* kType = "geometry_msgs::msg::dds_::Twist_";
  Vector3 linear, angular;
};
struct Bool {  // std_msgs/Bool
  static constexpr const char* kType = "std_msgs::msg::dds_::Bool_";
  bool data = false;
};
struct Image {  // sensor_msgs/Image
  static constexpr const char* kType = "sensor_msgs::msg::dds_::Image_";
  Header header;
  std::uint32_t height = 0, width = 0;
  std::string encoding;
  std::uint8_t is_bigendian = 0;
  std::uint32_t step = 0;
  std::vector<std::uint8_t> data;
};
struct Odometry {  // nav_msgs/Odometry
  static constexpr const char* kType = "nav_msgs::msg::dds_::Odometry_";
  Header header;
  std::string child_frame_id;
  Vector3 position;                                     // pose.pose.position
  double orientation[4] = {0, 0, 0, 1};                 // pose.pose.orientation x y z w
  std::array<double, 36> pose_covariance{};             // pose.covariance
  Twist twist;                                          // twist.twist
  std::array<double, 36> twist_covariance{};            // twist.covariance
};
struct MultiArrayDimension {  // std_msgs/MultiArrayDimension
  std::string label;
  std::uint32_t size = 0, stride = 0;
};
struct Float32MultiArray {  // std_msgs/Float32MultiArray
  static constexpr const char* kType = "std_msgs::msg::dds_::Float32MultiArray_";
  std::vector<MultiArrayDimension> dim;  // layout.dim
  std::uint32_t data_offset = 0;         // layout.data_offset
  std::vector<float> data;
};

inline void put(Cdr& cdr, const Time& t) { cdr << t.sec << t.nanosec; }
inline void get(Cdr& cdr, Time& t) { cdr >> t.sec >> t.nanosec; }
inline void put(Cdr& cdr, const Header& h) {
  put(cdr, h.stamp);
  cdr << h.frame_id;
}
inline void get(Cdr& cdr, Header& h) {
  get(cdr, h.stamp);
  cdr >> h.frame_id;
}
inline void put(Cdr& cdr, const Vector3& v) { cdr << v.x << v.y << v.z; }
inline void get(Cdr& cdr, Vector3& v) { cdr >> v.x >> v.y >> v.z; }
inline void put(Cdr& cdr, const Twist& t) {
  put(cdr, t.linear);
  put(cdr, t.angular);
}
inline void get(Cdr& cdr, Twist& t) {
  get(cdr, t.linear);
  get(cdr, t.angular);
}
inline void put(Cdr& cdr, const Bool& b) { cdr << b.data; }
inline void get(Cdr& cdr, Bool& b) { cdr >> b.data; }
inline void put(Cdr& cdr, const Image& i) {
  put(cdr, i.header);
  cdr << i.height << i.width << i.encoding << i.is_bigendian << i.step << i.data;
}
inline void get(Cdr& cdr, Image& i) {
  get(cdr, i.header);
  cdr >> i.height >> i.width >> i.encoding >> i.is_bigendian >> i.step >> i.data;
}
inline void put(Cdr& cdr, const Odometry& o) {
  put(cdr, o.header);
  cdr << o.child_frame_id;
  put(cdr, o.position);
  cdr.serializeArray(o.orientation, 4);
  cdr << o.pose_covariance;
  put(cdr, o.twist);
  cdr << o.twist_covariance;
}
inline void get(Cdr& cdr, Odometry& o) {
  get(cdr, o.header);
  cdr >> o.child_frame_id;
  get(cdr, o.position);
  cdr.deserializeArray(o.orientation, 4);
  cdr >> o.pose_covariance;
  get(cdr, o.twist);
  cdr >> o.twist_covariance;
}
inline void put(Cdr& cdr, const Float32MultiArray& a) {
  cdr << static_cast<std::uint32_t>(a.dim.size());
  for (const auto& d : a.dim) cdr << d.label << d.size << d.stride;
  cdr << a.data_offset << a.data;
}
inline void get(Cdr& cdr, Float32MultiArray& a) {
  std::uint32_t dims = 0;
  cdr >> dims;
  a.dim.resize(dims);
  for (auto& d : a.dim) cdr >> d.label >> d.size >> d.stride;
  cdr >> a.data_offset >> a.data;
}

// A Fast DDS type support for one of the messages above, under its ROS 2 DDS type name.
// `announce_type_information`: whether the endpoints may carry XTypes type information (what
// Cyclone DDS 0.10 cannot parse from Fast DDS); rmw_fastrtps switches it off, as the robot does.
template <class Message>
class CdrType : public eprosima::fastdds::dds::TopicDataType {
 public:
  explicit CdrType(bool announce_type_information = false) {
    setName(Message::kType);
    m_typeSize = 4096;  // a first guess for the payload pools, which grow as needed
    m_isGetKeyDefined = false;
    auto_fill_type_information(announce_type_information);
    auto_fill_type_object(announce_type_information);
  }

  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override {
    eprosima::fastcdr::FastBuffer buffer(reinterpret_cast<char*>(payload->data),
                                         payload->max_size);
    Cdr cdr(buffer, Cdr::DEFAULT_ENDIAN, Cdr::DDS_CDR);
    payload->encapsulation = cdr.endianness() == Cdr::BIG_ENDIANNESS ? CDR_BE : CDR_LE;
    try {
      cdr.serialize_encapsulation();
      put(cdr, *static_cast<const Message*>(data));
    } catch (const eprosima::fastcdr::exception::Exception&) {
      return false;
    }
    payload->length = static_cast<std::uint32_t>(cdr.getSerializedDataLength());
    return true;
  }

  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    eprosima::fastcdr::FastBuffer buffer(reinterpret_cast<char*>(payload->data), payload->length);
    Cdr cdr(buffer, Cdr::DEFAULT_ENDIAN, Cdr::DDS_CDR);
    try {
      cdr.read_encapsulation();
      get(cdr, *static_cast<Message*>(data));
    } catch (const eprosima::fastcdr::exception::Exception&) {
      return false;
    }
    return true;
  }

  // The exact size, found by serializing into a growing buffer: simple, and these messages are
  // small or few.
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override {
    return [data] {
      eprosima::fastcdr::FastBuffer buffer;
      Cdr cdr(buffer, Cdr::DEFAULT_ENDIAN, Cdr::DDS_CDR);
      cdr.serialize_encapsulation();
      put(cdr, *static_cast<const Message*>(data));
      return static_cast<std::uint32_t>(cdr.getSerializedDataLength());
    };
  }

  void* createData() override { return new Message(); }
  void deleteData(void* data) override { delete static_cast<Message*>(data); }
  bool getKey(void*, eprosima::fastrtps::rtps::InstanceHandle_t*, bool) override { return false; }
};

}  // namespace bearnav::test::ros2msg
