// SPDX-License-Identifier: GPL-3.0-or-later
// Run records: flattening metrics, runs.jsonl lines and runs.csv (see run_record.hpp).
#include "morepucks/study/run_record.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>

#include <fmt/format.h>

#include "morepucks/log/atomic_file.hpp"
#include "morepucks/log/csv_writer.hpp"
#include "morepucks/log/logging.hpp"
#include "morepucks/model/error.hpp"

namespace morepucks::study {
namespace {

void flatten(const nlohmann::json& j, const std::string& prefix, std::map<std::string, std::optional<double>>& out) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string key = prefix.empty() ? it.key() : prefix + "." + it.key();
    const nlohmann::json& v = it.value();
    if (v.is_object()) {
      flatten(v, key, out);
    } else if (v.is_number()) {
      out[key] = v.get<double>();
    } else if (v.is_boolean()) {
      out[key] = v.get<bool>() ? 1.0 : 0.0;
    } else if (v.is_null()) {
      out[key] = std::nullopt;
    }
  }
}

}  // namespace

std::string exactNumber(double value) {
  return fmt::format("{}", value);
}

std::map<std::string, std::optional<double>> flattenMetrics(const nlohmann::json& metrics) {
  std::map<std::string, std::optional<double>> out;
  if (metrics.is_object()) {
    flatten(metrics, "", out);
  }
  return out;
}

nlohmann::json toJson(const RunRecord& r) {
  nlohmann::json metrics = nlohmann::json::object();
  for (const auto& [k, v] : r.metrics) {
    metrics[k] = v ? nlohmann::json(*v) : nlohmann::json(nullptr);
  }
  return {{"index", r.spec.index},
          {"scenario_index", r.spec.scenario},
          {"scenario", r.scenario},
          {"point", r.spec.point},
          {"values", r.spec.values},
          {"seed", r.spec.seed},
          {"status", r.ok ? "ok" : "failed"},
          {"error", r.error},
          {"success", r.success ? nlohmann::json(*r.success) : nlohmann::json(nullptr)},
          {"metrics", metrics}};
}

namespace {

/// The last line of runs.jsonl is not a whole record: a run killed while its record was written.
void skipCut(const std::string& where, bool* cut) {
  log::logger()->warn("{}: not a whole run record (a study killed while writing it?): skipped; --resume runs it again",
                      where);
  if (cut != nullptr) {
    *cut = true;
  }
}

}  // namespace

RunRecord recordFromJson(const nlohmann::json& j, const std::string& where) {
  try {
    RunRecord r;
    r.spec.index = j.at("index").get<std::size_t>();
    r.spec.scenario = j.at("scenario_index").get<int>();
    r.spec.point = j.at("point").get<std::size_t>();
    r.spec.values = j.at("values").get<std::vector<nlohmann::json>>();
    r.spec.seed = j.at("seed").get<std::uint64_t>();
    r.scenario = j.at("scenario").get<std::string>();
    r.ok = j.at("status").get<std::string>() == "ok";
    r.error = j.at("error").get<std::string>();
    if (!j.at("success").is_null()) {
      r.success = j.at("success").get<bool>();
    }
    for (const auto& [k, v] : j.at("metrics").items()) {
      r.metrics[k] = v.is_null() ? std::nullopt : std::optional<double>(v.get<double>());
    }
    return r;
  } catch (const nlohmann::json::exception& e) {
    throw InvalidArgument(fmt::format("{}: not a study run record ({})", where, e.what()));
  }
}

std::vector<RunRecord> readRecords(const std::string& path, bool* cut) {
  if (cut != nullptr) {
    *cut = false;
  }
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    return {};
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw IoError(fmt::format("{}: cannot be read: {}", path, std::strerror(errno)));
  }
  return readRecords(in, path, cut);
}

std::vector<RunRecord> readRecords(std::istream& in, const std::string& source, bool* cut) {
  if (cut != nullptr) {
    *cut = false;
  }
  std::vector<RunRecord> out;
  // The lines with their numbers and whether each ended in a newline.
  struct Line {
    std::size_t number;
    std::string text;
    bool ended;
  };
  std::vector<Line> lines;
  std::string text;
  for (std::size_t n = 1; std::getline(in, text); ++n) {
    const bool ended = !in.eof();
    if (!text.empty()) {
      lines.push_back({n, std::move(text), ended});
    }
    text.clear();
  }
  for (std::size_t k = 0; k < lines.size(); ++k) {
    const Line& l = lines[k];
    const std::string where = fmt::format("{} line {}", source, l.number);
    const bool last = k + 1 == lines.size();
    try {
      if (!l.ended) {
        throw InvalidArgument(fmt::format("{}: the line has no end", where));
      }
      out.push_back(recordFromJson(nlohmann::json::parse(l.text), where));
    } catch (const nlohmann::json::exception& e) {
      if (!last) {
        throw InvalidArgument(fmt::format("{}: not a study run record (garbled: {})", where, e.what()));
      }
      skipCut(where, cut);
    } catch (const InvalidArgument& e) {
      if (!last) {
        throw;
      }
      skipCut(where, cut);
    }
  }
  return out;
}

void writeRunsCsv(const std::string& path, const std::vector<GridAxis>& grid, std::vector<RunRecord> records) {
  std::sort(records.begin(), records.end(),
            [](const RunRecord& a, const RunRecord& b) { return a.spec.index < b.spec.index; });
  std::set<std::string> keys;
  for (const auto& r : records) {
    for (const auto& [k, v] : r.metrics) {
      keys.insert(k);
    }
  }
  std::string text = "scenario";
  for (const auto& a : grid) {
    text += "," + log::csvField(a.pointer);
  }
  text += ",seed,status,error,success";
  for (const auto& k : keys) {
    text += "," + log::csvField(k);
  }
  text += "\n";
  for (const auto& r : records) {
    text += log::csvField(r.scenario);
    for (const auto& v : r.spec.values) {
      text += "," + log::csvField(v.is_number_float() ? exactNumber(v.get<double>()) : v.dump());
    }
    text += fmt::format(",{},{},{},{}", r.spec.seed, r.ok ? "ok" : "failed", log::csvField(r.error),
                        r.success ? (*r.success ? "1" : "0") : "");
    for (const auto& k : keys) {
      const auto it = r.metrics.find(k);
      text += ",";
      if (it != r.metrics.end() && it->second) {
        text += exactNumber(*it->second);
      }
    }
    text += "\n";
  }
  log::writeFileAtomically(path, text);
}

}  // namespace morepucks::study
