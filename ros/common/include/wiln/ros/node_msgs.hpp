#pragma once
// Node-side ROS message and service types over MsgAlloc (see msgs.hpp for why), for roscpp publishers,
// subscribers and services. gencpp specialises ros::service_traits only for the std::allocator typedefs, so
// std_srvs/Trigger is redeclared here over the MsgAlloc request/response with the same MD5 and datatype.
#include "wiln/ros/msgs.hpp"

#include <diagnostic_msgs/DiagnosticArray.h>
#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <geometry_msgs/Twist.h>
#include <nav_msgs/Path.h>
#include <ros/service_traits.h>
#include <rosgraph_msgs/Clock.h>
#include <std_msgs/String.h>
#include <std_srvs/TriggerRequest.h>
#include <std_srvs/TriggerResponse.h>

namespace wiln::rosmsg {
using Path = nav_msgs::Path_<A>;
using PoseStamped = geometry_msgs::PoseStamped_<A>;
using PoseWithCovarianceStamped = geometry_msgs::PoseWithCovarianceStamped_<A>;
using Twist = geometry_msgs::Twist_<A>;
using String = std_msgs::String_<A>;
using Clock = rosgraph_msgs::Clock_<A>;
using DiagnosticArray = diagnostic_msgs::DiagnosticArray_<A>;
using DiagnosticStatus = diagnostic_msgs::DiagnosticStatus_<A>;
using KeyValue = diagnostic_msgs::KeyValue_<A>;
// std_srvs/Trigger over MsgAlloc.
struct Trigger {
  using Request = std_srvs::TriggerRequest_<A>;
  using Response = std_srvs::TriggerResponse_<A>;
  Request request;
  Response response;
  using RequestType = Request;
  using ResponseType = Response;
};
inline constexpr const char* kTriggerMd5 = "937c9679a518e3a18d831e57125ea522";  // /usr/include/std_srvs/Trigger.h
inline constexpr const char* kTriggerType = "std_srvs/Trigger";
}  // namespace wiln::rosmsg

namespace ros::service_traits {
#define WILN_TRIGGER_TRAITS(T)                                                    \
  template <>                                                                     \
  struct MD5Sum<T> {                                                              \
    static const char* value() { return ::wiln::rosmsg::kTriggerMd5; }            \
    static const char* value(const T&) { return value(); }                        \
  };                                                                              \
  template <>                                                                     \
  struct DataType<T> {                                                            \
    static const char* value() { return ::wiln::rosmsg::kTriggerType; }           \
    static const char* value(const T&) { return value(); }                        \
  };
WILN_TRIGGER_TRAITS(::wiln::rosmsg::Trigger)
WILN_TRIGGER_TRAITS(::wiln::rosmsg::Trigger::Request)
WILN_TRIGGER_TRAITS(::wiln::rosmsg::Trigger::Response)
#undef WILN_TRIGGER_TRAITS
}  // namespace ros::service_traits
