#include "node_support.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "wiln/bag/cloud.hpp"
#include "wiln/core/error.hpp"

namespace wiln::ros_nodes {

namespace {

std::string type_name(const XmlRpc::XmlRpcValue& v) {
  switch (v.getType()) {
    case XmlRpc::XmlRpcValue::TypeBoolean: return "bool";
    case XmlRpc::XmlRpcValue::TypeInt: return "int";
    case XmlRpc::XmlRpcValue::TypeDouble: return "double";
    case XmlRpc::XmlRpcValue::TypeString: return "string";
    case XmlRpc::XmlRpcValue::TypeArray: return "list";
    case XmlRpc::XmlRpcValue::TypeStruct: return "dictionary";
    default: return "unsupported type";
  }
}

YAML::Node to_yaml(XmlRpc::XmlRpcValue v) {
  switch (v.getType()) {
    case XmlRpc::XmlRpcValue::TypeBoolean: return YAML::Node(static_cast<bool>(v));
    case XmlRpc::XmlRpcValue::TypeInt: return YAML::Node(static_cast<int>(v));
    case XmlRpc::XmlRpcValue::TypeDouble: {
      // Shortest round-trip text, so that 0.1 stays 0.1 in the configuration the map stores.
      char b[64];
      std::snprintf(b, sizeof b, "%.17g", static_cast<double>(v));
      for (int p = 1; p <= 17; ++p) {
        char c[64];
        std::snprintf(c, sizeof c, "%.*g", p, static_cast<double>(v));
        if (std::strtod(c, nullptr) == static_cast<double>(v)) {
          std::snprintf(b, sizeof b, "%s", c);
          break;
        }
      }
      return YAML::Load(b);
    }
    case XmlRpc::XmlRpcValue::TypeString: return YAML::Node(static_cast<std::string>(v));
    case XmlRpc::XmlRpcValue::TypeArray: {
      YAML::Node n(YAML::NodeType::Sequence);
      for (int i = 0; i < v.size(); ++i) n.push_back(to_yaml(v[i]));
      return n;
    }
    case XmlRpc::XmlRpcValue::TypeStruct: {
      YAML::Node n(YAML::NodeType::Map);
      for (auto it = v.begin(); it != v.end(); ++it) n[it->first] = to_yaml(it->second);
      return n;
    }
    default: throw Error("unsupported parameter type");
  }
}

XmlRpc::XmlRpcValue to_xml(const YAML::Node& n) {
  if (n.IsMap()) {
    XmlRpc::XmlRpcValue v;
    for (const auto& kv : n) v[kv.first.as<std::string>()] = to_xml(kv.second);
    return v;
  }
  if (n.IsSequence()) {
    XmlRpc::XmlRpcValue v;
    v.setSize(static_cast<int>(n.size()));
    for (std::size_t i = 0; i < n.size(); ++i) v[static_cast<int>(i)] = to_xml(n[i]);
    return v;
  }
  if (n.IsScalar()) {
    const std::string s = n.Scalar();
    if (n.Tag() != "!") {  // unquoted: type it the way YAML does
      int i;
      double d;
      bool b;
      if (YAML::convert<int>::decode(n, i)) return XmlRpc::XmlRpcValue(i);
      if (YAML::convert<double>::decode(n, d)) return XmlRpc::XmlRpcValue(d);
      if (YAML::convert<bool>::decode(n, b)) return XmlRpc::XmlRpcValue(b);
    }
    return XmlRpc::XmlRpcValue(s);
  }
  return XmlRpc::XmlRpcValue(std::string());
}

void merge(YAML::Node base, const YAML::Node& over) {
  if (!over.IsMap()) return;
  for (const auto& kv : over) {
    const std::string key = kv.first.as<std::string>();
    if (kv.second.IsMap() && base[key] && base[key].IsMap()) {
      merge(base[key], kv.second);
    } else {
      base[key] = kv.second;
    }
  }
}

}  // namespace

Params::Params(const std::string& node_name) : node_(node_name) {
  ros::NodeHandle pn("~");
  // getParam on the namespace itself returns the whole private subtree as one struct.
  if (!pn.getParam("", all_) || all_.getType() != XmlRpc::XmlRpcValue::TypeStruct) all_ = XmlRpc::XmlRpcValue();
}

const XmlRpc::XmlRpcValue* Params::find(const std::string& name) {
  used_.insert(name);
  if (all_.getType() != XmlRpc::XmlRpcValue::TypeStruct || !all_.hasMember(name)) return nullptr;
  return &all_[name];
}

std::string Params::get_string(const std::string& name, const std::string& def) {
  const auto* v = find(name);
  std::string out = def;
  if (v) {
    if (v->getType() != XmlRpc::XmlRpcValue::TypeString)
      throw Error("parameter ~" + name + " must be a string, got a " + type_name(*v));
    out = static_cast<std::string>(const_cast<XmlRpc::XmlRpcValue&>(*v));
  }
  declared_[name] = XmlRpc::XmlRpcValue(out);
  return out;
}

double Params::get_double(const std::string& name, double def, double lo, double hi) {
  const auto* v = find(name);
  double out = def;
  if (!v && std::isnan(def)) return def;  // an optional number with no default: not declared
  if (v) {
    auto& x = const_cast<XmlRpc::XmlRpcValue&>(*v);
    if (x.getType() == XmlRpc::XmlRpcValue::TypeDouble) out = static_cast<double>(x);
    else if (x.getType() == XmlRpc::XmlRpcValue::TypeInt) out = static_cast<int>(x);
    else throw Error("parameter ~" + name + " must be a number, got a " + type_name(x));
  }
  if (!std::isfinite(out) || out < lo || out > hi) {
    std::ostringstream o;
    o << "parameter ~" << name << " = " << out << " is outside [" << lo << ", " << hi << "]";
    throw Error(o.str());
  }
  declared_[name] = XmlRpc::XmlRpcValue(out);
  return out;
}

int Params::get_int(const std::string& name, int def, int lo, int hi) {
  const auto* v = find(name);
  int out = def;
  if (v) {
    auto& x = const_cast<XmlRpc::XmlRpcValue&>(*v);
    if (x.getType() != XmlRpc::XmlRpcValue::TypeInt)
      throw Error("parameter ~" + name + " must be an integer, got a " + type_name(x));
    out = static_cast<int>(x);
  }
  if (out < lo || out > hi)
    throw Error("parameter ~" + name + " = " + std::to_string(out) + " is outside [" + std::to_string(lo) + ", " +
                std::to_string(hi) + "]");
  declared_[name] = XmlRpc::XmlRpcValue(out);
  return out;
}

bool Params::get_bool(const std::string& name, bool def) {
  const auto* v = find(name);
  bool out = def;
  if (v) {
    auto& x = const_cast<XmlRpc::XmlRpcValue&>(*v);
    if (x.getType() != XmlRpc::XmlRpcValue::TypeBoolean)
      throw Error("parameter ~" + name + " must be true or false, got a " + type_name(x));
    out = static_cast<bool>(x);
  }
  declared_[name] = XmlRpc::XmlRpcValue(out);
  return out;
}

YAML::Node Params::section(const std::string& name) {
  const auto* v = find(name);
  if (!v) return YAML::Node();
  if (v->getType() != XmlRpc::XmlRpcValue::TypeStruct)
    throw Error("parameter ~" + name + " must be a dictionary of configuration keys, got a " + type_name(*v));
  return to_yaml(*v);
}

void Params::finish() const {
  if (all_.getType() != XmlRpc::XmlRpcValue::TypeStruct) return;
  std::string unknown;
  for (auto it = const_cast<XmlRpc::XmlRpcValue&>(all_).begin(); it != const_cast<XmlRpc::XmlRpcValue&>(all_).end();
       ++it)
    if (!used_.count(it->first)) unknown += (unknown.empty() ? "~" : ", ~") + it->first;
  if (!unknown.empty()) {
    std::string known;
    for (const auto& u : used_) known += (known.empty() ? "" : ", ") + u;
    throw Error("unknown parameter " + unknown + " (this node reads: " + known + ")");
  }
}

void Params::set_config_tree(const YAML::Node& root, const std::vector<std::string>& sections) {
  for (const auto& s : sections)
    if (root[s]) declared_[s] = to_xml(root[s]);
}

void Params::declare_all() const {
  ros::NodeHandle pn("~");
  for (const auto& [name, value] : declared_) pn.setParam(name, value);
}

YAML::Node merged_config(Params& params, const std::string& path, const std::vector<std::string>& sections) {
  YAML::Node root = path.empty() ? YAML::Node(YAML::NodeType::Map) : YAML::LoadFile(path);
  if (root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  if (!root.IsMap()) throw Error(path + ": not a YAML dictionary");
  for (const auto& s : sections) {
    const YAML::Node over = params.section(s);
    if (!over) continue;
    if (!root[s] || !root[s].IsMap()) root[s] = YAML::Node(YAML::NodeType::Map);
    merge(root[s], over);
  }
  return root;
}

std::string to_text(const YAML::Node& n) {
  YAML::Emitter e;
  e << n;
  return std::string(e.c_str()) + "\n";
}

PointCloud cloud_from_msg(const rosmsg::PointCloud2& msg, const std::string& where, double time_offset) {
  bag::CloudMessage m;
  m.stamp = rosmsg::seconds(msg.header.stamp) - time_offset;
  m.frame_id = msg.header.frame_id;
  m.height = msg.height;
  m.width = msg.width;
  for (const auto& f : msg.fields) m.fields.push_back({f.name, f.offset, f.datatype, f.count});
  m.is_bigendian = msg.is_bigendian != 0;
  m.point_step = msg.point_step;
  m.row_step = msg.row_step;
  m.data = msg.data.data();
  m.data_size = msg.data.size();
  bag::CloudOptions o;
  PointCloud c = bag::convert_cloud(m, o, where);
  c.stamp = m.stamp;
  c.frame = msg.header.frame_id;
  return c;
}

prior::ImuSample imu_from_msg(const rosmsg::Imu& msg, double time_offset) {
  prior::ImuSample s;
  s.t = rosmsg::seconds(msg.header.stamp) - time_offset;
  s.gyro = {msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z};
  s.accel = {msg.linear_acceleration.x, msg.linear_acceleration.y, msg.linear_acceleration.z};
  return s;
}

bag::OdometrySample odometry_from_msg(const rosmsg::Odometry& msg, double time_offset) {
  bag::OdometrySample o;
  o.t = rosmsg::seconds(msg.header.stamp) - time_offset;
  o.frame_id = msg.header.frame_id;
  o.child_frame_id = msg.child_frame_id;
  o.pose = rosmsg::pose_of(msg.pose.pose);
  o.linear = {msg.twist.twist.linear.x, msg.twist.twist.linear.y, msg.twist.twist.linear.z};
  o.angular = {msg.twist.twist.angular.x, msg.twist.twist.angular.y, msg.twist.twist.angular.z};
  return o;
}

rosmsg::String string_msg(const std::string& s) {
  rosmsg::String m;
  m.data = s;
  return m;
}

std::string default_config_path() { return WILN_DEFAULT_CONFIG; }

void fail(const std::string& node, const std::string& what) {
  std::fprintf(stderr, "%s: error: %s\n", node.c_str(), what.c_str());
  ROS_FATAL("%s", what.c_str());
  if (ros::isStarted()) ros::shutdown();
  std::exit(2);
}

void configure_node(const std::string& node, const std::vector<std::string>& sections,
                    const std::function<std::string(Params&)>& read,
                    const std::function<void(const YAML::Node&, const std::string&, const std::string&)>& parse) {
  try {
    Params p(node);
    const std::string path = read(p);
    const YAML::Node root = merged_config(p, path, sections);
    p.finish();
    parse(root, to_text(root), path.empty() ? "<parameters>" : path + " + parameters");
    p.set_config_tree(root, sections);
    p.declare_all();
  } catch (const std::exception& e) {
    fail(node, e.what());
  }
}

}  // namespace wiln::ros_nodes
