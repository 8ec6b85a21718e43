#pragma once
// What the three nodes share: private parameters read strictly (every one declared with its default, an
// unknown or ill-typed one is an error naming it), wiln's YAML configuration with ROS parameters overriding its
// keys, and ROS message → wiln conversions on the subscriber side.
#include <ros/ros.h>

#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "wiln/bag/reader.hpp"
#include "wiln/core/point_cloud.hpp"
#include "wiln/prior/samples.hpp"
#include "wiln/ros/convert.hpp"
#include "wiln/ros/node_msgs.hpp"

namespace wiln::ros_nodes {

// The node's private namespace (~) read once. Each get_* declares the parameter: its effective value (the
// given one or the default) is written back to the parameter server by declare_all(), so `rosparam get
// /node` shows every parameter the node uses. Sections (e.g. "path_following") are YAML subtrees overriding
// the configuration file. finish() throws wiln::Error naming every parameter nobody asked for.
class Params {
 public:
  explicit Params(const std::string& node_name);
  std::string get_string(const std::string& name, const std::string& def);
  double get_double(const std::string& name, double def, double lo, double hi);
  int get_int(const std::string& name, int def, int lo, int hi);
  bool get_bool(const std::string& name, bool def);
  // The private subtree `name` as YAML (null when absent); the name is consumed.
  YAML::Node section(const std::string& name);
  void finish() const;
  // Writes every declared parameter (and the merged configuration, see set_config_tree) to ~.
  void declare_all() const;
  void set_config_tree(const YAML::Node& root, const std::vector<std::string>& sections);

 private:
  const XmlRpc::XmlRpcValue* find(const std::string& name);
  std::string node_;
  XmlRpc::XmlRpcValue all_;
  std::set<std::string> used_;
  std::map<std::string, XmlRpc::XmlRpcValue> declared_;
};

// Loads the YAML file `path` (empty: none), overrides its keys with the private parameter subtrees named like
// wiln's sections (registration, prior, mapping, store, path_following, teach, repeat or sim), and returns
// the merged document as YAML text; the parameters are consumed from `params`.
YAML::Node merged_config(Params& params, const std::string& path, const std::vector<std::string>& sections);
std::string to_text(const YAML::Node& n);

// ---- subscriber side: ROS message → wiln ----
PointCloud cloud_from_msg(const rosmsg::PointCloud2& msg, const std::string& where, double time_offset);
prior::ImuSample imu_from_msg(const rosmsg::Imu& msg, double time_offset);
bag::OdometrySample odometry_from_msg(const rosmsg::Odometry& msg, double time_offset);

rosmsg::String string_msg(const std::string& s);
// Default configuration file (the source tree's config/wiln.yaml, compiled in).
std::string default_config_path();

// Exits the node (status 2) with `what` on stderr: a bad parameter or configuration must not run.
[[noreturn]] void fail(const std::string& node, const std::string& what);

// A node's start-up, the same for every node: `read` declares the node's own parameters and returns the path of
// its wiln configuration file ("" for none); the file is merged with the parameter subtrees named in `sections`,
// any parameter nobody declared is refused, `parse` turns the merged document (and its text) into the node's
// typed configuration, and every effective value is written back to ~. Any error exits through fail().
void configure_node(const std::string& node, const std::vector<std::string>& sections,
                    const std::function<std::string(Params&)>& read,
                    const std::function<void(const YAML::Node& root, const std::string& text, const std::string& origin)>& parse);

}  // namespace wiln::ros_nodes
