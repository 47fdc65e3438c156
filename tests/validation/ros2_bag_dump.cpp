// What slung's MCAP reader and CDR decoder (io/mcap_read.hpp, io/ros2_cdr.hpp) read from a
// ROS 2 bag, one line per message of the types slung reads, in the format of
// ros2_bag_reader.cjs (JSON, doubles in 17 significant digits), for test_ros2_bag.py.
// Usage: ros2_bag_dump FILE; exit 2 with one line when the file is malformed.
#include <cstdio>
#include <iostream>
#include <map>
#include <string>

#include "slung/io/mapped_file.hpp"
#include "slung/io/mcap_read.hpp"
#include "slung/io/ros2_cdr.hpp"

namespace {

std::string json_string(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o.push_back('\\');
    if (static_cast<unsigned char>(c) < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", static_cast<unsigned char>(c));
      o.append(b);
      continue;
    }
    o.push_back(c);
  }
  o.push_back('"');
  return o;
}

void num(std::string& o, double v) {
  char b[40];
  std::snprintf(b, sizeof b, ",%.17g", v);
  o.append(b);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace slung::io;
  if (argc != 2) {
    std::cerr << "usage: ros2_bag_dump FILE\n";
    return 1;
  }
  try {
    const MappedFile file(argv[1]);
    std::map<std::uint16_t, ros2::Type> types;
    McapVisitor v;
    v.channel = [&](const McapChannel& c) {
      if (c.message_encoding == "cdr") types[c.id] = ros2::type_of(c.schema_name);
    };
    v.message = [&](const McapChannel& c, const McapMessage& m) {
      const auto it = types.find(c.id);
      if (it == types.end() || it->second == ros2::Type::kNone) return;
      const std::string where =
          std::string(argv[1]).append(": byte ").append(std::to_string(m.offset));
      std::string o = "[";
      o.append(json_string(c.topic));
      if (it->second == ros2::Type::kImu) {
        const ros2::Imu u = ros2::decode_imu(m.data, where);
        o.append(",").append(std::to_string(u.header.sec)).append(",");
        o.append(std::to_string(u.header.nanosec))
            .append(",")
            .append(json_string(u.header.frame_id));
        o.append(",\"\"");
        for (double x : {u.qx, u.qy, u.qz, u.qw}) num(o, x);
        o.append(u.has_orientation ? ",1" : ",0");
        for (int i = 0; i < 3; ++i) num(o, u.angular_velocity(i));
        for (int i = 0; i < 3; ++i) num(o, u.linear_acceleration(i));
      } else {
        const ros2::Pose p = ros2::decode_pose(it->second, m.data, where);
        o.append(",").append(std::to_string(p.header.sec)).append(",");
        o.append(std::to_string(p.header.nanosec))
            .append(",")
            .append(json_string(p.header.frame_id));
        o.append(",").append(json_string(p.child_frame_id));
        for (int i = 0; i < 3; ++i) num(o, p.position(i));
        if (p.has_orientation)
          for (double x : {p.qx, p.qy, p.qz, p.qw}) num(o, x);
      }
      o.append("]\n");
      std::fputs(o.c_str(), stdout);
    };
    const McapSummary s = read_mcap(file.bytes(), argv[1], v);
    for (const std::string& n : s.notes) std::cerr << n << "\n";
  } catch (const LogError& e) {
    std::cerr << e.what() << "\n";
    return 2;
  }
  return 0;
}
