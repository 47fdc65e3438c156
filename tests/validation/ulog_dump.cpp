// What slung's ULog reader (io/ulog.hpp) decodes from a file, as JSON on stdout, for the
// comparison with an independent reader (test_ulog.py): every topic and instance (or those
// named), their columns and rows, the text fields, the parameters and their defaults, the
// information, the dropouts and the notes. Exit 2 with one line on stderr for a UlogError.
// Usage: ulog_dump FILE [TOPIC ...]
#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "slung/io/mapped_file.hpp"
#include "slung/io/ulog.hpp"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "usage: ulog_dump FILE [TOPIC ...]\n";
    return 1;
  }
  std::vector<slung::io::UlogWanted> wanted;
  for (int i = 2; i < argc; ++i) wanted.push_back({argv[i], -1, {}});
  try {
    const slung::io::MappedFile file(argv[1]);
    const slung::io::UlogLog log = slung::io::parse_ulog(file.bytes(), argv[1], wanted);
    nlohmann::json j;
    j["version"] = log.version;
    j["timestamp"] = log.start_us;
    j["info"] = log.info;
    j["info_multiple"] = log.info_multiple;
    j["parameters"] = log.parameters;
    j["default_parameters"] = log.default_parameters;
    j["message_count"] = log.message_count;
    j["data_count"] = log.data_count;
    j["sync_count"] = log.sync_count;
    j["string_count"] = log.string_count;
    j["notes"] = log.notes;
    j["dropouts"] = nlohmann::json::array();
    for (const auto& d : log.dropouts)
      j["dropouts"].push_back({{"offset", d.offset}, {"after_t", d.after_t}, {"s", d.duration}});
    j["dropout_total"] = log.dropout_total;
    j["subscriptions"] = nlohmann::json::array();
    for (const auto& s : log.subscriptions)
      j["subscriptions"].push_back(
          {{"msgId", s.msg_id}, {"name", s.name}, {"multiId", s.multi_id}});
    j["topics"] = nlohmann::json::object();
    for (const auto& t : log.topics) {
      nlohmann::json o;
      o["columns"] = t.columns;
      o["text_columns"] = t.text_columns;
      o["text"] = t.text;
      nlohmann::json rows = nlohmann::json::array();
      for (std::size_t r = 0; r < t.rows(); ++r) {
        nlohmann::json row = nlohmann::json::array();
        for (std::size_t c = 0; c < t.columns.size(); ++c) {
          const double v = t.at(r, c);
          if (std::isfinite(v))
            row.push_back(v);
          else
            row.push_back(std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf"));
        }
        rows.push_back(std::move(row));
      }
      o["rows"] = std::move(rows);
      j["topics"][t.name + "/" + std::to_string(t.multi_id)] = std::move(o);
    }
    std::cout << j.dump() << "\n";
  } catch (const slung::io::LogError& e) {
    std::cerr << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << e.what() << "\n";
    return 1;
  }
  return 0;
}
